"""The experimenter's self-clearance query: what pybullet's self-collision sees, and no side effect.

A trial set-up asks it whether the body can take a posture; it must agree with the contacts the
simulation itself would make, and must leave the running simulation exactly as it was.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from devstages.sim.scene_config import SceneConfig
from devstages.sim.world import World

ROBOTS = Path(__file__).resolve().parents[2] / "robots"


@pytest.fixture(scope="module")
def world():
    w = World.open(SceneConfig(table=False, objects=()), ROBOTS / "hoap2_arm", seed=0)
    yield w
    w.close()


def _fractions(world, f):
    g = world.groups["arm"]
    return g.lower_rad + np.asarray(f) * (g.upper_rad - g.lower_rad)


def test_clearance_is_positive_at_home_and_negative_inside_the_body(world):
    ex = world.experimenter
    assert 0.0 < ex.self_clearance_m("arm", world.home()["arm"]) < 0.05
    # arm raised and across the body, elbow bent: the forearm in the head
    assert ex.self_clearance_m("arm", _fractions(world, [0.93, 0.2, 0.55, 0.91])) < -0.005
    # arm abducted sideways: far from torso and head
    assert ex.self_clearance_m("arm", _fractions(world, [0.5, 0.95, 0.5, 0.3])) > 0.02
    with pytest.raises(ValueError, match="4 joints"):
        ex.self_clearance_m("arm", [0.0, 0.0])


def test_the_query_leaves_the_simulation_as_it_was(world):
    def run(query: bool):
        world.set_joints("arm", world.home()["arm"])
        world.command_joints("arm", _fractions(world, [0.6, 0.6, 0.6, 0.6]))
        world.step(30)
        if query:
            world.experimenter.self_clearance_m("arm", _fractions(world, [0.93, 0.2, 0.55, 0.91]))
        before = world.truth.joint_state()["arm"]
        world.step(30)
        return before, world.truth.joint_state()["arm"], world.read_joint_velocities("arm")

    plain, queried = run(False), run(True)
    for a, b in zip(plain, queried):
        np.testing.assert_array_equal(a, b)
