"""A random 5-joint chain (last joint revolute or prismatic) for the kinematics tests."""

import numpy as np

from devstages.kinematics import KinematicChain, homogeneous, rotation_about_axis


def random_chain(prismatic_last: bool) -> KinematicChain:
    rng = np.random.default_rng(3)
    n = 5
    origins = []
    for _ in range(n):
        axis = rng.normal(size=3)
        origins.append(homogeneous(rotation_about_axis(axis / np.linalg.norm(axis),
                                                       rng.uniform(-1, 1)), rng.normal(0, 0.1, 3)))
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return KinematicChain(
        joint_names=tuple(f"j{i}" for i in range(n)), joint_origins=np.array(origins),
        joint_axes=axes, prismatic=(False,) * (n - 1) + (prismatic_last,),
        lower=-np.ones(n), upper=np.ones(n),
        base_pose=homogeneous(rotation_about_axis(np.array([0, 0, 1.0]), 0.3), [0.1, 0, 0.5]),
        tip_offset=homogeneous(translation=[0.05, 0.0, 0.02]))
