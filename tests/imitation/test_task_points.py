"""The online task-point detector (seed 4.3) on hand-made cues."""

import numpy as np

from devstages.imitation.task_points import FrameCues, TaskPointDetector


def _cues(frame, quiet=True, positions=None, occluded=()):
    positions = positions or {0: np.zeros(3), 1: np.ones(3)}
    return FrameCues(frame, quiet, True, tuple(occluded), positions)


def test_a_task_point_needs_confirmed_quiet_frames_and_a_new_arrangement():
    det = TaskPointDetector(confirm_frames=3, change_m=0.03)
    marks = [det.step(_cues(k, quiet=k >= 2)) for k in range(8)]
    assert [k for k, m in enumerate(marks) if m] == [4]  # quiet from 2, confirmed at 4
    # busy, then quiet again over the same arrangement: the same task state, no new point
    marks = [det.step(_cues(k, quiet=k >= 12)) for k in range(8, 20)]
    assert not any(marks)
    moved = {0: np.array([0.1, 0.0, 0.0]), 1: np.ones(3)}
    marks = [det.step(_cues(k, quiet=k >= 22, positions=moved)) for k in range(20, 30)]
    points = [m for m in marks if m]
    assert len(points) == 1 and points[0].frame == 24 and points[0].moved == (0,)


def test_the_hand_covering_an_object_or_moving_breaks_a_quiet_stretch():
    det = TaskPointDetector(confirm_frames=3)
    for k in range(10):
        assert det.step(_cues(k, occluded=(1,) if k % 2 else ())) is None
    for k in range(10, 20):
        assert det.step(FrameCues(k, True, k % 3 == 0, (), {0: np.zeros(3)})) is None
