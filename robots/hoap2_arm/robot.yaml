# Fujitsu HOAP-2 right arm (EPFL reaching experiments, seed section 2.5). Format: robots/README.md
name: hoap2_arm
urdf: robot.urdf
groups:
  arm:
    joints: [SFE, SAA, SHR, EB]
    max_velocity_rad_s: [1.5, 1.5, 1.5, 1.5]
    max_force: [8.0, 8.0, 5.0, 5.0]      # N m
home:
  arm: [0.6, 0.15, 0.0, 1.2]
tips:
  hand: hand
  hand_marker: hand_marker
  left_eye: left_eye_optical
  right_eye: right_eye_optical
cameras:
  left: {link: left_eye_optical, width_px: 128, height_px: 96, fov_y_deg: 55.0}
  right: {link: right_eye_optical, width_px: 128, height_px: 96, fov_y_deg: 55.0}
touch: {}
table:
  top_z_m: 0.64
  near_edge_x_m: 0.06
