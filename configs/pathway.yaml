# Table 1 of the seed (RobotCub D5.2, IST's developmental pathway), level 1: self-awareness.
# The robot verges its eyes on a target and pursues it, then babbles its arm while foveating its
# hand and learns the bidirectional arm-head map. Later levels (near-space map, visually
# controlled reaching and grasping, imitation) append their stages here as they arrive.
name: pathway
seed: 0
robot: baltazar
scene:
  table: true
  objects:
    # the vergence and reach-test target: a small orange ball the experimenter holds in the air
    - {name: target, shape: sphere, colour: orange, size_m: 0.03, kinematic: true,
       on_table: false, position_m: [0.45, 0.0, 0.85]}
    # the "fruits" and blocks of the table scene (used by the world-awareness stages to come)
    - {name: red_ball, shape: sphere, colour: red, size_m: 0.05, position_m: [0.3, -0.12, 0.0]}
    - {name: green_block, shape: box, colour: green, size_m: 0.04, position_m: [0.38, 0.02, 0.0]}
    - {name: blue_cylinder, shape: cylinder, colour: blue, size_m: 0.04, height_m: 0.06,
       position_m: [0.34, 0.15, 0.0]}
  # the demonstrator across the table, for the imitation level (seed 4.3); defaults: shoulder
  # at (0.85, 0.12, 0.85) m, hand resting at (0.65, 0.12, 0.72) m
  demonstrator: {}
log:
  image_hz: 2          # eye images per simulated second, both eyes (foxglove.RawImage)
  state_hz: 20         # /robot/joint_state
  tf_hz: 5             # /robot/tf
stages:
  - stage: vergence
    params: {trials: 30}
    gate:
      fixation_error_px: {max: 1.0}   # true image error after settling (foveation)
      pursuit_error_px: {max: 3.0}    # true image error while the target moves (tracking)
      fixated_rate: {min: 0.9}        # the robot itself must know it has fixated: later stages
                                      # record what they foveate only then
    max_attempts: 1                   # vergence learns nothing between attempts: a retry would
                                      # only re-measure
  - stage: arm_head_map
    params: {samples: 300, babbling: motor, compare_babbling: true, test_targets: 40,
             test_postures: 40}
    gate:
      reach_error_cm: {max: 2.5}      # held-out targets, hand marker to the fixated target
      look_error_px: {max: 4.0}       # held-out postures, hand from both image centres
      target_found_rate: {min: 0.9}   # the errors above are over what was found: most must be
      hand_found_rate: {min: 0.9}
    max_attempts: 2
  # level 3, imitation (seed 4.3, Figure 9): watch the demonstrator move the objects around,
  # track them and the hand, mark the task points online and describe each by the objects'
  # relations from both sides of the table (the task_description product)
  - stage: observe_task
    params: {demonstrations: 5, moves: 3}
    gate:
      keyframe_precision: {min: 0.9}
      keyframe_recall: {min: 0.9}
      relation_accuracy: {min: 0.95}
      track_id_switches: {max: 0}
    max_attempts: 1
