# A tiny curriculum with the example stage: the built-in vergence stage (few trials), then the
# saccade map learned by eye babbling. CI runs it (about half a minute on 2 cores):
#   devstages run examples/saccade_map/configs/saccades.yaml
name: saccades
seed: 0
robot: baltazar
scene:
  image: {width_px: 64, height_px: 48}
  objects:
    - {name: target, shape: sphere, colour: orange, size_m: 0.03, kinematic: true,
       on_table: false, position_m: [0.45, 0.0, 0.85]}
log: {image_hz: 1, state_hz: 10, tf_hz: 2}
stages:
  - stage: vergence
    params: {trials: 3, pursuit_steps: 10}
    gate: {fixation_error_px: {max: 1.0}}
  - stage: saccade_map           # this package's entry point (or devstages_saccades.stage:SaccadeMapStage)
    params:
      babble_moves: 30
      test_saccades: 10
      arm_rest_rad: [0.0, 0.15, 0.0, 0.0, 0.0, 0.0]   # baltazar's arm hanging down, out of view
