"""The imitate-reach stage (D5.2 section 2.6): reach to the target a demonstrator reaches to."""

from devstages.stages.imitate_reach.stage import ImitateReachParams, ImitateReachStage

__all__ = ["ImitateReachParams", "ImitateReachStage"]
