"""The kinematic arm-head map of the world-awareness bench, for the reach / grasp stage tests (no
babbling: seconds, not minutes)."""

from devstages.bench.world_awareness import kinematic_arm_head_map  # noqa: F401
