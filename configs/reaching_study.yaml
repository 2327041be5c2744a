# D5.2's section 2.4 study of the EPFL reaching controller (Figures 2-5), on the HOAP-2 arm.
# Five controllers (angular, Cartesian = classical pseudo-inverse, multimodal, multimodal + rest
# position, multimodal + adaptive weights) execute the same movements in pybullet, each until the
# simulated hand has settled; the smoothness figures are measured on the simulated hand every
# control step (12.5 ms = 3 physics steps). The gate is D5.2's claims (claims table in the
# run folder: reaching_study_claims.md); the run exits 1 naming a claim that does not hold.
name: reaching_study
seed: 0
robot: hoap2_arm
scene: {table: false, objects: []}
log: {image_hz: 0, state_hz: 20}
stages:
  - stage: reaching_study
    params:
      control_period_s: 0.0125
      settle_speed_m_s: 0.001     # a movement ends when the hand is slower than 1 mm/s ...
      settle_hold_s: 0.25         # ... for 0.25 s
      max_steps: 1200             # cap: 15 s (settled movements take 4-7 s); counted when hit
      movement_seeds: 3           # three independent draws of every set; claims over all three
      alpha: 0.04                 # Hersch's VITE gains per control step (alpha = 4 beta)
      beta: 0.01
      cartesian_influence: 1.0    # kappa = A for the five-controller comparison (stated, not tuned)
      rest_influence: 0.0003      # rho for the comparison's rest controller (the grid sweeps it)
      levers_m: [0.217, 0.217, 0.101, 0.101]   # Hersch: l1+l2 for SFE, SAA; l2 for SHR, EB
      go_ramp_steps: 40           # 0.5 s GO ramp: without it the onset step dominates every ISJ
      go_compare_ramp_steps: 0    # 40: also re-run seed 0's movements without GO (diagnostic)
      # joints: SFE, SAA, SHR, EB; fractions of each joint's range
      movement_sets:
        - name: centre            # in front of the robot, all joints well inside their ranges
          movements: 20
          start_low: [0.2, 0.4, 0.5, 0.3]
          start_high: [0.5, 0.65, 0.85, 0.7]
          target_low: [0.2, 0.4, 0.5, 0.3]
          target_high: [0.5, 0.65, 0.85, 0.7]
          min_distance_m: 0.06
          max_distance_m: 0.25
        # from in front to behind the head, beside it: arm raised and abducted, elbow fully
        # bent (SFE and EB within 3-15 % of their upper limits, SAA within 5-30 % of its upper
        # one); across the body, behind the neck, the arm would be inside the head or the torso
        - name: boundary
          movements: 20
          start_low: [0.2, 0.45, 0.5, 0.4]
          start_high: [0.4, 0.6, 0.8, 0.65]
          target_low: [0.88, 0.7, 0.3, 0.85]
          target_high: [0.97, 0.95, 0.8, 0.97]
          min_distance_m: 0.1
          max_distance_m: 0.4
      # Figure 4: kappa (A for adaptive) from 0.01 to 30 (Hersch's own weights are kappa 10-22),
      # rho from 0 (multimodal) up
      grid_cartesian_influence: [0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0]
      grid_rest_influence: [0.0, 0.0003, 0.001]
      grid_movements: 4           # per seed: 12 boundary movements in every cell
      switch_trials: 3
      switch_step: 60
      switch_controller: adaptive
    gate:                         # D5.2's claims, one 0/1 metric each (claims.py)
      claim_cartesian_jerkiest_boundary: {min: 1}
      claim_angular_smoothest_joints_boundary: {min: 1}
      claim_angular_longer_paths_centre: {min: 1}
      claim_adaptive_lowest_isj_boundary: {min: 1}
      claim_switch_velocity_continuous: {min: 1}
      claim_reaches_targets: {min: 1}
    max_attempts: 1
