# A minute-scale version of configs/reaching_study.yaml (same gates, fewer movements).
extends: reaching_study.yaml
name: reaching_study_quick
stages:
  - stage: reaching_study
    params:
      control_period_s: 0.0125
      max_steps: 400
      cartesian_influence: 1.0
      rest_influence: 0.0001
      levers_m: [0.217, 0.217, 0.101, 0.101]
      go_ramp_steps: 40
      go_compare_ramp_steps: 0
      movement_sets:
        - name: centre
          movements: 3
          start_low: [0.2, 0.4, 0.5, 0.3]
          start_high: [0.5, 0.65, 0.85, 0.7]
          target_low: [0.2, 0.4, 0.5, 0.3]
          target_high: [0.5, 0.65, 0.85, 0.7]
          max_distance_m: 0.25
        - name: boundary
          movements: 3
          start_low: [0.2, 0.45, 0.5, 0.4]
          start_high: [0.4, 0.6, 0.8, 0.65]
          target_low: [0.88, 0.1, 0.3, 0.85]
          target_high: [0.97, 0.35, 0.8, 0.97]
          min_distance_m: 0.1
          max_distance_m: 0.4
      grid_cartesian_influence: [0.3, 1.0, 3.0]
      grid_rest_influence: [0.0, 0.0003]
      grid_movements: 1
      switch_trials: 1
    gate:
      cartesian_isj_rank_boundary: {min: 4}
      angular_isj_rank_boundary: {max: 0}
      angular_path_rank_centre: {min: 4}
      angular_path_rank_boundary: {min: 4}
      adaptive_isj_rank_boundary: {max: 1}
      adaptive_path_vs_angular_boundary: {max: 1.0}
      switch_velocity_jump: {max: 3.0}
    max_attempts: 1
