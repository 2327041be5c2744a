import numpy as np

from devstages.perception.tracker import PointTracker


def test_velocity_is_learned_and_prediction_coasts():
    tracker = PointTracker(0.04, measurement_std_m=0.001)
    velocity = np.array([0.1, -0.05, 0.02])
    for k in range(30):
        tracker.step(np.array([0.4, 0.0, 0.8]) + velocity * 0.04 * k)
    assert np.allclose(tracker.velocity_m_s, velocity, atol=0.01)
    before = tracker.position_m
    tracker.step(None)  # occluded: coast on the prediction
    assert tracker.misses == 1
    assert np.allclose(tracker.position_m, before + velocity * 0.04, atol=1e-3)


def test_a_jump_restarts_the_track():
    tracker = PointTracker(0.04)
    for _ in range(5):
        tracker.step(np.array([0.4, 0.0, 0.8]))
    tracker.step(np.array([0.2, 0.3, 0.9]))  # a new target, not a fast one
    assert np.allclose(tracker.position_m, [0.2, 0.3, 0.9]) and np.allclose(tracker.velocity_m_s, 0)
