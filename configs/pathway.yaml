# Table 1 of RobotCub D5.2 (IST's developmental pathway), each stage gated.
# Level 1, self-awareness: the robot verges its eyes on a target and pursues it, then babbles its
# arm while foveating its hand and learns the bidirectional arm-head map. Level 2, world
# awareness: it maps the objects on the table, reaches for them open loop, and grasps them under
# visual control. Level 3, imitation: it watches the demonstrator across the table move objects
# around and describes the task by its key points (D5.2 section 4.3), then plays the
# reaching-imitation game in turns: it predicts the goal of the demonstrator's reach and reaches
# for it too (D5.2 sections 2.6 and 3); last, it reproduces each watched task with its own
# objects on its side of the table (D5.2 section 4.3). configs/pathway_realistic.yaml and
# configs/pathway_noisiest.yaml run the same under realistic sensing; docs/results.md has the
# measured figures.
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
    # the experimenter's box: more objects for the near-space map's random scenes, parked
    # under the floor (out of every view) until a trial puts them on the table
    - {name: yellow_ball, shape: sphere, colour: yellow, size_m: 0.04, kinematic: true,
       on_table: false, position_m: [0.0, -2.0, -5.0]}
    - {name: purple_block, shape: box, colour: purple, size_m: 0.035, kinematic: true,
       on_table: false, position_m: [0.0, -2.2, -5.0]}
    - {name: cyan_cylinder, shape: cylinder, colour: cyan, size_m: 0.035, height_m: 0.05,
       kinematic: true, on_table: false, position_m: [0.0, -2.4, -5.0]}
  # the demonstrator across the table (level 3). Kinematic and collision-free, and away (out of
  # every view) until an imitation stage seats it. Seated 5 cm nearer than its default so that
  # both can reach the table's middle band (x 0.27-0.38 m)
  demonstrator: {shoulder_m: [0.80, 0.0, 0.85], rest_hand_m: [0.62, 0.0, 0.72]}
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
      reach_error_cm: {max: 2.5}      # targets drawn in the table-top zone (not on the synergy)
      look_error_px: {max: 4.0}       # held-out postures, hand from both image centres
      target_found_rate: {min: 0.9}   # the errors above are over what was found: most must be
      hand_found_rate: {min: 0.9}
    max_attempts: 2
  # level 2, world awareness (D5.2 section 4.2): the near-space map. 15 random scenes of 3-6
  # objects (about 65 objects) are mapped and scored, then the configured scene is mapped and
  # handed to the reaching stages
  - stage: near_space_map
    params: {scenes: 15}
    gate:
      detection_recall: {min: 0.9}
      detection_precision: {min: 0.9}
      localization_error_cm: {max: 2.0}
      reachable_accuracy: {min: 0.9}  # in/out of the babbled region as the truth says (every
                                      # object counts, at the edge too)
      reachability_confirmed_rate: {min: 0.8}  # reached for through the arm-head map (up to
                                      # 15 judged in, 15 out): the palm got there exactly
                                      # when the robot judged it could
    max_attempts: 1                   # a retry would only re-measure: nothing is learned
  # reach: the arm-head map's crude open-loop reach to objects on the table, the measured baseline
  - stage: reach
    params: {trials: 20}
    gate:
      reach_error_cm: {max: 10.0}     # median palm-to-object: the map gets the hand near
      found_rate: {min: 0.9}
    max_attempts: 1
  # visual_grasp: the map to the vicinity, Broyden visual servoing, reflex grasp. Two open-loop
  # reaches + reflex on the same placements are the paired baselines: aimed through the arm-head
  # map (D5.2's comparison) and aimed at the servo's own target through the robot's own arm
  # model (the strong one). After training, the Jacobian memory, frozen after 0, 5, 10 and 20
  # training grasps, is tried on 3 held-out placements: learning over time, probes apart
  - stage: visual_grasp
    params: {trials: 20, heldout_placements: 3, learning_checkpoints: [0, 5, 10, 20]}
    gate:
      grasp_success_rate: {min: 0.9}
      grasp_gain_over_open_loop: {min: 0.05}        # better than the arm-head map, paired
      grasp_gain_over_model_open_loop: {min: 0.0}   # not worse than the own model, paired
      learning_gain: {min: 0.2}                     # fewer servo steps than no memory, held out
    max_attempts: 1
  # level 3, imitation (D5.2 section 4.3, Figure 9): watch the demonstrator move the objects
  # around (10 demonstrations x 3 moves, ~225 frames each, the hand passing in front of
  # objects, and 3 more with two objects painted one colour; the demonstrator seated turned at
  # random, layouts with a pair near the relation margin), track them and the hand with Kalman
  # filters, estimate where the demonstrator faces, mark the task points online and describe
  # each by the objects' relations from both sides of the table (the task_description product)
  - stage: observe_task
    # 10 demonstrations, one per imitated task (imitate_task: 10), and 3 painted ones
    params: {demonstrations: 10, same_colour_demonstrations: 3, moves: 3}
    gate:
      keyframe_precision: {min: 0.9}
      keyframe_recall: {min: 0.9}
      relation_accuracy: {min: 0.95}     # with the demonstrator's TRUE viewpoint
      track_id_switches: {max: 0}        # against the truth, two objects of one colour included
      viewpoint_error_deg: {max: 3.0}    # estimated from the torso; 3 deg shifts a pair 19 cm
      #                                    apart in depth by the 1 cm unscored band
      objects_sharing_colour: {min: 2}   # the painted demonstrations are really there
    max_attempts: 1                   # a retry would only re-measure
  # the reaching-imitation game (D5.2 section 2.6): 20 randomized demonstrations among three
  # targets 8 cm apart (layouts, speeds, curved paths, goal switches); the robot predicts the
  # goal from its eyes and reaches for it with the multimodal VITE controller as soon as it has
  # decided, before the demonstrator's hand arrives, following a changed mind
  - stage: imitate_reach
    params: {rounds: 20, predictor: lookahead, response: anticipate}
    gate:
      goal_accuracy: {min: 0.95}        # final decisions (chance: 1 in 3)
      decision_time_frac: {max: 0.6}    # median final decision / demonstrator's reach duration
      anticipation_rate: {min: 0.8}     # the robot starts before the partner's hand arrives
      targets_per_round_min: {min: 3}   # every round has three targets
      reach_success_rate: {min: 0.85}   # and its own reach gets there (20 rounds: 17)
    max_attempts: 1
  # imitation of tasks (D5.2 section 4.3): reproduce each watched demonstration (each once)
  # with the robot's own objects on its side of the table (the relations the demonstrator truly
  # produced at every step, the demonstrated displacement for a step that changed no ordering):
  # pick by visual servoing and reflex grasp, place by carry / lower / open / retract, check by
  # re-mapping; in turns with the demonstrator. Scored against the demonstration's truth. The
  # experimenter's set-up leaves a first absolute step room where the arm reaches; the robot's
  # plans leave a later one room (moving every object if need be)
  - stage: imitate_task
    params: {tasks: 10}
    gate:
      task_success_rate: {min: 0.8}     # every true step reproduced (truth, README)
      tasks: {min: 10}                  # ten distinct demonstrations
      turn_overlap_s: {max: 0.0}        # the robot waits for the partner's hand to rest
    max_attempts: 1                     # a retry would only re-measure
