# The default pathway (all of Table 1 as far as it passes) followed by the last stage of level
# 3, imitation of tasks (seed 4.3). Not yet in the default job: it does not pass its gate on
# every seed. Task success, 10 tasks, one resume per base run (/tmp/bases), h22's final code:
# clean seeds 0/1/2 0.8/0.7/0.9, realistic seeds 0/20/21/22 0.3/0.9/0.7/0.5 (h19 on the same
# base runs: 0.8/0.8/0.8 and 0.6/0.6/0.3/0.6); 70-112 s CPU. What is left (truth traces,
# /imitate_task/pick): the blue cylinder (4 cm wide, 6 cm tall) knocked over by the hand on the
# way in to or out of a neighbour's grasp, mostly from behind or beside, rolls off the table
# (metres), and the key points after it have an object missing; spheres roll away after an
# early touch or a place; a few key points with no plan.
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
