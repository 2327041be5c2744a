# The smoke run of every stage: configs/pathway.yaml (all of Table 1) with few trials, plus the
# reaching primitive.
extends: pathway.yaml
name: quick
stages:
  - stage: vergence
    params: {trials: 6, pursuit_steps: 25}
  - stage: arm_head_map
    params: {samples: 80, compare_babbling: false, test_targets: 10, test_postures: 10,
             curve_samples: [10, 25, 50, 80]}
  - stage: near_space_map
    params: {scenes: 3}
  # the EPFL reaching primitive on baltazar's 6-dof arm (configs/reaching_study.yaml is the full
  # study on HOAP-2): the adaptive controller reaches centre targets and a switched target
  - stage: reaching_study
    name: reaching
    params:
      movement_seeds: 1
      max_steps: 800
      movement_sets:
        - {name: centre, movements: 1}
        - {name: boundary, movements: 1, near_limit_joints: 2}
      grid_movements: 0
      switch_trials: 1
      plots: false                # the full study draws them; a smoke run checks the controller
    gate:
      final_error_mm_adaptive_centre: {max: 10.0}
      switch_velocity_jump: {max: 3.0}
    max_attempts: 1
  - stage: reach
    params: {trials: 4}
  - stage: visual_grasp
    params: {trials: 4, heldout_placements: 1, learning_checkpoints: [0, 4]}
    gate:
      grasp_success_rate: {min: 0.75}
      grasp_gain_over_open_loop: {min: 0.0}    # 4 trials: at least not worse than open loop
  - stage: observe_task
    params: {demonstrations: 1, same_colour_demonstrations: 1, moves: 2}
  # the reaching-imitation game, a few rounds
  - stage: imitate_reach
    params: {rounds: 4}
    gate:
      goal_accuracy: {min: 0.75}
      decision_time_frac: {max: 0.7}   # the median of 4 rounds
      anticipation_rate: {min: 0.75}
      targets_per_round_min: {min: 3}
      reach_success_rate: {min: 0.75}
    max_attempts: 1
  # the one watched demonstration imitated: the whole pick / place / check loop runs and is
  # scored against the demonstration (every step attempted, the picks held, the task done)
  - stage: imitate_task
    params: {tasks: 1}
    gate:
      task_success_rate: {min: 0.5}     # the one task reproduced, as the demonstration scores it
      tasks: {min: 1}                   # the smoke run's one task (pathway.yaml gates ten)
      steps_not_attempted: {max: 0}
      pick_success_rate: {min: 0.5}
      turn_overlap_s: {max: 0.0}
    max_attempts: 1
