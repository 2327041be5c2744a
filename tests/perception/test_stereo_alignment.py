"""The head's vertical stereo misalignment, learned from what both eyes see: on synthetic pairs
whose right image sits 3 px low (eye cameras askew), every ball splits into a disparity 'ghost'
under the model's own mapping; after a few glances the learned offset removes the ghosts."""

import numpy as np

from devstages.control.gaze import fixation_error_px
from devstages.perception.stereo_alignment import VerticalAlignment
from devstages.perception.stereo_objects import detect, eye_masks

from tests.perception.test_disparity import CHANNELS, INTR, PALETTE, RED, _pair

SHIFT_PX = 3


def _glance(rng):
    balls = [(np.array([rng.uniform(-0.06, 0.06), rng.uniform(-0.04, 0.04),
                        rng.uniform(0.25, 0.4)]), 0.025, RED),
             (np.array([rng.uniform(-0.1, -0.07), 0.03, 0.3]), 0.02, PALETTE["blue"])]
    images, geometry = _pair(balls, fixate=[0.0, 0.0, 0.3])
    images["right"] = np.roll(images["right"], SHIFT_PX, axis=0)
    for eye in images:
        noisy = images[eye].astype(float) + rng.normal(0.0, 8.0, images[eye].shape)
        images[eye] = np.clip(noisy, 0, 255).astype(np.uint8)
    return images, geometry


def test_learned_vertical_offset_removes_the_disparity_ghosts():
    rng = np.random.default_rng(0)
    alignment = VerticalAlignment()
    for _ in range(4):
        images, geometry = _glance(rng)
        alignment.observe(eye_masks(images, PALETTE), geometry)
    assert abs(alignment.offset_px - SHIFT_PX) < 0.3
    raw_counts, aligned_counts = [], []
    for _ in range(4):
        images, geometry = _glance(rng)
        raw_counts.append(len(detect(images, geometry, CHANNELS, PALETTE)))
        aligned_counts.append(len(detect(images, alignment.apply(geometry), CHANNELS, PALETTE)))
    assert min(raw_counts) > 2  # the model's mapping alone sees ghosts
    assert aligned_counts == [2, 2, 2, 2]


def test_no_offset_is_learned_from_an_aligned_head():
    rng = np.random.default_rng(1)
    alignment = VerticalAlignment()
    for _ in range(4):
        balls = [(np.array([rng.uniform(-0.06, 0.06), 0.0, rng.uniform(0.25, 0.4)]), 0.025, RED)]
        images, geometry = _pair(balls, fixate=[0.0, 0.0, 0.3])
        alignment.observe(eye_masks(images, PALETTE), geometry)
    assert alignment.samples == 4
    assert abs(alignment.offset_px) < 0.3


def test_fixation_error_leaves_out_the_vertical_disparity_no_eye_movement_removes():
    centre = INTR.centre_px
    # 1.3 px above in one eye, below in the other: the eyes' shared tilt is right
    assert fixation_error_px(centre + [0.2, 1.3], centre + [-0.3, -1.3], INTR, INTR) < 0.31
    # both 1.3 px low: the tilt is wrong
    assert abs(fixation_error_px(centre + [0.0, 1.3], centre + [0.0, 1.3], INTR, INTR) - 1.3) \
        < 1e-9
    # horizontal errors count in each eye (version and vergence are separate)
    assert abs(fixation_error_px(centre + [0.9, 0.0], centre, INTR, INTR) - 0.9) < 1e-9
