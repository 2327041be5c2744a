import numpy as np
import pytest

from devstages.metrics.smoothness import (
    integral_squared_jerk, minimum_jerk_isj, minimum_jerk_trajectory, moving_average, path_ratio)


@pytest.mark.parametrize("distance_m,duration_s,dt_s", [(0.1, 1.0, 0.001), (0.25, 2.0, 0.01),
                                                        (0.05, 0.5, 0.002)])
def test_isj_of_sampled_minimum_jerk_matches_720_d2_over_t5(distance_m, duration_s, dt_s):
    start = np.array([0.1, 0.2, 0.0])
    direction = np.array([1.0, 2.0, -2.0]) / 3.0
    traj = minimum_jerk_trajectory(start, start + distance_m * direction, duration_s, dt_s)
    isj = integral_squared_jerk(traj, dt_s)
    assert isj == pytest.approx(minimum_jerk_isj(distance_m, duration_s), rel=0.02)


def test_path_ratio_and_filter():
    line = np.linspace([0, 0, 0], [1, 0, 0], 11)
    assert path_ratio(line) == pytest.approx(1.0)
    corner = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    assert path_ratio(corner) == pytest.approx(2 / np.sqrt(2))
    np.testing.assert_allclose(moving_average(line, 5), line, atol=0.25)
    np.testing.assert_allclose(moving_average(line, 5)[3:-3], line[3:-3], atol=1e-12)


def test_a_step_of_acceleration_costs_more_at_a_finer_step():
    """The VITE onset problem (FACTS.md): ISJ of a motion starting with an acceleration jump ~ 1/dt."""
    def isj(dt):
        t = np.arange(0, 1 + dt / 2, dt)
        rest_then_accelerate = np.concatenate([np.zeros(3), 0.5 * t ** 2])[:, None]
        return integral_squared_jerk(rest_then_accelerate, dt, pad_at_rest=False)
    assert isj(0.001) / isj(0.01) == pytest.approx(10.0, rel=0.05)


def test_velocity_jump_separates_a_velocity_step_from_an_acceleration_kink():
    from devstages.control.vite import Vite, go_signal
    from devstages.metrics.smoothness import velocity_jump

    def trace(second_order: bool):
        v = Vite(position=np.zeros(2), target=np.array([0.1, 0.0]), alpha=0.04, beta=0.01,
                 go_ramp_steps=40)
        pos, out = np.zeros(2), [np.zeros(2)]
        for k in range(400):
            if k == 60:
                v.target = np.array([0.0, 0.1])
            if second_order:
                v.step()
                out.append(v.velocity.copy())
            else:  # first order, GO-gated: velocity proportional to the error, steps at the switch
                vel = go_signal(k, 40) * 0.02 * (v.target - pos)
                pos = pos + vel
                out.append(vel)
        return np.array(out)

    smooth, _ = velocity_jump(trace(True), 60)
    stepped, _ = velocity_jump(trace(False), 60)
    assert smooth < 1.5
    assert stepped > 10.0


def _vite_trace(go_ramp_steps: int, steps: int = 400) -> np.ndarray:
    from devstages.control.vite import Vite

    v = Vite(position=np.zeros(3), target=np.array([0.12, -0.05, 0.04]), alpha=0.04, beta=0.01,
             go_ramp_steps=go_ramp_steps)
    return np.vstack([np.zeros(3)] + [v.step().copy() for _ in range(steps)])


def test_onset_peak_jerk_of_minimum_jerk_is_its_analytic_onset_jerk():
    """A min-jerk movement's jerk is largest at onset, 60 D / T^3, and falls from there: cutting the
    trace at the end of the onset window and padding it at rest would invent a stop at the cut
    (the moving hand halted in one step), whose jerk is many times larger."""
    from devstages.metrics.smoothness import onset_peak_jerk

    dt, duration, distance = 0.0125, 4.0, 0.15
    traj = minimum_jerk_trajectory(np.zeros(3), np.array([distance, 0.0, 0.0]), duration, dt)
    peak = onset_peak_jerk(traj, dt, 12)
    assert peak == pytest.approx(60.0 * distance / duration ** 3, rel=0.05)


def test_onset_peak_jerk_ignores_what_follows_the_onset_window():
    from devstages.metrics.smoothness import jerk, onset_peak_jerk

    dt = 0.0125
    for ramp in (0, 40):
        full = _vite_trace(ramp)
        peak = onset_peak_jerk(full, dt, 12)
        # the same samples, whatever comes long after the window: the trace cut at 40 samples
        assert onset_peak_jerk(full[:40], dt, 12) == pytest.approx(peak, rel=1e-12)
        # and not the peak of the cut-and-padded window (the artefact the metric once measured)
        cut = np.linalg.norm(jerk(full[:12], dt), axis=1).max()
        assert cut > 1.5 * peak
    # VITE without GO: the acceleration steps at onset; the GO ramp removes that step
    ratio = onset_peak_jerk(_vite_trace(40), dt, 12) / onset_peak_jerk(_vite_trace(0), dt, 12)
    assert ratio < 0.05


def test_minimum_jerk_ratio_is_one_for_minimum_jerk_over_the_window_and_a_bound_otherwise():
    from devstages.metrics.smoothness import minimum_jerk_ratio

    dt, start, end = 0.0125, np.array([0.1, 0.2, 0.0]), np.array([0.25, 0.1, 0.05])
    whole = minimum_jerk_trajectory(start, end, 5.0, dt)
    assert minimum_jerk_ratio(whole, dt) == pytest.approx(1.0, rel=0.02)
    half = minimum_jerk_trajectory(start, end, 2.5, dt)  # the same move in half the window
    rested = np.vstack([half, np.repeat(half[-1:], len(whole) - len(half), axis=0)])
    assert minimum_jerk_ratio(rested, dt) == pytest.approx(2.0 ** 5, rel=0.03)
    assert minimum_jerk_ratio(_vite_trace(40), dt) > 1.0
