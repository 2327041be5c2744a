"""Baltazar's hand closes on an object on the table and lifts it by friction (no constraint)."""

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from devstages.sim.scene_config import ImageConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


def _ik_hand_down(chain, target_m, q_start):
    """Arm posture putting the hand centre at target_m with the hand pointing down."""
    def residual(q):
        pose = chain.pose(q)
        return np.concatenate([pose[:3, 3] - target_m, 0.3 * (pose[:3, 2] - (0, 0, 1))])
    rng = np.random.default_rng(0)
    best = None
    for k in range(8):
        q0 = q_start if k == 0 else rng.uniform(chain.lower, chain.upper)
        fit = least_squares(residual, q0, bounds=(chain.lower, chain.upper))
        if best is None or fit.cost < best.cost:
            best = fit
    return best.x


@pytest.mark.parametrize("shape,size_m", [("sphere", 0.045), ("box", 0.04),
                                          ("cylinder", 0.04)])
def test_hand_closes_and_lifts(shape, size_m):
    scene = SceneConfig(image=ImageConfig(width_px=64, height_px=48), objects=(
        ObjectConfig(name="thing", shape=shape, size_m=size_m, position_m=(0.30, -0.10, 0.0)),))
    with World.open(scene, BALTAZAR, seed=0) as world:
        chain = world.chain("hand")
        start = world.truth.object_position("thing")
        q_grasp = _ik_hand_down(chain, start, np.array(world.robot.home["arm"]))
        q_lift = _ik_hand_down(chain, start + [0, 0, 0.06], q_grasp)
        world.set_joints("arm", _ik_hand_down(chain, start + [0, 0, 0.08], q_grasp))
        world.step(60)
        world.command_joints("arm", q_grasp)
        world.step(240)
        assert max(world.touch().values()) < 200  # came down around it, not crushing
        world.command_joints("hand", world.groups["hand"].upper_rad)  # close
        world.step(120)
        touch = world.touch()
        assert touch["fingers"] > 5 and touch["thumb"] > 5, touch
        world.command_joints("arm", q_lift)
        world.step(360)  # lift, then hold for a second
        world.step(240)
        lifted = world.truth.object_position("thing")
        print(shape, "lift_m", lifted[2] - start[2], "touch_N", touch)
        assert lifted[2] - start[2] > 0.04  # 6 cm commanded; ~5 cm measured
        assert np.linalg.norm(lifted - world.truth.hand_position()) < 0.04
        # open: it drops back onto the table
        world.command_joints("hand", world.groups["hand"].lower_rad)
        world.step(240)
        assert world.truth.object_position("thing")[2] < start[2] + 0.01
