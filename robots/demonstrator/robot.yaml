# A human demonstrator's right arm and hand (moved kinematically by devstages/sim/demonstrator.py).
# Format: robots/README.md. Its base frame is the shoulder.
name: demonstrator
urdf: robot.urdf
base_position_m: [0.0, 0.0, 0.9]        # when opened as the robot itself (tests): shoulder height
groups:
  arm:
    joints: [demo_shoulder_yaw, demo_shoulder_pitch, demo_elbow, demo_wrist]
    max_velocity_rad_s: 3.0
    max_force: [60.0, 60.0, 40.0, 10.0]
home:
  arm: [0.0, 0.3, 0.6, 0.0]
tips:
  hand: demo_hand_centre
cameras: {}
touch: {}
table:
  top_z_m: 0.63
  near_edge_x_m: 0.4
