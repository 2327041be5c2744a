# Table 1 whole: configs/pathway.yaml (self-awareness and world awareness) followed by level 3,
# imitation (seed 2.6, section 3, section 4.3). It is a separate job, not yet part of the default
# pathway, because its stages do not yet pass under configs/pathway_realistic.yaml's sensing.
extends: pathway.yaml
name: imitation
scene:
  # the demonstrator across the table. Kinematic and collision-free, and away (out of every view)
  # until an imitation stage seats it. Seated 5 cm nearer than its default so that both can reach
  # the table's middle band (x 0.27-0.38 m)
  demonstrator: {shoulder_m: [0.80, 0.0, 0.85], rest_hand_m: [0.62, 0.0, 0.72]}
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
