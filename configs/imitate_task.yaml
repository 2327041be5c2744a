# The default pathway (all of Table 1 as far as it passes) followed by the last stage of level
# 3, imitation of tasks (seed 4.3). Not yet in the default job: it does not pass its gate on
# every seed (task success, 10 tasks, one pathway run per seed: clean seeds 0/1/2 0.8/0.4/0.6,
# realistic seeds 0/2 0.7/0.8 before move_all; was 0.3/0.0/- and 0.1/-). What is left (truth
# traces): the open jaws at the pre-grasp point touch a neighbour beside-behind the object
# (the reflex then closes on nothing), and key points that no move of the objects makes hold
# clearly on the robot's small side of the table (x 0.25-0.34 m, y -0.30..-0.02 m).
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
