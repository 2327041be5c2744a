"""The visual grasp stage (D5.2 Table 1): grasp objects, aligning the hand under visual control (Broyden servo)."""

from devstages.stages.visual_grasp.params import VisualGraspParams
from devstages.stages.visual_grasp.stage import VisualGraspStage

__all__ = ["VisualGraspParams", "VisualGraspStage"]
