"""Imitation figures for `devstages bench`: what watching a demonstration costs per frame.

One scripted demonstration (two moves) watched by the observe_task pipeline; the frame's cost
split into rendering the stereo pair, the robot's perception (blobs, skin, stereo, tracking,
task points) and the ground truth used for scoring (segmentation renders while anything moves).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from devstages.imitation.demo_scripts import random_task
from devstages.imitation.observer import ObserverParams, TaskObserver
from devstages.perception.multi_tracker import TrackerParams
from devstages.sim.scene_config import COLOURS, DemonstratorConfig, SceneConfig
from devstages.sim.world import World
from devstages.stages.observe_task.stage import WATCHED_COLOURS, ObserveTaskParams, ObserveTaskStage

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


class _Ctx:
    label = "bench"

    def __init__(self, world) -> None:
        self.world = world


def figures() -> dict[str, float]:
    with World.open(SceneConfig(demonstrator=DemonstratorConfig()), BALTAZAR, seed=0) as world:
        ctx = _Ctx(world)
        stage = ObserveTaskStage(ObserveTaskParams(), ctx)
        stage._prepare(ctx)
        names = stage._names(world)
        plan = random_task(np.random.default_rng(0), names, n_moves=2)
        for n, (x, y) in plan.layout_m.items():
            world.experimenter.place(n, world.experimenter.resting_position_m(n, x, y))
        world.demonstrator.play(plan.steps)
        steps = int(round(ObserveTaskParams().frame_period_s / world.dt_s))
        dt = steps * world.dt_s
        observer = TaskObserver(ObserverParams(dt_s=dt, tracker=TrackerParams(dt_s=dt)),
                                {c: COLOURS[c] for c in WATCHED_COLOURS}, COLOURS["skin"],
                                {e: world.camera_intrinsics(e) for e in ("left", "right")},
                                shirt_rgb=COLOURS["shirt"], table_rgb=COLOURS["table"])
        spent = {"render": 0.0, "perception": 0.0, "truth": 0.0, "physics": 0.0}
        cache: dict = {}
        frames = 0
        while world.demonstrator.busy:
            t0 = time.perf_counter()
            images = world.render_eyes()
            t1 = time.perf_counter()
            observer.observe(images, world.eye_poses())
            t2 = time.perf_counter()
            stage._measure_frame(world, names, cache)
            t3 = time.perf_counter()
            world.step(steps)
            t4 = time.perf_counter()
            for key, a, b in (("render", t0, t1), ("perception", t1, t2), ("truth", t2, t3),
                              ("physics", t3, t4)):
                spent[key] += b - a
            frames += 1
    out = {f"observe_task_{k}_ms_per_frame": 1000.0 * v / frames for k, v in spent.items()}
    out["observe_task_frames_two_moves"] = float(frames)
    out["observe_task_key_points_two_moves"] = float(len(observer.key_points))
    return out
