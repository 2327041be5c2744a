"""The near-space map stage (D5.2 Table 1): find the objects near the robot from stereo pixels and judge which are reachable."""

from devstages.stages.near_space_map.stage import NearSpaceMapParams, NearSpaceMapStage

__all__ = ["NearSpaceMapParams", "NearSpaceMapStage"]
