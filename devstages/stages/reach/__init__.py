"""The reach stage (D5.2 Table 1): reach objects under visual control with the multimodal controller."""

from devstages.stages.reach.stage import ReachParams, ReachStage

__all__ = ["ReachParams", "ReachStage"]
