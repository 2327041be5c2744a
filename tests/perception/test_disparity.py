"""Disparity channels on synthetic stereo pairs: flat-coloured discs drawn by exact projection
through two verged cameras, so depths and image positions are known."""

import math

import numpy as np

from devstages.perception.camera import Intrinsics, project
from devstages.perception.disparity import ChannelSet, StereoGeometry
from devstages.perception.stereo_objects import detect

RED = (220, 30, 30)
PALETTE = {"red": RED, "blue": (30, 70, 220)}
INTR = Intrinsics.from_vertical_fov(128, 96, 55.0)
BASELINE_M = 0.068


def _camera(x_m: float, look_at) -> np.ndarray:
    """World <- camera (OpenCV) at (x, 0, 0) looking at a point (world: z forward, y down)."""
    eye = np.array([x_m, 0.0, 0.0])
    z = np.asarray(look_at, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, np.cross(z, x), z, eye
    return pose


def _render(pose, spheres) -> np.ndarray:
    """Grey background, spheres as flat discs, far ones first (the near one occludes)."""
    image = np.full((INTR.height_px, INTR.width_px, 3), 90, np.uint8)
    vv, uu = np.mgrid[0:INTR.height_px, 0:INTR.width_px] + 0.5
    order = sorted(spheres, key=lambda s: -np.linalg.norm(s[0] - pose[:3, 3]))
    for centre, radius, rgb in order:
        uv, depth = project(centre, pose, INTR)
        r_px = INTR.fx_px * radius / depth[0]
        image[(uu - uv[0, 0]) ** 2 + (vv - uv[0, 1]) ** 2 <= r_px ** 2] = rgb
    return image


def _pair(spheres, fixate):
    left, right = _camera(-BASELINE_M / 2, fixate), _camera(BASELINE_M / 2, fixate)
    images = {"left": _render(left, spheres), "right": _render(right, spheres)}
    return images, StereoGeometry(left, right, INTR, INTR)


CHANNELS = ChannelSet.uniform_in_disparity(0.15, 1.5, 1.0, INTR, BASELINE_M)


def test_two_objects_of_one_colour_at_different_depths_are_told_apart_by_disparity():
    """A red ball 0.35 m away partly in front of a red ball 0.55 m away: one colour region in
    each image, two objects at their own depths."""
    near = np.array([0.0, 0.0, 0.35])
    far = np.array([0.045, -0.02, 0.55])
    images, geometry = _pair([(near, 0.025, RED), (far, 0.03, RED)], fixate=near)
    found = sorted(detect(images, geometry, CHANNELS, PALETTE), key=lambda d: d.point_m[2])
    assert len(found) == 2
    assert abs(found[0].point_m[2] - 0.35) < 0.03 and abs(found[1].point_m[2] - 0.55) < 0.05
    # each part's 3-D estimate is near its own ball (the visible part of the far one is cut)
    assert np.linalg.norm(found[0].point_m - near) < 0.02
    assert np.linalg.norm(found[1].point_m - far) < 0.04
    assert found[0].part.disparity_px > found[1].part.disparity_px + 3


def test_one_object_is_one_detection_at_its_depth():
    ball = np.array([0.02, 0.01, 0.42])
    images, geometry = _pair([(ball, 0.025, RED)], fixate=[0.0, 0.0, 0.4])
    found = detect(images, geometry, CHANNELS, PALETTE)
    assert len(found) == 1
    assert np.linalg.norm(found[0].point_m - ball) < 0.005


def test_a_same_coloured_twin_seen_by_one_eye_each_is_not_a_ghost():
    """Two red balls side by side at one depth: the false match left-of-one to right-of-other (a
    ghost nearer than both) must not be reported; both real balls are."""
    a, b = np.array([-0.03, 0.0, 0.45]), np.array([0.03, 0.0, 0.45])
    images, geometry = _pair([(a, 0.02, RED), (b, 0.02, RED)], fixate=[0.0, 0.0, 0.45])
    found = detect(images, geometry, CHANNELS, PALETTE)
    assert len(found) == 2
    for d in found:
        assert min(np.linalg.norm(d.point_m - a), np.linalg.norm(d.point_m - b)) < 0.01


def test_channels_are_uniform_in_disparity():
    ch = ChannelSet.uniform_in_disparity(0.2, 1.0, 1.0, INTR, BASELINE_M)
    disparities = INTR.fx_px * BASELINE_M / ch.depths_m
    steps = -np.diff(disparities)
    assert np.allclose(steps, steps[0]) and steps[0] <= 1.0
    assert math.isclose(ch.depths_m[0], 0.2) and math.isclose(ch.depths_m[-1], 1.0)
