# The paper's task on the small training apartments: SimConfig's own defaults
# (sda/sim/config.py, every field). Training's default task is env=search (TrainConfig.env),
# so this preset states the apartment sizes and start distance it resets (the values of
# SimConfig's fields, which are their one home; tests/test_train_entry.py checks they agree).
defaults:
  - reward: sda
  - _self_
scene_width: [8.0, 12.0]
scene_depth: [6.0, 10.0]
scene_rooms: [3, 6]
min_start_distance: 3.0
