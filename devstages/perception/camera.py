"""Pinhole camera model shared by the renderer and by perception (OpenCV frame: +z optical axis,
+x right, +y down; pixel centres at half-integers, so the image centre is (W/2, H/2))."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float

    @classmethod
    def from_vertical_fov(cls, width_px: int, height_px: int, fov_y_deg: float) -> "Intrinsics":
        """Square pixels, principal point at the image centre."""
        f = (height_px / 2.0) / math.tan(math.radians(fov_y_deg) / 2.0)
        return cls(width_px, height_px, f, f, width_px / 2.0, height_px / 2.0)

    @property
    def centre_px(self) -> np.ndarray:
        """The image centre (W/2, H/2): the fovea, known exactly from the image size. It is the
        principal point of a true camera, not of an erred model of one."""
        return np.array([self.width_px / 2.0, self.height_px / 2.0])

    @property
    def principal_point_px(self) -> np.ndarray:
        """(cx, cy): where the optical axis meets the image in this (possibly erred) model."""
        return np.array([self.cx_px, self.cy_px])

    @property
    def fov_y_rad(self) -> float:
        return 2.0 * math.atan((self.height_px / 2.0) / self.fy_px)


def project(points_world: np.ndarray, world_from_camera: np.ndarray, intr: Intrinsics):
    """Project (N,3) or (3,) world points; returns (uv (N,2) px, depth (N,) m along +z).

    Points behind the camera get depth <= 0 and uv NaN.
    """
    pts = np.atleast_2d(np.asarray(points_world, dtype=float))
    camera_from_world = np.linalg.inv(world_from_camera)
    pc = pts @ camera_from_world[:3, :3].T + camera_from_world[:3, 3]
    depth = pc[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = intr.fx_px * pc[:, 0] / depth + intr.cx_px
        v = intr.fy_px * pc[:, 1] / depth + intr.cy_px
    uv = np.stack([u, v], axis=1)
    uv[depth <= 0] = np.nan
    return uv, depth


def pixel_ray(uv_px, world_from_camera: np.ndarray, intr: Intrinsics):
    """World-frame ray (origin (3,), unit direction (3,)) through pixel (u, v)."""
    u, v = float(uv_px[0]), float(uv_px[1])
    d_cam = np.array([(u - intr.cx_px) / intr.fx_px, (v - intr.cy_px) / intr.fy_px, 1.0])
    d_world = world_from_camera[:3, :3] @ d_cam
    return world_from_camera[:3, 3].copy(), d_world / np.linalg.norm(d_world)


def in_image(uv_px, intr: Intrinsics) -> bool:
    u, v = float(uv_px[0]), float(uv_px[1])
    return bool(np.isfinite(u) and np.isfinite(v) and 0.0 <= u < intr.width_px
                and 0.0 <= v < intr.height_px)
