# configs/pathway.yaml (all of Table 1, levels 1-3) under realistic sensing: noisy encoders, noisy cameras, and a robot whose
# own kinematic model is wrong by about as much as a real humanoid's. The simulator renders and
# moves the true body; the chains, eye poses and intrinsics the stages compute with
# (world.chain, world.eye_poses, world.camera_intrinsics) come from an erred copy drawn once per
# run from the run's seed. Each amount is the half-width of a uniform draw. The joints are turned
# by up to 2 deg about each axis: the joint zero offsets an online calibration of an iCub head
# had to recover (Moutinho et al., "Online calibration of a humanoid robot head from relative
# encoders, IMU readings and visual data", IROS 2012, experiments with 2 and 0.5 deg offsets);
# on the iCub the chain from the eyes to the hand (12 joints, cable-driven, backlash) makes such
# errors the reason its grasping needs visual feedback (Vicente, Jamone, Bernardino,
# "Markerless eye-hand kinematic calibration on the iCub humanoid robot", Frontiers in Robotics
# and AI 5:46, 2018). Over 10 seeds and 100 arm postures this puts baltazar's palm 1.6 cm
# (median; 90th percentile 3.1 cm, at most 4.1 cm) from where its own arm model says, and its eye
# cameras 6 mm (median) from where its head model says; 1 deg is about 1.6 px at 128x96.
extends: pathway.yaml
name: pathway_realistic
scene:
  encoder_noise_rad: 0.005     # std of every joint reading (0.29 deg)
  pixel_noise_std: 8           # std of Gaussian noise on every eye-image channel (grey levels)
  model_error:
    joint_origin_m: 0.002      # every URDF joint origin moved up to +-2 mm per axis
    joint_origin_rad: 0.035    # ... and turned up to +-0.035 rad (2 deg) about each axis
    camera_focal_frac: 0.02    # each eye's focal length off by up to +-2 %
    camera_centre_px: 1.0      # each eye's principal point off by up to +-1 px per axis (128x96)
    seed: null                 # null: drawn from the run's seed (a different robot per seed)
