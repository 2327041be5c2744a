# The default pathway (all of Table 1 as far as it passes) followed by the last stage of level
# 3, imitation of tasks (seed 4.3). Not yet in the default job: it does not pass its gate on
# every seed (task success, 10 tasks, one pathway run per seed, h19: clean seeds 0/1/2
# 0.8/0.8/0.8, realistic seeds 0/20/21/22 0.6/0.6/0.3/0.6; before h19 0.7/0.4/0.6 and
# 0.7/0.8/0.3/-), and at ~110-175 s CPU it would take the default pathway past 5 minutes.
# What is left (truth traces): under realistic sensing the hand arrives 2-3 cm to the side
# and the open jaws touch a neighbour the keep-out (keep_out_m) leaves 8.5 cm away; standing
# cylinders knocked over by the forearm; on realistic seed 21 the reachable side of the table
# (the arm-head map's palm coverage) is a third of x 0.25-0.34 m, y -0.30..-0.02 m, and most
# key points have no plan there.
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
