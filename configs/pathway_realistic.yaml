# configs/pathway.yaml (all of Table 1, levels 1-3) under realistic sensing: noisy encoders, noisy cameras, and a robot whose
# own kinematic model is slightly wrong. The simulator renders and moves the true body; the
# chains, eye poses and intrinsics the stages compute with (world.chain, world.eye_poses,
# world.camera_intrinsics) come from an erred copy drawn once per run from the run's seed.
# The amounts (each the half-width of a uniform draw) put baltazar's eye cameras 2-8 mm and
# 0.1-0.6 deg, and its hand marker 3-9 mm and 0.1-0.8 deg, away from where its model says they
# are at home posture (over the draws of many seeds); 1 deg is about 1.6 px at 128x96. Stereo depth
# from the erred head model (the vergence fixation point) is then off by about 8 % of the
# distance on average (median 2.6 cm, 90th percentile 11 cm over 0.2-0.8 m): the pixels stay
# exact, the robot's 3-D beliefs do not.
extends: pathway.yaml
name: pathway_realistic
scene:
  encoder_noise_rad: 0.005     # std of every joint reading (0.29 deg)
  pixel_noise_std: 8           # std of Gaussian noise on every eye-image channel (grey levels)
  model_error:
    joint_origin_m: 0.002      # every URDF joint origin moved up to +-2 mm per axis
    joint_origin_rad: 0.003    # ... and turned up to +-0.003 rad (0.17 deg) about each axis
    camera_focal_frac: 0.02    # each eye's focal length off by up to +-2 %
    camera_centre_px: 1.0      # each eye's principal point off by up to +-1 px per axis (128x96)
    seed: null                 # null: drawn from the run's seed (a different robot per seed)
