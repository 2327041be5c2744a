"""The robot's erred self-model: URDF joint origins and camera intrinsics drawn off the truth.

A real robot's CAD model and calibration are slightly wrong; a developmental robot has to cope
with (or learn away) what it cannot be told. The world renders and simulates the true body and
hands stages chains and intrinsics built from the erred copy made here (scene.model_error).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from devstages.perception.camera import Intrinsics
from devstages.sim.scene_config import ModelErrorConfig
from devstages.sim.urdf_chain import UrdfJoint, rpy_matrix


def model_error_rng(cfg: ModelErrorConfig, run_seed: int) -> np.random.Generator:
    """One generator per world, independent of placement/encoder/pixel noise streams."""
    seed = run_seed if cfg.seed is None else cfg.seed
    return np.random.default_rng([int(seed), 7301])


def erred_joints(joints: dict[str, UrdfJoint], cfg: ModelErrorConfig,
                 rng: np.random.Generator) -> dict[str, UrdfJoint]:
    """A copy of the URDF joints (child link -> joint) with every origin moved and turned.

    Each joint (fixed ones too: the optical frames and the hand marker are part of the model)
    gets a translation uniform in +-joint_origin_m per axis and a rotation whose roll, pitch and
    yaw are uniform in +-joint_origin_rad, applied in the parent frame after the true origin.
    Joints are visited in URDF order, so the draw is reproducible.
    """
    out = {}
    for child, j in joints.items():
        dxyz = rng.uniform(-cfg.joint_origin_m, cfg.joint_origin_m, 3)
        drpy = rng.uniform(-cfg.joint_origin_rad, cfg.joint_origin_rad, 3)
        origin = j.origin.copy()
        origin[:3, 3] += dxyz
        origin[:3, :3] = origin[:3, :3] @ rpy_matrix(drpy)
        out[child] = dataclasses.replace(j, origin=origin)
    return out


def erred_intrinsics(intr: Intrinsics, cfg: ModelErrorConfig,
                     rng: np.random.Generator) -> Intrinsics:
    """The eye's believed intrinsics: focal length scaled by 1 + e (|e| <= camera_focal_frac),
    principal point shifted by up to camera_centre_px per axis. Image size is exact."""
    scale = 1.0 + rng.uniform(-cfg.camera_focal_frac, cfg.camera_focal_frac)
    dc = rng.uniform(-cfg.camera_centre_px, cfg.camera_centre_px, 2)
    return Intrinsics(intr.width_px, intr.height_px, intr.fx_px * scale, intr.fy_px * scale,
                      intr.cx_px + float(dc[0]), intr.cy_px + float(dc[1]))
