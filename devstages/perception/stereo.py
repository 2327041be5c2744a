"""Stereo geometry from the head's own kinematics: fixation point and two-ray triangulation.

The fixation point is the midpoint of the common perpendicular of the two optical axes (FACTS:
gaze and vergence). It is undefined when the axes are parallel and badly conditioned when they
nearly are (far targets) or diverge; then the estimate is put at `far_m` along the mean gaze
direction and flagged, instead of returning a point kilometres away or behind the head.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from devstages.perception.camera import Intrinsics, pixel_ray


@dataclass(frozen=True)
class RayPoint:
    point_m: np.ndarray  # (3,) world frame
    gap_m: float  # length of the common perpendicular (0 when the rays intersect)
    range_m: float  # distance of the point from the midpoint of the ray origins
    degenerate: bool  # near-parallel or diverging rays: point_m is the far fallback


def closest_point_of_rays(o1, d1, o2, d2, *, min_angle_rad: float = 1e-3,
                          far_m: float = 5.0) -> RayPoint:
    """Midpoint of the common perpendicular of rays o + t d (t >= 0)."""
    o1, o2 = np.asarray(o1, float), np.asarray(o2, float)
    d1 = np.asarray(d1, float) / np.linalg.norm(d1)
    d2 = np.asarray(d2, float) / np.linalg.norm(d2)
    mid_origin = 0.5 * (o1 + o2)
    w = o1 - o2
    b = float(d1 @ d2)
    denom = 1.0 - b * b  # = sin^2 of the angle between the rays
    if denom > math.sin(min_angle_rad) ** 2:
        d, e = float(d1 @ w), float(d2 @ w)
        t1 = (b * e - d) / denom
        t2 = (e - b * d) / denom
        if t1 > 0.0 and t2 > 0.0:
            p1, p2 = o1 + t1 * d1, o2 + t2 * d2
            point = 0.5 * (p1 + p2)
            rng = float(np.linalg.norm(point - mid_origin))
            if rng <= far_m:
                return RayPoint(point, float(np.linalg.norm(p1 - p2)), rng, False)
    direction = d1 + d2
    direction /= np.linalg.norm(direction)
    return RayPoint(mid_origin + far_m * direction, float("nan"), far_m, True)


def fixation_point(left_from_camera: np.ndarray, right_from_camera: np.ndarray,
                   **kwargs) -> RayPoint:
    """The point nearest both optical axes (camera +z) given the two 4x4 world<-camera poses."""
    return closest_point_of_rays(left_from_camera[:3, 3], left_from_camera[:3, 2],
                                 right_from_camera[:3, 3], right_from_camera[:3, 2], **kwargs)


def triangulate(uv_left_px, uv_right_px, left_from_camera: np.ndarray,
                right_from_camera: np.ndarray, intr_left: Intrinsics, intr_right: Intrinsics,
                **kwargs) -> RayPoint:
    """3-D point seen at pixel uv_left in the left eye and uv_right in the right eye."""
    o1, d1 = pixel_ray(uv_left_px, left_from_camera, intr_left)
    o2, d2 = pixel_ray(uv_right_px, right_from_camera, intr_right)
    return closest_point_of_rays(o1, d1, o2, d2, **kwargs)


def point_on_ray_near(origin, direction, guess_m) -> np.ndarray:
    """The point of a ray closest to a guess: depth for a target seen by one eye only."""
    direction = np.asarray(direction, float) / np.linalg.norm(direction)
    t = max(float((np.asarray(guess_m, float) - origin) @ direction), 0.05)
    return np.asarray(origin, float) + t * direction


def vergence_for_distance_rad(distance_m: float, baseline_m: float) -> float:
    """Vergence angle needed to fixate a point straight ahead: 2 atan(b / 2d)."""
    return 2.0 * math.atan(baseline_m / (2.0 * distance_m))


def distance_for_vergence_m(vergence_rad: float, baseline_m: float) -> float:
    """Inverse of `vergence_for_distance_rad` (inf for zero or negative vergence)."""
    if vergence_rad <= 0.0:
        return math.inf
    return baseline_m / (2.0 * math.tan(vergence_rad / 2.0))
