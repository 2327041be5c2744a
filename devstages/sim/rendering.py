"""Camera images from pybullet's TinyRenderer, with the OpenCV pinhole model of
devstages.perception.camera (a test checks that rendered and projected pixels agree)."""

from __future__ import annotations

import numpy as np

from devstages.perception.camera import Intrinsics

NEAR_M = 0.02
FAR_M = 4.0
# OpenCV camera (+z forward, +y down) -> OpenGL camera (-z forward, +y up)
_CV_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def pose_matrix(position, quaternion_xyzw, client) -> np.ndarray:
    """4x4 from pybullet's position and (x, y, z, w) quaternion."""
    t = np.eye(4)
    t[:3, :3] = np.array(client.getMatrixFromQuaternion(quaternion_xyzw)).reshape(3, 3)
    t[:3, 3] = position
    return t


def view_matrix(world_from_camera: np.ndarray) -> list[float]:
    """OpenGL view matrix (column-major list) for an OpenCV-convention camera pose."""
    gl_from_world = np.linalg.inv(world_from_camera @ _CV_TO_GL)
    return gl_from_world.T.reshape(-1).tolist()


def projection_matrix(intr: Intrinsics, client) -> list[float]:
    """OpenGL projection for the intrinsics, shifted half a pixel so that TinyRenderer (which
    samples pixel corners) puts a point where `camera.project` says (pixel centres at +0.5)."""
    proj = list(client.computeProjectionMatrixFOV(np.degrees(intr.fov_y_rad),
                                                  intr.width_px / intr.height_px, NEAR_M, FAR_M))
    proj[8] += PIXEL_SHIFT[0] * 2.0 / intr.width_px
    proj[9] += PIXEL_SHIFT[1] * 2.0 / intr.height_px
    return proj


PIXEL_SHIFT = (0.5, 0.5)


def render(client, view: list[float], projection: list[float], width_px: int,
           height_px: int) -> np.ndarray:
    """(H, W, 3) uint8 RGB; no shadows, no segmentation mask (both cost time)."""
    return render_with_segmentation(client, view, projection, width_px, height_px,
                                    segmentation=False)[0]


def render_with_segmentation(client, view: list[float], projection: list[float], width_px: int,
                             height_px: int, *, segmentation: bool = True):
    """(RGB (H, W, 3) uint8, body id per pixel (H, W) int64 or None) from one render."""
    flags = 0 if segmentation else client.ER_NO_SEGMENTATION_MASK
    _, _, rgba, _, seg = client.getCameraImage(
        width_px, height_px, viewMatrix=view, projectionMatrix=projection, shadow=0,
        renderer=client.ER_TINY_RENDERER, flags=flags)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(height_px, width_px, 4)[:, :, :3].copy()
    ids = np.asarray(seg, dtype=np.int64).reshape(height_px, width_px) if segmentation else None
    return rgb, ids


def add_pixel_noise(image: np.ndarray, std: float, rng: np.random.Generator) -> np.ndarray:
    if std <= 0:
        return image
    noisy = image.astype(np.float32) + rng.normal(0.0, std, image.shape).astype(np.float32)
    return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
