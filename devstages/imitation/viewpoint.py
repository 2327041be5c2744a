"""Which way the demonstrator faces, from the eye images (D5.2 section 4.3: "establish
correspondence between the demonstrator perspective and its own (self) viewpoint").

Nobody tells the robot where the demonstrator sits. It sees the demonstrator's shirt: the torso
stands behind the table, and the table top cuts it along a level line across its front, at right
angles to the way the person faces. In each eye the robot takes the lower edge of the shirt
region (columns of the resting hand and arm, and of the image border, left out), drops the
columns where that edge is the table's far edge (the far edge, fitted where the table meets the
wall beside the torso, hides the torso there), and fits a line to the rest. Its own eye model
turns that image line into the plane of lines of sight through it, and the plane cut with the
horizontal is the torso's front on the table's plane; the demonstrator faces perpendicular to it,
towards the robot's side of the table. The line's image slope is used, not stereo depth: a torso
35 cm wide turned by 20 degrees spans a few pixels of disparity at most, its slope tens of
pixels of rise. Frames are pooled while the hand rests (an arm in motion changes the outline).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from devstages.perception.blobs import chroma_distance2, chromaticity
from devstages.perception.camera import pixel_ray

_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class ViewpointParams:
    rest_radius_m: float = 0.04  # the hand counts as resting this near where it first rested
    shirt_chroma: float = 0.04  # chromaticity distance of a shirt pixel to the shirt colour
    table_chroma: float = 0.03  # ... of a table pixel to the table colour
    skin_clear_px: int = 3  # columns this near the hand's skin are left out (arm and hand)
    far_edge_px: float = 2.0  # an outline point this near the table's far edge is that edge
    min_columns: int = 8  # fewer outline columns give no line
    prior_yaw_rad: float = math.pi  # before any measurement: across the table


def theil_sen(u: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """(slope, intercept) of v = slope u + intercept, the medians of pairwise slopes and of
    the residual intercepts (robust to a minority of outlying columns)."""
    i, j = np.triu_indices(len(u), 1)
    keep = u[j] != u[i]
    slope = float(np.median((v[j] - v[i])[keep] / (u[j] - u[i])[keep]))
    return slope, float(np.median(v - slope * u))


def colour_mask(image: np.ndarray, rgb, max_chroma: float) -> np.ndarray:
    target = chromaticity(np.asarray(rgb, np.float32))
    return chroma_distance2(chromaticity(np.asarray(image, np.float32)[..., :3]),
                            target) <= max_chroma ** 2


def largest_component(mask: np.ndarray) -> np.ndarray:
    labels, n = ndimage.label(mask, structure=_EIGHT)
    if n == 0:
        return mask
    return labels == int(np.argmax(np.bincount(labels.ravel())[1:])) + 1


def far_edge_line(table: np.ndarray, blocked: np.ndarray) -> tuple[float, float] | None:
    """The table's far edge (v = slope u + intercept): in each column with no shirt or skin
    in it, the first table pixel from the top."""
    cols = [c for c in range(table.shape[1]) if table[:, c].any() and not blocked[:, c].any()]
    if len(cols) < 4:
        return None
    rows = [np.nonzero(table[:, c])[0][0] for c in cols]
    return theil_sen(np.array(cols, float) + 0.5, np.array(rows, float))


def torso_line_px(image: np.ndarray, skin: np.ndarray, shirt_rgb, table_rgb,
                  p: ViewpointParams) -> tuple[np.ndarray, np.ndarray] | None:
    """(a point, unit direction) of the torso's lower outline in one eye image, or None."""
    shirt = largest_component(colour_mask(image, shirt_rgb, p.shirt_chroma))
    if not shirt.any():
        return None
    edge = far_edge_line(colour_mask(image, table_rgb, p.table_chroma) & ~shirt, shirt | skin)
    skin_cols = np.nonzero(skin.any(axis=0))[0]
    width = shirt.shape[1]
    us, vs = [], []
    for c in np.nonzero(shirt.any(axis=0))[0]:
        if c == 0 or c == width - 1:
            continue
        if len(skin_cols) and np.min(np.abs(skin_cols - c)) <= p.skin_clear_px:
            continue
        u, v = c + 0.5, np.nonzero(shirt[:, c])[0][-1] + 1.0  # below the last shirt pixel
        if edge is not None and abs(v - (edge[0] * u + edge[1])) < p.far_edge_px:
            continue
        us.append(u)
        vs.append(v)
    if len(us) < p.min_columns:
        return None
    u, v = np.array(us), np.array(vs)
    slope, intercept = theil_sen(u, v)
    direction = np.array([1.0, slope]) / math.hypot(1.0, slope)
    centre_u = float(np.median(u))
    return np.array([centre_u, slope * centre_u + intercept]), direction


def level_direction(point_px, axis_px, world_from_camera: np.ndarray, intr) -> np.ndarray | None:
    """The horizontal world direction (unit, x-y) whose image through this eye is the line
    through `point_px` along `axis_px`: the plane of sight rays through the line, cut with
    the horizontal."""
    point, axis = np.asarray(point_px, float), np.asarray(axis_px, float)
    d1 = pixel_ray(point - 8.0 * axis, world_from_camera, intr)[1]
    d2 = pixel_ray(point + 8.0 * axis, world_from_camera, intr)[1]
    level = np.cross(np.cross(d1, d2), [0.0, 0.0, 1.0])[:2]
    norm = float(np.linalg.norm(level))
    return None if norm < 1e-9 else level / norm


def facing_of(across: np.ndarray) -> float:
    """Yaw of the perpendicular to a level direction that points to the robot's side (-x)."""
    ax, ay = across / np.linalg.norm(across)
    facing = np.array([-ay, ax])
    if facing[0] > 0:
        facing = -facing
    return float(math.atan2(facing[1], facing[0]))


class ViewpointEstimator:
    """Pools the torso's level direction over the frames the hand rests; `yaw_rad` is the
    facing estimate."""

    def __init__(self, params: ViewpointParams, intrinsics: dict, shirt_rgb, table_rgb) -> None:
        self.p = params
        self.intr = intrinsics
        self.shirt_rgb, self.table_rgb = shirt_rgb, table_rgb
        self._rest_m: np.ndarray | None = None
        self._sum = np.zeros(2)
        self.frames = 0

    def observe(self, images: dict[str, np.ndarray], skins: dict[str, np.ndarray], hand_m,
                still: bool, eye_poses: dict[str, np.ndarray]) -> None:
        """One frame: the (smoothed) eye images and skin masks, the hand's 3-D point, whether
        the hand is still, and the eyes' poses (own model)."""
        if hand_m is None:
            return
        hand_m = np.asarray(hand_m, float)
        if self._rest_m is None:
            self._rest_m = hand_m.copy()  # the demonstration starts with the hand at rest
        if not still or np.linalg.norm(hand_m - self._rest_m) > self.p.rest_radius_m:
            return
        found = []
        for eye in ("left", "right"):
            line = torso_line_px(images[eye], skins[eye], self.shirt_rgb, self.table_rgb, self.p)
            level = None if line is None else level_direction(*line, eye_poses[eye],
                                                              self.intr[eye])
            if level is None:
                return
            found.append(level if level[1] >= 0 else -level)  # one sign: towards robot's left
        for level in found:
            self._sum += level
        self.frames += 1

    @property
    def yaw_rad(self) -> float:
        """The facing estimate (the prior until a resting frame was measured)."""
        if self.frames == 0 or np.linalg.norm(self._sum) < 1e-9:
            return self.p.prior_yaw_rad
        return facing_of(self._sum)
