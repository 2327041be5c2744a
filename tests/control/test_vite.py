import numpy as np

from devstages.control.vite import Vite, go_signal


def run(vite: Vite, steps: int) -> np.ndarray:
    return np.array([vite.step().copy() for _ in range(steps)])


def test_critically_damped_vite_does_not_overshoot():
    for alpha, beta in ((0.04, 0.01), (0.08, 0.02), (0.4, 0.1)):
        v = Vite(position=np.zeros(3), target=np.array([0.1, -0.05, 0.02]), alpha=alpha, beta=beta)
        path = run(v, 2000)
        progress = path @ v.target / (v.target @ v.target)
        assert progress.max() <= 1.0 + 1e-12
        assert np.all(np.diff(progress) >= -1e-15)  # monotone approach
        assert abs(progress[-1] - 1.0) < 1e-3
        # and it moves on the straight line
        off_line = path - progress[:, None] * v.target[None, :]
        assert np.abs(off_line).max() < 1e-12


def test_underdamped_vite_overshoots():
    v = Vite(position=np.zeros(1), target=np.ones(1), alpha=0.04, beta=0.04)
    assert run(v, 2000).max() > 1.0


def test_target_switch_keeps_velocity_continuous():
    v = Vite(position=np.zeros(2), target=np.array([1.0, 0.0]), alpha=0.08, beta=0.02)
    run(v, 40)
    before = v.velocity.copy()
    v.target = np.array([0.0, 1.0])
    v.step()
    change = np.linalg.norm(v.velocity - before)
    # one step can change the velocity by at most alpha*beta*|jump of target| (no jump of v)
    assert change <= 0.08 * 0.02 * np.sqrt(2) * 1.01 + 0.08 * np.linalg.norm(before)


def test_go_signal_ramps_from_zero_and_removes_onset_acceleration_jump():
    assert go_signal(0, 50) == 0.0 and go_signal(50, 50) == 1.0 and go_signal(7, 0) == 1.0
    plain = Vite(position=np.zeros(1), target=np.ones(1), alpha=0.08, beta=0.02)
    ramped = Vite(position=np.zeros(1), target=np.ones(1), alpha=0.08, beta=0.02, go_ramp_steps=50)
    rest = np.zeros(3)
    a_plain = np.diff(np.concatenate([rest, run(plain, 200)[:, 0]]), n=2)
    a_ramped = np.diff(np.concatenate([rest, run(ramped, 200)[:, 0]]), n=2)
    assert a_plain[1] > 0.9 * np.abs(a_plain).max()  # the biggest acceleration is at onset
    assert np.abs(a_ramped[:3]).max() < 0.05 * np.abs(a_plain).max()
    # jerk (change of acceleration per step): a spike at the onset without GO, none with it
    assert np.abs(np.diff(a_ramped)).max() < 0.2 * np.abs(np.diff(a_plain)).max()
