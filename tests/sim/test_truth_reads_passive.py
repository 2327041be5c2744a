"""Scoring must not change the simulation: reading the truth (link and object poses with
`getLinkState(computeForwardKinematics=True)`, contacts, the demonstrator's occlusion, which
moves the demonstrator away for a render and back) leaves every later state bit-identical."""

from pathlib import Path

import numpy as np

from devstages.sim.scene_config import DemonstratorConfig, ImageConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
SCENE = SceneConfig(image=ImageConfig(width_px=64, height_px=48),
                    objects=(ObjectConfig(name="ball", position_m=(0.30, -0.10, 0.0)),
                             ObjectConfig(name="box", shape="box", colour="green",
                                          position_m=(0.36, 0.05, 0.0))),
                    demonstrator=DemonstratorConfig())


def _run(read_truth: bool) -> tuple[np.ndarray, float]:
    with World.open(SCENE, ROBOTS / "baltazar", seed=0) as world:
        demo = world.demonstrator
        demo.enter()
        demo.play(demo.random_script(np.random.default_rng(3), n_moves=2))
        world.step(30)
        for k in range(900):
            sweep = np.array([0.2 + 0.6 * np.sin(k / 80), 0.9, 0.0, 0.4, 0.0, 0.0])
            world.command_joints("arm", sweep)  # the forearm sweeps over the table, into objects
            world.step(1)
            if read_truth:
                world.truth.hand_position()
                world.truth.eye_pose("left")
                world.truth.object_pose("ball")
                world.truth.touching("ball")
                world.truth.demonstrator_hand_position()
                if k % 50 == 0:
                    world.truth.demonstrator_occlusion()
        state = np.concatenate([world.truth.object_pose(n).ravel() for n in ("ball", "box")]
                               + [world.read_joints(g) for g in world.groups])
        moved = max(np.linalg.norm(world.truth.object_position(n)[:2] - np.array(xy))
                    for n, xy in (("ball", (0.30, -0.10)), ("box", (0.36, 0.05))))
        return state, float(moved)


def test_reading_the_truth_does_not_change_the_simulation():
    quiet, moved = _run(read_truth=False)
    assert moved > 0.01  # something was pushed or carried: contacts were part of the run
    watched, _ = _run(read_truth=True)
    assert np.array_equal(quiet, watched)
