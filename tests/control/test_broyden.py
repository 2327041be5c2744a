"""The Broyden image-Jacobian estimate and the servo control law, without the simulator."""

import numpy as np
import pytest

from devstages.control.broyden import (BroydenServo, JacobianMemory, broyden_update,
                                       condition_number, control_step, exploratory_jacobian)


def test_broyden_update_recovers_a_known_linear_map_from_random_moves():
    rng = np.random.default_rng(0)
    true = rng.normal(0.0, 50.0, (4, 3))  # px per rad, two eyes stacked
    jac = np.zeros((4, 3))
    errors = []
    for _ in range(60):
        dtheta = rng.normal(0.0, 0.05, 3)
        jac = broyden_update(jac, dtheta, true @ dtheta, alpha=1.0)
        errors.append(np.linalg.norm(jac - true) / np.linalg.norm(true))
    assert errors[0] > 0.3          # one rank-one update cannot know the whole map
    assert errors[-1] < 1e-6        # random directions pin it down exactly


def test_broyden_update_secant_condition_and_noise_tolerance():
    rng = np.random.default_rng(1)
    true = rng.normal(0.0, 50.0, (4, 3))
    jac = true + rng.normal(0.0, 20.0, (4, 3))
    dtheta = rng.normal(0.0, 0.05, 3)
    updated = broyden_update(jac, dtheta, true @ dtheta, alpha=1.0)
    assert np.allclose(updated @ dtheta, true @ dtheta)  # alpha = 1: the move is explained
    # with 0.3 px of pixel noise (10 % of a move's dy) and alpha = 0.5 it stays near the truth:
    # Broyden tracks the latest moves, so its noise floor is a fraction of the noise per move
    jac = np.zeros((4, 3))
    for _ in range(200):
        d = rng.normal(0.0, 0.05, 3)
        jac = broyden_update(jac, d, true @ d + rng.normal(0.0, 0.3, 4), alpha=0.5)
    assert np.linalg.norm(jac - true) / np.linalg.norm(true) < 0.25
    # a move too short to carry information leaves J unchanged
    assert np.array_equal(broyden_update(jac, np.zeros(3), np.ones(4)), jac)


@pytest.mark.parametrize("law", ["exponential", "linear"])
def test_servo_converges_on_a_nonlinear_plant_from_a_rough_jacobian(law):
    rng = np.random.default_rng(2)
    a = rng.normal(0.0, 40.0, (4, 3))

    def plant(theta):  # a smooth nonlinear "camera": what the Jacobian must track
        return a @ theta + 15.0 * np.sin(2.0 * theta).sum() * np.ones(4)

    theta = np.zeros(3)
    goal = plant(np.array([0.2, -0.15, 0.1]))
    exact = a + 30.0 * np.outer(np.ones(4), np.cos(2.0 * theta))
    servo = BroydenServo(exact * (1 + rng.normal(0, 0.3, exact.shape)), alpha=0.5, law=law,
                         gain=0.6, speed=0.05)
    y = plant(theta)
    for step in range(60):
        if np.max(np.abs(goal - y)) < 0.5:
            break
        dtheta = servo.command(goal - y)
        y_new = plant(theta + dtheta)
        servo.observe(dtheta, y_new - y)
        theta, y = theta + dtheta, y_new
    assert np.max(np.abs(goal - y)) < 0.5, (law, step)
    assert servo.updates > 0


def test_control_law_shapes_and_caps():
    jac = np.diag([100.0, 100.0, 100.0])[[0, 1, 2, 0]]
    err = np.array([50.0, 0.0, 0.0, 50.0])
    full = np.linalg.pinv(jac) @ err
    assert np.allclose(control_step(jac, err, law="exponential", gain=0.5, max_step=9.0),
                       0.5 * full)
    lin = control_step(jac, err, law="linear", speed=0.1)
    assert np.isclose(np.linalg.norm(lin), 0.1) and np.allclose(lin / 0.1, full / np.linalg.norm(full))
    assert np.linalg.norm(control_step(jac, 100 * err, gain=1.0, max_step=0.2)) == pytest.approx(0.2)
    with pytest.raises(ValueError):
        control_step(jac, err, law="quadratic")
    assert condition_number(jac) == pytest.approx(np.sqrt(2.0))


def test_exploratory_moves_give_the_jacobian():
    true = np.arange(12.0).reshape(4, 3)
    moves = 0.04 * np.eye(3)
    assert np.allclose(exploratory_jacobian(moves, moves @ true.T), true)


def test_jacobian_memory_recalls_nearby_refines_and_round_trips(tmp_path):
    mem = JacobianMemory(radius=0.1, joint_names=("a", "b", "c"))
    assert mem.recall([0, 0, 0]) is None
    mem.store([0.0, 0.0, 0.2], np.ones((4, 3)))
    mem.store([0.5, 0.0, 0.2], 2 * np.ones((4, 3)))
    mem.store([0.01, 0.0, 0.2], 3 * np.ones((4, 3)))  # a refinement of the first place
    assert len(mem) == 2 and list(mem.refinements) == [2, 1]
    assert np.all(mem.recall([0.03, 0.0, 0.2]) == 3)
    assert mem.recall([0.25, 0.0, 0.2]) is None        # too far from both
    loaded = JacobianMemory.load(mem.save(tmp_path / "jac"))
    assert loaded.kind == "image_jacobian" and loaded.joint_names == ("a", "b", "c")
    assert np.array_equal(loaded.jacobians, mem.jacobians) and loaded.radius == 0.1
