# Table 1 whole: configs/pathway.yaml (self-awareness, world awareness) followed by level 3,
# imitation: watching a demonstrated task (seed 4.3) and the reaching-imitation game (seed 2.6,
# section 3). Not yet the default job: under configs/pathway_realistic.yaml's sensing observe_task
# lost key frames and two track identities on the merged pathway (seed 0).
extends: pathway.yaml
name: imitation
stages:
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
  # predict the demonstrator's reaching goal from the eyes, reach for it with the multimodal VITE
  # controller, in turns
  - stage: imitate_reach
    params: {rounds: 20, predictor: nearest, response: turn}
    gate:
      goal_accuracy: {min: 0.95}        # the seed's nearest-target rule, final decisions
      decision_time_frac: {max: 0.8}    # median final decision / reach duration
      turn_overlap_s: {max: 0.0}        # the robot waits for the partner's hand to rest
    max_attempts: 1
  # imitation of tasks (seed 4.3): reproduce each described demonstration with the robot's own
  # objects on its side of the table (same relations at every key point from the
  # demonstrator's point of view, the demonstrated displacement for a step that changed no
  # ordering): pick by visual servoing and reflex grasp, place by carry / lower / open /
  # retract, check by re-mapping; in turns with the demonstrator
  - stage: imitate_task
    params: {tasks: 10}
    gate:
      task_success_rate: {min: 0.8}     # every key point's stated relations hold (truth)
      turn_overlap_s: {max: 0.0}        # the robot waits for the partner's hand to rest
    max_attempts: 1
