# Placeholder until 'hrc asr calibrate' writes the calibrated numbers.
energy_gate_dbfs: -45.0
garbage_entry_prob: 1.0e-20
garbage_words: []
garbage_word_prob: 1.0e-06
features: [word_ascore]
weights: [0.3]
bias: 7.5
threshold: 0.5
source: hand-set placeholder
