"""The simulated world: the only package that imports pybullet (see docs/ARCHITECTURE.md)."""
