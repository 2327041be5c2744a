"""devstages: a developmental-robotics experiment framework (RobotCub D5.2 pathway in pybullet)."""

__version__ = "0.1.0"
