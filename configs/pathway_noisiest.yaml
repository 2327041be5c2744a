# configs/pathway_realistic.yaml at the top of the sensing range the pathway is built for
# (issue 8): encoder noise 0.01 rad (0.57 deg) on every joint reading and pixel noise of std 10
# grey levels on every eye-image channel, with the same erred kinematic model. Every stage's
# gate is the default job's; noise may cost at most 2x the clean CPU time.
extends: pathway_realistic.yaml
name: pathway_noisiest
scene:
  encoder_noise_rad: 0.01
  pixel_noise_std: 10
