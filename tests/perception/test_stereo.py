import math

import numpy as np

from devstages.perception.camera import Intrinsics, project
from devstages.perception.stereo import (closest_point_of_rays, distance_for_vergence_m,
                                         fixation_point, triangulate, vergence_for_distance_rad)


def _look_at(eye, target):
    """world<-camera pose with +z towards target, +y down."""
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, y, z], axis=1)
    pose[:3, 3] = eye
    return pose


def test_fixation_point_of_converging_eyes():
    target = np.array([0.45, 0.05, 0.9])
    left = _look_at(np.array([0.0, 0.034, 1.0]), target)
    right = _look_at(np.array([0.0, -0.034, 1.0]), target)
    rp = fixation_point(left, right)
    assert not rp.degenerate
    assert np.linalg.norm(rp.point_m - target) < 1e-9
    assert rp.gap_m < 1e-9


def test_skew_rays_give_the_midpoint_of_the_common_perpendicular():
    rp = closest_point_of_rays([-1, 0, 0], [1, 0, 0], [0, -1, 1], [0, 1, 0])
    assert np.allclose(rp.point_m, [0, 0, 0.5]) and math.isclose(rp.gap_m, 1.0)


def test_near_parallel_and_diverging_axes_fall_back_to_far_point():
    o1, o2 = np.array([0, 0.034, 1.0]), np.array([0, -0.034, 1.0])
    parallel = closest_point_of_rays(o1, [1, 0, 0], o2, [1, 1e-5, 0], far_m=5.0)
    assert parallel.degenerate and np.allclose(parallel.point_m, [5.0, 0, 1.0], atol=1e-3)
    diverging = closest_point_of_rays(o1, [1, 0.05, 0], o2, [1, -0.05, 0], far_m=5.0)
    assert diverging.degenerate and diverging.point_m[0] > 4.9


def test_triangulate_from_pixels():
    intr = Intrinsics.from_vertical_fov(160, 120, 50.0)
    left = _look_at(np.array([0.0, 0.034, 1.0]), [0.5, 0.0, 0.9])
    right = _look_at(np.array([0.0, -0.034, 1.0]), [0.5, 0.0, 0.9])
    point = np.array([0.42, 0.07, 0.95])
    uv_l, _ = project(point, left, intr)
    uv_r, _ = project(point, right, intr)
    rp = triangulate(uv_l[0], uv_r[0], left, right, intr, intr)
    assert np.linalg.norm(rp.point_m - point) < 1e-9


def test_vergence_distance_round_trip():
    v = vergence_for_distance_rad(0.5, 0.068)
    assert math.isclose(v, 2 * math.atan(0.068 / 1.0))
    assert math.isclose(distance_for_vergence_m(v, 0.068), 0.5)
    assert distance_for_vergence_m(0.0, 0.068) == math.inf
