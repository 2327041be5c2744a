"""The arm-head map stage (D5.2 Table 1): babble the arm, fixate the hand, learn the map."""

from devstages.stages.arm_head_map.params import ArmHeadMapParams
from devstages.stages.arm_head_map.stage import ArmHeadMapStage

__all__ = ["ArmHeadMapParams", "ArmHeadMapStage"]
