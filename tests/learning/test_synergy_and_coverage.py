"""The palm-holding synergy, the coverage query, the palm reach and the robust regression,
on baltazar's own chains (no stepping, no rendering)."""

from pathlib import Path

import numpy as np
import pytest

from devstages.learning.arm_head_map import ArmHeadMap, FixationFrame, LocalLinearRegressor
from devstages.stages.arm_head_map.params import ArmHeadMapParams, build_synergy

FRAME = FixationFrame((0.08, 0.0, 0.95), 0.068)
ROBOT = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


@pytest.fixture(scope="module")
def world():
    from devstages.sim.scene_config import SceneConfig
    from devstages.sim.world import World

    with World.open(SceneConfig(objects=()), ROBOT, seed=0) as w:
        yield w


@pytest.fixture(scope="module")
def synergy(world):
    return build_synergy(ArmHeadMapParams(), world)


def _exact_map(world, synergy, n, seed=0) -> ArmHeadMap:
    """A map from exact self-observation: the marker's true position for random z."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(-1, 1, (n, 3))
    q = synergy.posture(z)
    marker = world.chain("hand_marker")
    m = ArmHeadMap(synergy, FRAME)
    m.add(FRAME.coords(np.array([marker.position(qi) for qi in q])), q, latents=z)
    return m


def test_the_synergy_holds_the_palm_level_and_its_latents_are_exact(world, synergy):
    palm = world.chain("hand")
    rng = np.random.default_rng(1)
    for z in rng.uniform(-1, 1, (40, 3)):
        q = synergy.posture(z)
        rotation = palm.pose(q)[:3, :3]
        approach, jaws = rotation @ [0, 0, -1.0], rotation @ [0, 1.0, 0]
        assert abs(approach[2]) < 1e-4 and abs(jaws[2]) < 1e-4  # fingers and jaws horizontal
        assert np.all(q >= synergy.lower_rad - 1e-9) and np.all(q <= synergy.upper_rad + 1e-9)
    z = rng.uniform(-0.8, 0.8, (10, 3))
    assert np.allclose(synergy.latent(synergy.posture(z)), z, atol=1e-6)


def test_the_babbled_hand_covers_the_near_table_top(world, synergy):
    """Palm centres from 1.5 cm above a resting 4-5 cm object's centre, over the table."""
    palm = world.chain("hand")
    points = np.array([palm.position(q) for q in
                       synergy.posture(np.random.default_rng(2).uniform(-1, 1, (300, 3)))])
    top = world.table.top_z_m
    assert points[:, 2].min() < top + 0.04 and points[:, 2].min() > top + 0.02
    assert points[:, 0].min() < 0.2 and points[:, 0].max() > 0.32
    assert points[:, 1].min() < -0.3 and points[:, 1].max() > -0.05


def test_coverage_margin_is_positive_inside_and_negative_outside(world, synergy):
    m = _exact_map(world, synergy, 200)
    babbled = FRAME.point(m.head_coords)
    centre = babbled.mean(axis=0)
    assert m.coverage_margin(FRAME.coords(centre)) > 0.01
    far = centre + np.array([0.0, 0.0, 0.3])
    assert m.coverage_margin(FRAME.coords(far)) < -0.1
    both = m.coverage_margin(FRAME.coords(np.stack([centre, far])))
    assert both.shape == (2,) and both[0] > 0 > both[1]
    # a wrong fixation far away does not grow the region
    m.add(FRAME.coords(far)[None], synergy.posture(np.zeros(3))[None])
    assert m.coverage_margin(FRAME.coords(centre + [0.0, 0.0, 0.2])) < 0
    assert ArmHeadMap(synergy, FRAME).coverage_margin(FRAME.coords(centre)) == -np.inf


