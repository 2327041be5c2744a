# The default pathway (all of Table 1 as far as it passes) followed by the last stage of level
# 3, imitation of tasks (seed 4.3). Not yet in the default job: it passes its gate on every
# clean seed tried but on about three realistic seeds in four. Task success, 10 tasks per seed:
# resumed on stored pathway runs (the same runs and task descriptions for every figure), clean
# seeds 0/1/2/30/31 1.0/1.0/0.9/1.0/0.9, realistic 0/20/21/22/30/31 0.9/0.7/0.8/1.0/0.8/0.7
# (97 of 110 tasks, 90 at the start of stop 19); from scratch on untuned seeds 40-43, clean
# 0.9/1.0/1.0/0.9, realistic 0.9/0.9/0.6/0.9; no turn overlap. What is left: a tail of pick
# and place failures under realistic sensing (a ball slipping out of the jaws in the carry, an
# object touched but never held, a cylinder knocked out of reach), about 0.82 per task.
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
