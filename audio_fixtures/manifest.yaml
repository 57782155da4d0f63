# What each fixture WAV says.  says: yes | no | other | silence.
# Regenerate with: .venv/bin/python audio_fixtures/generate.py
clips:
- file: yes_us_150.wav
  says: 'yes'
  text: 'yes'
  voice: en-us
  rate: 150
  noise: none
- file: yes_gb_175.wav
  says: 'yes'
  text: 'yes'
  voice: en-gb
  rate: 175
  noise: none
- file: yes_f3_130.wav
  says: 'yes'
  text: 'yes'
  voice: en-us+f3
  rate: 130
  noise: none
- file: yes_m3_190.wav
  says: 'yes'
  text: 'yes'
  voice: en-gb-x-rp+m3
  rate: 190
  noise: none
- file: yeah_us_150.wav
  says: 'yes'
  text: yeah
  voice: en-us
  rate: 150
  noise: none
- file: yeah_f2_140.wav
  says: 'yes'
  text: yeah
  voice: en-gb+f2
  rate: 140
  noise: none
- file: yes_us_150_snr20.wav
  says: 'yes'
  text: 'yes'
  voice: en-us
  rate: 150
  noise: '20'
- file: no_us_150.wav
  says: 'no'
  text: 'no'
  voice: en-us
  rate: 150
  noise: none
- file: no_gb_175.wav
  says: 'no'
  text: 'no'
  voice: en-gb
  rate: 175
  noise: none
- file: no_f3_130.wav
  says: 'no'
  text: 'no'
  voice: en-us+f3
  rate: 130
  noise: none
- file: no_m3_190.wav
  says: 'no'
  text: 'no'
  voice: en-gb-x-rp+m3
  rate: 190
  noise: none
- file: nope_us_150.wav
  says: 'no'
  text: nope
  voice: en-us
  rate: 150
  noise: none
- file: nope_f2_140.wav
  says: 'no'
  text: nope
  voice: en-gb+f2
  rate: 140
  noise: none
- file: no_us_150_snr20.wav
  says: 'no'
  text: 'no'
  voice: en-us
  rate: 150
  noise: '20'
- file: maybe_us_150.wav
  says: other
  text: maybe
  voice: en-us
  rate: 150
  noise: none
- file: hello_gb_160.wav
  says: other
  text: hello
  voice: en-gb
  rate: 160
  noise: none
- file: purple_f3_140.wav
  says: other
  text: purple
  voice: en-us+f3
  rate: 140
  noise: none
- file: later_us_150.wav
  says: other
  text: later
  voice: en-us
  rate: 150
  noise: none
- file: banana_gb_150.wav
  says: other
  text: banana
  voice: en-gb
  rate: 150
  noise: none
- file: table_us_160.wav
  says: other
  text: table
  voice: en-us
  rate: 160
  noise: none
- file: silence_2s.wav
  says: silence
  text: ''
  voice: none
  rate: 0
  noise: none
- file: silence_room_-45.wav
  says: silence
  text: ''
  voice: none
  rate: 0
  noise: room-45
