# configs/pathway.yaml under realistic sensing: noisy encoders, noisy cameras, and a robot whose
# own kinematic model is slightly wrong. The simulator renders and moves the true body; the
# chains, eye poses and intrinsics the stages compute with (world.chain, world.eye_poses,
# world.camera_intrinsics) come from an erred copy drawn once per run from the run's seed.
# The amounts (each the half-width of a uniform draw) put baltazar's eye cameras 2-8 mm and
# 0.2-1.1 deg, and its hand marker 3-9 mm and 0.1-1.4 deg, away from where its model says they
# are at home posture (measured over seeds 0-9); 1 deg is about 1.6 px at 128x96.
extends: pathway.yaml
name: pathway_realistic
scene:
  encoder_noise_rad: 0.005     # std of every joint reading (0.29 deg)
  pixel_noise_std: 8           # std of Gaussian noise on every eye-image channel (grey levels)
  model_error:
    joint_origin_m: 0.002      # every URDF joint origin moved up to +-2 mm per axis
    joint_origin_rad: 0.005    # ... and turned up to +-0.005 rad (0.29 deg) about each axis
    camera_focal_frac: 0.03    # each eye's focal length off by up to +-3 %
    camera_centre_px: 2.0      # each eye's principal point off by up to +-2 px per axis (128x96)
    seed: null                 # null: drawn from the run's seed (a different robot per seed)
