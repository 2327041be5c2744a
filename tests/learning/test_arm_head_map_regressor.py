"""The arm-head map on a synthetic 6-dof arm and head frame (no simulator)."""

import numpy as np

from devstages.learning.arm_head_map import (ArmHeadMap, ArmSynergy, FixationFrame, goal_babble,
                                             motor_babble)
from devstages.kinematics import KinematicChain, homogeneous

FRAME = FixationFrame((0.05, 0.0, 0.65), 0.068)


def _arm() -> KinematicChain:
    z, y, x = [0, 0, 1.0], [0, 1.0, 0], [1.0, 0, 0]
    origins = np.stack([homogeneous(translation=[0, -0.15, 0.45]), np.eye(4), np.eye(4),
                        homogeneous(translation=[0.25, 0, 0]), homogeneous(translation=[0.25, 0, 0]),
                        np.eye(4)])
    axes = np.array([y, z, x, y, y, z])
    lo, hi = -np.ones(6) * 2.5, np.ones(6) * 2.5
    return KinematicChain(tuple(f"j{i}" for i in range(6)), origins, axes, (False,) * 6, lo, hi,
                          np.eye(4), homogeneous(translation=[0.05, 0, 0]))


def _synergy(arm) -> ArmSynergy:
    matrix = np.zeros((6, 3))
    matrix[0, 0], matrix[1, 1], matrix[3, 2] = 0.5, 0.5, 0.6
    matrix[4, 2] = -0.3  # the wrist follows the elbow: still three latent coordinates
    return ArmSynergy(arm.joint_names, np.array([0.2, 0.0, 0.0, -1.0, 0.3, 0.0]), matrix,
                      arm.lower, arm.upper)


def _pairs(arm, syn, rng, n):
    z = rng.uniform(-1, 1, (n, 3))
    q = syn.posture(z)
    points = np.array([arm.position(qi) for qi in q])
    return q, points


def test_map_beats_a_constant_predictor_after_200_samples(tmp_path):
    arm, rng = _arm(), np.random.default_rng(0)
    syn = _synergy(arm)
    ahm = ArmHeadMap(syn, FRAME)
    q, points = _pairs(arm, syn, rng, 200)
    ahm.add(FRAME.coords(points), q)
    q_test, p_test = _pairs(arm, syn, rng, 100)
    reach = [np.linalg.norm(arm.position(ahm.arm_for_point(p)) - p) for p in p_test]
    constant = [np.linalg.norm(arm.position(syn.posture(ahm.arm_latents.mean(0))) - p)
                for p in p_test]
    assert np.mean(reach) < 0.15 * np.mean(constant)
    assert np.mean(reach) < 0.02
    look = np.linalg.norm(ahm.point_for_arm(q_test) - p_test, axis=1)
    assert np.mean(look) < 0.02
    loaded = ArmHeadMap.load(ahm.save(tmp_path / "map"))
    assert loaded.samples == 200
    assert np.allclose(loaded.arm_for_point(p_test[0]), ahm.arm_for_point(p_test[0]))


def test_more_samples_help_and_adding_continues():
    arm, rng = _arm(), np.random.default_rng(1)
    syn = _synergy(arm)
    ahm = ArmHeadMap(syn, FRAME)
    _, p_test = _pairs(arm, syn, rng, 60)
    errors = []
    for _ in range(4):
        q, points = _pairs(arm, syn, rng, 100)
        ahm.add(FRAME.coords(points), q)
        errors.append(np.mean([np.linalg.norm(arm.position(ahm.arm_for_point(p)) - p)
                               for p in p_test]))
    assert ahm.samples == 400 and errors[-1] < errors[0]


def test_goal_babbling_proposes_valid_commands():
    arm, rng = _arm(), np.random.default_rng(2)
    syn = _synergy(arm)
    ahm = ArmHeadMap(syn, FRAME)
    for _ in range(60):
        z = goal_babble(ahm, rng, bootstrap=20)
        assert z.shape == (3,) and np.all(np.abs(z) <= 1.0)
        q = syn.posture(z)
        ahm.add(FRAME.coords(arm.position(q))[None], q[None])
    assert ahm.samples == 60
    assert motor_babble(rng).shape == (3,)


def test_fixation_frame_round_trip():
    p = np.array([[0.4, 0.1, 0.5], [0.25, -0.2, 0.7]])
    assert np.allclose(FRAME.point(FRAME.coords(p)), p)
