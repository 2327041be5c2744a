"""The demonstrator's scripted motions: human-like timing, picks and places objects."""

from pathlib import Path

import numpy as np

from devstages.sim.demonstrator import min_jerk
from devstages.sim.scene_config import (DemonstratorConfig, DemoStepConfig, ImageConfig,
                                        ObjectConfig, SceneConfig)
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"
OBJECTS = (ObjectConfig(name="red_ball", position_m=(0.45, 0.10, 0.0)),
           ObjectConfig(name="blue_block", shape="box", colour="blue", position_m=(0.5, -0.1, 0)))


def _scene(script=()):
    return SceneConfig(image=ImageConfig(width_px=64, height_px=48), objects=OBJECTS,
                       demonstrator=DemonstratorConfig(script=tuple(script)))


def test_min_jerk_profile():
    assert min_jerk(0.0) == 0.0 and min_jerk(1.0) == 1.0 and min_jerk(0.5) == 0.5
    speeds = np.diff([min_jerk(t) for t in np.linspace(0, 1, 101)])
    assert np.argmax(speeds) in (49, 50)  # bell-shaped, peak in the middle


def test_pick_and_place_moves_the_object_with_bell_shaped_speed():
    script = [DemoStepConfig(action="pick", object="red_ball"),
              DemoStepConfig(action="place", position_m=(0.55, 0.2)),
              DemoStepConfig(action="rest")]
    with World.open(_scene(script), BALTAZAR, seed=0) as world:
        demo = world.demonstrator
        assert demo.busy
        hand, speeds = [], []
        while demo.busy and world.time_s < 20:
            world.step(4)
            hand.append(world.truth.demonstrator_hand_position())
        hand = np.array(hand)
        speeds = np.linalg.norm(np.diff(hand, axis=0), axis=1) / (4 * world.dt_s)
        assert not demo.busy and world.time_s < 15
        ball = world.truth.object_position("red_ball")
        assert np.allclose(ball[:2], (0.55, 0.2), atol=0.01)
        assert abs(ball[2] - (world.table.top_z_m + 0.02)) < 0.005  # resting on the table
        assert np.allclose(hand[-1], world.scene.demonstrator.rest_hand_m, atol=0.01)
        assert speeds.max() < 0.55  # peak speed as configured (0.5 m/s)
        assert np.mean(speeds < 1e-6) > 0.15  # pauses between movements
        world.step(120)
        assert np.allclose(world.truth.object_position("red_ball"), ball, atol=1e-3)


def test_random_script_is_seeded_and_replayable():
    with World.open(_scene(), BALTAZAR, seed=0) as world:
        demo = world.demonstrator
        a = demo.random_script(np.random.default_rng(4), n_moves=2)
        b = demo.random_script(np.random.default_rng(4), n_moves=2)
        assert a == b and [s.action for s in a] == ["pick", "place", "pick", "place", "rest"]
        demo.play(a)
        while demo.busy and world.time_s < 30:
            world.step(24)
        assert not demo.busy
        for name in world.experimenter.object_names():
            pos = world.truth.object_position(name)
            assert world.table.contains_xy(pos[0], pos[1])
        assert "demonstrator/demo_hand" in world.link_poses()
