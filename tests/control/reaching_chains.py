"""Hand-made arms for controller tests (no simulator): HOAP-2's 4-dof arm and a 6-dof arm."""

from __future__ import annotations

import numpy as np

from devstages.kinematics import KinematicChain, homogeneous

UPPER_ARM_M = 0.116
FOREARM_M = 0.101


def hoap2_chain() -> KinematicChain:
    """SFE, SAA, SHR, EB with Hersch's limits; shoulder at the origin, arm hanging along -z at 0.

    SFE turns about -y (positive lifts the arm forward, pi points it up), SAA about +x, SHR about
    the upper-arm axis, EB about -y at the elbow.
    """
    eye = np.eye(4)
    elbow = homogeneous(translation=(0.0, 0.0, -UPPER_ARM_M))
    return KinematicChain(
        joint_names=("sfe", "saa", "shr", "eb"),
        joint_origins=np.stack([eye, eye, eye, elbow]),
        joint_axes=np.array([[0, -1.0, 0], [1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]),
        prismatic=(False,) * 4,
        lower=np.array([0.0, -np.pi / 2, -np.pi / 2, 0.0]),
        upper=np.array([np.pi, np.pi / 2, np.pi / 6, np.deg2rad(115.0)]),
        base_pose=eye,
        tip_offset=homogeneous(translation=(0.0, 0.0, -FOREARM_M)),
    )


HOAP2_LEVERS_M = (UPPER_ARM_M + FOREARM_M, UPPER_ARM_M + FOREARM_M, FOREARM_M, FOREARM_M)


def six_dof_chain() -> KinematicChain:
    """A generic 6-dof arm (3 shoulder, 1 elbow, 2 wrist) with a hand offset, for 'any arm' tests."""
    eye = np.eye(4)
    elbow = homogeneous(translation=(0.0, 0.0, -0.25))
    wrist = homogeneous(translation=(0.0, 0.0, -0.22))
    return KinematicChain(
        joint_names=tuple(f"j{i}" for i in range(6)),
        joint_origins=np.stack([eye, eye, eye, elbow, wrist, eye]),
        joint_axes=np.array([[0, -1.0, 0], [1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0],
                             [0, 0, 1.0], [0, -1.0, 0]]),
        prismatic=(False,) * 6,
        lower=np.deg2rad([-30.0, -90, -90, 0, -90, -60]),
        upper=np.deg2rad([170.0, 90, 60, 120, 90, 60]),
        base_pose=eye,
        tip_offset=homogeneous(translation=(0.0, 0.0, -0.08)),
    )
