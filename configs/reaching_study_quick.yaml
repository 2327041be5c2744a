# A minute-scale version of configs/reaching_study.yaml: one movement draw, fewer movements and a
# coarser Figure 4 grid, the same claims and gate. At this size a claim's sign test has little
# power (8 paired movements: p < 0.05 needs 7 wins; the grid's 6: needs 6 of 6, and below 5
# movements no result can reach p < 0.05), so a claim can fail here and hold in the full study;
# use this to check the study runs, the full config to test the claims.
extends: reaching_study.yaml
name: reaching_study_quick
stages:
  - stage: reaching_study
    params:
      movement_seeds: 1
      movement_sets:
        - name: centre
          movements: 8
          start_low: [0.2, 0.4, 0.5, 0.3]
          start_high: [0.5, 0.65, 0.85, 0.7]
          target_low: [0.2, 0.4, 0.5, 0.3]
          target_high: [0.5, 0.65, 0.85, 0.7]
          max_distance_m: 0.25
        - name: boundary
          movements: 8
          start_low: [0.2, 0.45, 0.5, 0.4]
          start_high: [0.4, 0.6, 0.8, 0.65]
          target_low: [0.88, 0.7, 0.3, 0.85]
          target_high: [0.97, 0.95, 0.8, 0.97]
          min_distance_m: 0.1
          max_distance_m: 0.4
      grid_cartesian_influence: [0.03, 0.3, 3.0, 30.0]
      grid_rest_influence: [0.0, 0.0003]
      grid_movements: 6
      switch_trials: 1
    max_attempts: 1
