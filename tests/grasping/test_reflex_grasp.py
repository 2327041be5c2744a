"""World level: the grasp posture family reaches a block at a fixed place, the hand closes on touch
and lifts it by friction (no constraint), with the stage's own motion code."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from devstages.control.reflex_grasp import GraspFamily
from devstages.sim.scene_config import ImageConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World
from devstages.grasping.bench import GraspBench, GraspBenchParams

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


def _ctx(world):
    return SimpleNamespace(world=world, products={}, log=lambda *a, **k: None,
                           log_images=lambda *a, **k: None)


def test_grasp_family_keeps_the_orientation_and_solves_positions():
    with World.open(SceneConfig(), BALTAZAR, seed=0) as world:
        family = GraspFamily(world.chain("hand"), world.groups["arm"].joint_names)
        servo, err = family.solve([0.30, -0.18, 0.67], (0.8, -0.3, 1.0))
        assert err < 1e-3
        axis = family.approach_axis(servo)
        assert np.isclose(axis[2], -np.sin(family.approach_down_rad), atol=1e-4)
        q = family.posture(servo)
        assert np.all(q >= family.lower - 1e-9) and np.all(q <= family.upper + 1e-9)
        # a warm start stuck against the wrist's limit (a residual of 0.9 before the fix, kept
        # and carried into every later posture) is not kept: the same posture comes back
        for stuck in ((-1.5, 0.0), (-1.5, -1.0)):
            family._wrist = np.array(stuck)
            assert np.allclose(family.posture(servo), q, atol=1e-4)
            assert np.abs(family._orientation_residual(family.posture(servo))).max() < 1e-5


BLOCK_SCENE = SceneConfig(image=ImageConfig(width_px=64, height_px=48), objects=(
    ObjectConfig(name="block", shape="box", colour="green", size_m=0.04,
                 position_m=(0.30, -0.18, 0.0)),))


def test_a_block_at_a_fixed_place_is_grasped_on_touch_and_lifted():
    with World.open(BLOCK_SCENE, BALTAZAR, seed=0) as world:
        ctx = _ctx(world)
        bench = GraspBench(GraspBenchParams(), ctx)
        start = bench._setup_trial(world, "block", 0.30, -0.18)
        grasp, pre, via, _ = bench.grasp_plan(start)  # the test aims with truth
        bench.reach_pregrasp(ctx, pre, via)
        assert max(world.touch().values()) == 0.0       # hovering, nothing touched yet
        move = bench.reach(ctx, bench.family.posture(grasp), reflex=True)
        assert move.touched                              # the reflex fired during the approach
        out = bench.close_lift_hold(ctx, move.touch_step)
        assert 0 < out["touch_to_close_steps"] < 120
        assert out["lifted_hand"] and bench.feels_held(world)  # the jaws feel it up there
        held = bench._score_hold(world, "block", start)
        assert held["lifted"] and held["min_rise_m"] > 0.05, held
        assert world._client.getNumConstraints() == 0   # friction, never a weld
        # let go: it falls back to the table, and the hand feels it gone
        world.command_joints("hand", world.groups["hand"].lower_rad)
        world.step(240)
        assert world.truth.object_position("block")[2] < start[2] + 0.01
        assert not bench.feels_held(world)


def test_a_grasp_that_closes_on_nothing_is_felt_and_not_lifted():
    """Jaws closed 12 cm beside the block: no squeeze, so (lift_empty False) no lift; withdraw
    takes the open hand back to rest without moving the block."""
    with World.open(BLOCK_SCENE, BALTAZAR, seed=0) as world:
        ctx = _ctx(world)
        bench = GraspBench(GraspBenchParams(), ctx)
        start = bench._setup_trial(world, "block", 0.30, -0.18)
        grasp, pre, via, _ = bench.grasp_plan(start + np.array([0.0, -0.12, 0.0]))
        bench.reach_pregrasp(ctx, pre, via)
        bench.reach(ctx, bench.family.posture(grasp))
        hand_z = world.truth.hand_position()[2]
        out = bench.close_lift_hold(ctx, bench.physics_steps, lift_empty=False)
        assert out == {"touch_to_close_steps": -1, "lifted_hand": False}
        assert not bench.feels_held(world)
        assert abs(world.truth.hand_position()[2] - hand_z) < 0.01  # it did not lift
        bench.withdraw(ctx, 0.06)
        rest = np.array(GraspBenchParams().arm_rest_rad)
        assert np.max(np.abs(world.read_joints("arm") - rest)) < 0.1
        assert np.linalg.norm(world.truth.object_position("block") - start) < 0.005
