# The default pathway (all of Table 1 as far as it passes) followed by the last stage of level
# 3, imitation of tasks (seed 4.3). Not yet in the default job: it does not pass its gate on
# every seed. Task success, 10 tasks per seed, each resumed on one pathway run (the same runs
# and task descriptions for every figure): clean seeds 0/1/2/30/31 1.0/0.8/1.0/0.9/0.9,
# realistic seeds 0/20/21/22/30/31 0.8/0.8/0.5/0.8/0.7/0.8: 90 of 110 tasks (80 with the
# grasp's approach at visual_grasp's 0.6 rad; on clean 0-2 and realistic 0, 20-22, 57 of 70
# against 45 before this stop's changes); no turn overlap. What is left: key points with no plan where the arm's own model solves few
# cells of the robot's side (realistic 21 and 30: 4-5 of 30 steps), picks of the ball that
# fail twice, spheres rolling off after a place, and with 10 tasks one seed's figure moves by
# 0.1-0.3 between runs, so a stage at 0.8-0.9 fails the 0.8 gate on some seeds.
# `devstages run configs/imitate_task.yaml --resume RUN_DIR` on a finished pathway run runs only
# this stage.
extends: pathway.yaml
name: imitate_task
stages:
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