def test_arm_for_palm_point_puts_the_palm_not_the_marker_there(world, synergy):
    m = _exact_map(world, synergy, 400)
    marker, palm = world.chain("hand_marker"), world.chain("hand")
    rng = np.random.default_rng(3)
    palm_errors, marker_errors = [], []
    for z in rng.uniform(-0.6, 0.6, (10, 3)):
        target = palm.position(synergy.posture(z))
        q, marker_point = m.arm_for_palm_point(target, marker, palm)
        palm_errors.append(np.linalg.norm(palm.position(q) - target))
        marker_errors.append(np.linalg.norm(palm.position(m.arm_for_point(target)) - target))
        assert np.linalg.norm(marker_point - target) > 0.04  # the marker is ~5 cm off the palm
        assert m.palm_coverage_margin(target, marker, palm) > -0.005
    assert np.mean(palm_errors) < 0.005
    assert np.mean(marker_errors) > 0.03  # aiming the marker instead would miss the palm


def test_robust_regression_ignores_wrong_samples():
    rng = np.random.default_rng(4)
    x = rng.uniform(-1, 1, (300, 3))
    y = x @ np.array([[1.0, 0.2, 0.0], [0.0, 1.0, 0.3], [0.1, 0.0, 1.0]])
    bad = rng.choice(300, 15, replace=False)
    y_bad = y.copy()
    y_bad[bad] += rng.choice([-1.0, 1.0], (15, 3)) * 0.8  # gross errors: wrong fixations
    robust = LocalLinearRegressor(3, 3, k=16, robust=True)
    plain = LocalLinearRegressor(3, 3, k=16, robust=False)
    robust.add(x, y_bad)
    plain.add(x, y_bad)
    queries = x[bad] + rng.normal(0, 0.02, (15, 3))
    truth = queries @ np.array([[1.0, 0.2, 0.0], [0.0, 1.0, 0.3], [0.1, 0.0, 1.0]])
    err_robust = np.linalg.norm(robust.predict(queries) - truth, axis=1).mean()
    err_plain = np.linalg.norm(plain.predict(queries) - truth, axis=1).mean()
    assert err_robust < 0.3 * err_plain and err_robust < 0.1


def test_a_saved_map_keeps_its_palm_hold(world, synergy, tmp_path):
    m = _exact_map(world, synergy, 50)
    loaded = ArmHeadMap.load(m.save(tmp_path / "map"))
    z = np.array([0.3, -0.5, 0.2])
    assert loaded.synergy.hold is not None
    assert np.allclose(loaded.synergy.posture(z), synergy.posture(z))
    h = m.head_coords[3]
    assert np.allclose(loaded.arm_for_head(h), m.arm_for_head(h))
    assert np.isclose(loaded.coverage_margin(h), m.coverage_margin(h))


def test_the_palm_hold_solved_on_a_kept_prefix_is_the_plain_solve_bit_for_bit(synergy):
    """PalmHold.solve carries the joints before the wrist once (the chain's prefix pose): the
    postures of whole forward passes, bit for bit."""
    hold = synergy.hold

    def plain_solve(q_arm, lower, upper, iterations=8, tol=1e-6):
        q = np.array(q_arm, float)
        idx = list(hold.joint_indices)
        for _ in range(iterations):
            err = hold.errors(q, hold.chain.pose)
            if np.max(np.abs(err)) < tol:
                break
            jac = np.empty((2, 2))
            for k, j in enumerate(idx):
                dq = q.copy()
                dq[j] += 1e-6
                jac[:, k] = (hold.errors(dq, hold.chain.pose) - err) / 1e-6
            step = np.linalg.solve(jac.T @ jac + 1e-6 * np.eye(2), -jac.T @ err)
            q[idx] = np.clip(q[idx] + step, lower[idx], upper[idx])
        return q

    rng = np.random.default_rng(5)
    for z in rng.uniform(-1.2, 1.2, (60, 3)):
        q = np.clip(synergy.centre_rad + synergy.matrix @ np.clip(z, -1, 1), synergy.lower_rad,
                    synergy.upper_rad)
        want = plain_solve(q, synergy.lower_rad, synergy.upper_rad)
        assert synergy.posture(z).tobytes() == want.tobytes()
