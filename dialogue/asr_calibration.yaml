# Placeholder until 'hrc asr calibrate' writes the calibrated numbers.
energy_gate_dbfs: -45.0
trim_relative_db: 35.0
trim_margin_s: 0.2
garbage_words: []
garbage_word_prob: 1.0e-03
features: [word_ascore]
models:
  "yes": {weights: [0.3], bias: 7.5}
  "no": {weights: [0.3], bias: 7.5}
threshold: 0.5
source: hand-set placeholder
