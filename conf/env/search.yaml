# The calibrated task (the study's): larger apartments with more rooms and far starts, so
# that finding the humanoid takes search. Measured on 100 test episodes (README): random
# policy S 0.17, heuristic expert S 1.00 with a median first encounter at step 222.5.
# The default (env=train) keeps the smaller apartments the committed runs used.
defaults:
  - train
  - _self_
scene_width: [18.0, 26.0]
scene_depth: [14.0, 20.0]
scene_rooms: [8, 14]
min_start_distance: 10.0
