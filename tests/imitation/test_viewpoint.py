"""The demonstrator's facing estimated from the eye images (the torso's lower outline where the
table cuts it), in the simulator under pixel noise: within 3 degrees over the seats the stage
draws (towards 0 degrees the torso nears the table's far edge and the cue weakens: 3-5 degrees
off at 0), and a turned seat is not read as the default one."""

import math
from pathlib import Path

import numpy as np
import pytest

from devstages.control.gaze_loop import EYES, NECK
from devstages.imitation.observer import ObserverParams, TaskObserver
from devstages.imitation.viewpoint import theil_sen
from devstages.palette import COLOURS
from devstages.perception.multi_tracker import TrackerParams
from devstages.sim.scene_config import DemonstratorConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World
from devstages.stages.observe_task.stage import (WATCHED_COLOURS, ObserveTaskParams,
                                                 ObserveTaskStage)

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"
OBJECTS = (ObjectConfig(name="red_ball", shape="sphere", colour="red", size_m=0.05,
                        position_m=(0.48, 0.12, 0.0)),)


class _Ctx:
    label = "observe_task"

    def __init__(self, world):
        self.world = world


def test_theil_sen_ignores_a_minority_of_outlying_columns():
    u = np.arange(20, dtype=float)
    v = 0.3 * u + 5.0
    v[:5] += 8.0  # the arm's columns
    slope, intercept = theil_sen(u, v)
    assert abs(slope - 0.3) < 0.02 and abs(intercept - 5.0) < 0.5


@pytest.fixture(scope="module")
def estimates():
    """The observer's estimate after 10 frames of a resting hand, for three seats."""
    scene = SceneConfig(objects=OBJECTS, demonstrator=DemonstratorConfig(
        shoulder_m=(0.80, 0.0, 0.85), rest_hand_m=(0.62, 0.0, 0.72)), pixel_noise_std=8.0)
    out = {}
    with World.open(scene, BALTAZAR, seed=0) as world:
        ctx = _Ctx(world)
        stage = ObserveTaskStage(ObserveTaskParams(), ctx)
        stage._prepare(ctx)
        steps = int(round(0.0875 / world.dt_s))
        dt = steps * world.dt_s
        for turn_deg in (-28.0, -12.0, -4.0):
            world.demonstrator.seat(math.radians(turn_deg), (0.49, 0.08))
            world.demonstrator.play([{"action": "pause", "duration_s": 1.0}])
            observer = TaskObserver(
                ObserverParams(dt_s=dt, tracker=TrackerParams(dt_s=dt)),
                {c: COLOURS[c] for c in WATCHED_COLOURS}, COLOURS["skin"],
                {e: world.camera_intrinsics(e) for e in ("left", "right")},
                shirt_rgb=COLOURS["shirt"], table_rgb=COLOURS["table"])
            for _ in range(10):
                joints = stage._head.add({g: world.read_joints(g) for g in (NECK, EYES)})
                observer.observe(world.render_eyes(), world.eye_poses(joints))
                world.step(steps)
            out[turn_deg] = (observer.viewpoint.yaw_rad, world.truth.demonstrator_yaw_rad(),
                             observer.viewpoint.frames)
    return out


def test_the_facing_is_found_within_3_degrees_of_the_truth(estimates):
    for turn_deg, (seen, true, frames) in estimates.items():
        assert frames >= 4, turn_deg
        error = abs(math.degrees(math.remainder(seen - true, 2 * math.pi)))
        assert error < 3.0, (turn_deg, error)


def test_a_turned_seat_is_not_taken_for_one_across_the_table(estimates):
    seen, _, _ = estimates[-28.0]
    assert abs(math.degrees(math.remainder(seen - math.pi, 2 * math.pi))) > 20.0
