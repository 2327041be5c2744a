"""`devstages look`: open a scene, save both eye images and an overview, time stereo renders."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from devstages.sim.scene_config import SceneConfig
from devstages.sim.world import World

TIMED_PAIRS = 20


def time_stereo_render_ms(world: World, pairs: int = TIMED_PAIRS) -> float:
    """Median wall time of one `render_eyes()` call (after one warm-up render)."""
    world.render_eyes()
    times = []
    for _ in range(pairs):
        started = time.perf_counter()
        world.render_eyes()
        times.append(time.perf_counter() - started)
    return float(np.median(times) * 1e3)


def look(scene: SceneConfig, robot_dir: Path, seed: int, out_dir: Path) -> dict:
    import matplotlib.image

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with World.open(scene, Path(robot_dir), seed) as world:
        world.step(int(round(0.5 / world.dt_s)))  # let objects settle on the table
        figures: dict = {}
        if world.eyes:
            images = world.render_eyes()
            for eye, image in images.items():
                path = out_dir / f"{eye}_eye.png"
                matplotlib.image.imsave(path, image)
                figures[f"{eye}_eye_png"] = str(path)
            intr = world.camera_intrinsics(world.eyes[0])
            figures["image_size_px"] = f"{intr.width_px}x{intr.height_px}"
            figures["render_ms_per_stereo_pair"] = round(time_stereo_render_ms(world), 2)
        overview = out_dir / "overview.png"
        matplotlib.image.imsave(overview, world.render_overview())
        figures["overview_png"] = str(overview)
    return figures
