# configs/pathway_realistic.yaml with a robot whose own kinematic model is wrong by as much as a
# real humanoid's: every joint turned by up to 2 deg about each axis (the half-width of a uniform
# draw), the joint zero offsets an online calibration of an iCub head had to recover (Moutinho
# et al., "Online calibration of a humanoid robot head from relative encoders, IMU readings and
# visual data", IROS 2012, experiments with 2 and 0.5 deg offsets). On the iCub the long chain
# from the eyes to the hand (cable-driven, with backlash) makes such errors the reason its
# grasping needs visual feedback (Vicente, Jamone, Bernardino, "Markerless eye-hand kinematic
# calibration on the iCub humanoid robot", Frontiers in Robotics and AI 5:46, 2018). Over 10
# seeds and 100 arm postures this puts baltazar's palm 1.6 cm (median; 90th percentile 3.1 cm, at
# most 4.1 cm) from where its own arm model says, and its eye cameras 6 mm (median) from where its
# head model says. The robot does not pass this profile yet: it would have to calibrate its head
# and arm models from what it sees, and near_space_map is the first stage to fail.
extends: pathway_realistic.yaml
name: pathway_humanoid_error
scene:
  model_error:
    joint_origin_rad: 0.035    # every URDF joint origin turned up to +-0.035 rad (2 deg)
