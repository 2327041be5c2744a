# The default pathway (all of Table 1 as far as it passes) followed by the last stage of level
# 3, imitation of tasks (seed 4.3). Not yet in the default job: it does not pass its gate (task
# success 0.30 clean, 0.20 under pathway_realistic, seed 0: a tall cylinder turns in the tilted
# grip while carried and is put down lying; a quarter of the picks do not hold).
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
