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
