# The default pathway (configs/pathway.yaml of the devstages checkout) with the saccade map
# appended: `extends` merges the stage lists by label, and a stage only listed here is added
# at the end. Run from the checkout: devstages run examples/saccade_map/configs/pathway_with_saccades.yaml
extends: ../../../configs/pathway.yaml
name: pathway_with_saccades
stages:
  - stage: saccade_map
    params:
      arm_rest_rad: [0.0, 0.15, 0.0, 0.0, 0.0, 0.0]   # baltazar's arm hanging down, out of view
