"""World figures for `devstages bench`: rendering and physics cost on this machine."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from devstages.sim.look import time_stereo_render_ms
from devstages.sim.scene_config import ImageConfig, SceneConfig
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


def _steps_per_s(world: World, steps: int) -> float:
    started = time.perf_counter()
    world.step(steps)
    return steps / (time.perf_counter() - started)


def figures() -> dict[str, float]:
    out: dict[str, float] = {}
    with World.open(SceneConfig(), BALTAZAR, seed=0) as world:
        intr = world.camera_intrinsics("left")
        out["render_ms_per_stereo_pair"] = time_stereo_render_ms(world, 30)
        out["image_width_px"] = float(intr.width_px)
        out["image_height_px"] = float(intr.height_px)
        idle = _steps_per_s(world, 2400)
        out["idle_physics_steps_per_s"] = idle
        out["idle_real_time_factor"] = idle * world.dt_s
        rng = np.random.default_rng(0)
        started = time.perf_counter()
        for _ in range(10):  # every joint group moving to random targets
            for name, g in world.groups.items():
                world.command_joints(name, rng.uniform(g.lower_rad, g.upper_rad))
            world.step(240)
        out["physics_steps_per_s"] = 2400 / (time.perf_counter() - started)
    with World.open(SceneConfig(image=ImageConfig(64, 48)), BALTAZAR, seed=0) as world:
        out["render_ms_per_stereo_pair_64x48"] = time_stereo_render_ms(world, 30)
    with World.open(SceneConfig(image=ImageConfig(256, 192)), BALTAZAR, seed=0) as world:
        out["render_ms_per_stereo_pair_256x192"] = time_stereo_render_ms(world, 10)
    return out


if __name__ == "__main__":
    for key, value in figures().items():
        print(f"{key}: {value:.2f}")
