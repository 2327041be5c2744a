# Table 1 whole: configs/pathway.yaml (self-awareness, world awareness, watching a task) followed
# by the reaching-imitation game (seed 2.6, section 3). imitate_reach is a separate job, not yet part
# of the default pathway, because it does not yet pass under configs/pathway_realistic.yaml.
extends: pathway.yaml
name: imitation
stages:
  # predict the demonstrator's reaching goal from the eyes, reach for it with the multimodal VITE
  # controller, in turns
  - stage: imitate_reach
    params: {rounds: 20, predictor: nearest, response: turn}
    gate:
      goal_accuracy: {min: 0.95}        # the seed's nearest-target rule, final decisions
      decision_time_frac: {max: 0.8}    # median final decision / reach duration
      turn_overlap_s: {max: 0.0}        # the robot waits for the partner's hand to rest
    max_attempts: 1
