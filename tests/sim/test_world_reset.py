"""world.reset gives every stage the same start whatever ran before it: a fresh simulation (the
old teleport-back reset left Bullet state behind: objects hidden before a reset moved 4 cm
differently after it, and 2000 idle steps 0.06 mm), the same objects to whoever holds them, and
the clock running on."""

from pathlib import Path

import numpy as np
import pytest

from devstages.sim.scene_config import DemonstratorConfig, ImageConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
SCENE = SceneConfig(image=ImageConfig(width_px=32, height_px=24),
                    objects=(ObjectConfig(name="ball", position_m=(0.30, -0.10, 0.0)),
                             ObjectConfig(name="box", shape="box", colour="green",
                                          position_m=(0.36, 0.05, 0.0))),
                    demonstrator=DemonstratorConfig())


def _after_reset(world) -> np.ndarray:
    world.reset(123)
    out = []
    for k in range(500):  # the forearm sweeps through the objects
        world.command_joints("arm", np.array([0.2 + 0.6 * np.sin(k / 80), 0.9, 0, 0.4, 0, 0]))
        world.step(1)
        if k % 50 == 0:
            out.append(np.concatenate([world.truth.object_position(n) for n in ("ball", "box")]))
    return np.array(out)


def test_what_ran_before_a_reset_does_not_change_what_follows():
    with World.open(SCENE, ROBOTS / "baltazar", seed=0) as world:
        fresh = _after_reset(world)
    with World.open(SCENE, ROBOTS / "baltazar", seed=0) as world:
        world.experimenter.hide("ball")
        world.experimenter.recolour("box", "blue")
        world.demonstrator.play([{"action": "pause", "duration_s": 0.1}])
        world.step(2000)
        before_s = world.time_s
        demo = world.demonstrator
        after = _after_reset(world)
        assert world.time_s > before_s  # the clock ran on
        assert world.demonstrator is demo and not demo.present  # the same demonstrator, away
        assert world.experimenter.painted_colour("box") == "green"
    np.testing.assert_array_equal(fresh, after)
    assert np.abs(fresh[-1] - fresh[0]).max() > 0.01  # the sweep moved something


def test_continue_clock_only_forward_on_a_new_world():
    with World.open(SCENE, ROBOTS / "baltazar", seed=0) as world:
        world.continue_clock(2400)
        assert world.time_s == 10.0 and world.steps_done == 2400
        world.step(1)
        with pytest.raises(ValueError):
            world.continue_clock(5000)
