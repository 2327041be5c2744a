# IST's Baltazar at infant scale (seed section 4). Format: robots/README.md
name: baltazar
urdf: robot.urdf
groups:
  head:
    joints: [neck_pan, neck_tilt]
    max_velocity_rad_s: 2.0
    max_force: 10.0                       # N m
  eyes:
    joints: [eye_tilt, left_eye_pan, right_eye_pan]
    max_velocity_rad_s: 6.0
    max_force: 2.0
  arm:
    joints: [shoulder_flexion, shoulder_abduction, shoulder_rotation, elbow, wrist_rotation,
             wrist_flexion]
    max_velocity_rad_s: [1.5, 1.5, 1.5, 1.5, 2.0, 2.0]
    max_force: [30.0, 30.0, 20.0, 20.0, 5.0, 5.0]
  hand:
    joints: [fingers, thumb]              # prismatic, m: 0 open, 0.035 closed
    max_velocity_rad_s: 0.1               # m/s for these prismatic joints
    max_force: 20.0                       # N squeeze (FACTS.md grasping recipe)
home:
  head: [-0.1, 0.75]
  eyes: [0.0, -0.08, 0.08]
  arm: [0.65, -0.21, -0.18, 1.17, 0.0, 0.17]
  hand: [0.0, 0.0]
tips:
  hand: hand_centre
  hand_marker: hand_marker
  left_eye: left_eye_optical
  right_eye: right_eye_optical
cameras:
  left: {link: left_eye_optical, width_px: 128, height_px: 96, fov_y_deg: 55.0}
  right: {link: right_eye_optical, width_px: 128, height_px: 96, fov_y_deg: 55.0}
touch:
  palm: palm_pad
  fingers: fingers_link
  thumb: thumb_link
table:
  top_z_m: 0.63
  near_edge_x_m: 0.10
