# The seed's section 2.4 study of the EPFL reaching controller (Figures 2-5), on the HOAP-2 arm.
# Five controllers (angular, Cartesian = classical pseudo-inverse, multimodal, multimodal + rest
# position, multimodal + adaptive weights) execute the same movements in pybullet; the smoothness
# figures are measured on the simulated hand every control step (12.5 ms = 3 physics steps).
name: reaching_study
seed: 0
robot: hoap2_arm
scene: {table: false, objects: []}
log: {image_hz: 0, state_hz: 20}
stages:
  - stage: reaching_study
    params:
      control_period_s: 0.0125
      max_steps: 400              # 5 s per movement, every controller
      alpha: 0.04                 # Hersch's VITE gains per control step (alpha = 4 beta)
      beta: 0.01
      cartesian_influence: 1.0    # "approximately equal base weights"
      rest_influence: 0.0001
      levers_m: [0.217, 0.217, 0.101, 0.101]   # Hersch: l1+l2 for SFE, SAA; l2 for SHR, EB
      go_ramp_steps: 40           # 0.5 s GO ramp: without it the onset step dominates every ISJ
      go_compare_ramp_steps: 40   # ... and every set is re-run without GO to show what it changes
      # joints: SFE, SAA, SHR, EB; fractions of each joint's range
      movement_sets:
        - name: centre            # in front of the robot, all joints well inside their ranges
          movements: 8
          start_low: [0.2, 0.4, 0.5, 0.3]
          start_high: [0.5, 0.65, 0.85, 0.7]
          target_low: [0.2, 0.4, 0.5, 0.3]
          target_high: [0.5, 0.65, 0.85, 0.7]
          min_distance_m: 0.06
          max_distance_m: 0.25
        - name: boundary          # from in front to behind the neck: arm raised, elbow fully bent
          movements: 8
          start_low: [0.2, 0.45, 0.5, 0.4]
          start_high: [0.4, 0.6, 0.8, 0.65]
          target_low: [0.88, 0.1, 0.3, 0.85]
          target_high: [0.97, 0.35, 0.8, 0.97]
          min_distance_m: 0.1
          max_distance_m: 0.4
      grid_cartesian_influence: [0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0]  # below 0.1, the old edge
      grid_rest_influence: [0.0, 0.0001, 0.0003, 0.001]
      grid_movements: 4
      switch_trials: 3
      switch_step: 60
      switch_controller: adaptive
    gate:
      cartesian_isj_rank_boundary: {min: 4}       # the Cartesian controller is the jerkiest
      angular_isj_rank_boundary: {max: 0}         # the angular one the smoothest ...
      angular_path_rank_centre: {min: 4}          # ... with the longest hand paths (both sets)
      angular_path_rank_boundary: {min: 4}
      adaptive_isj_rank_boundary: {max: 1}        # adaptive: lowest ISJ after the angular one
      adaptive_path_vs_angular_boundary: {max: 1.0}   # ... with shorter paths than angular
      switch_velocity_jump: {max: 3.0}
    max_attempts: 1
