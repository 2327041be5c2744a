"""The per-stage floor: what a stage's CPU time would be if it paid only for the renders and the
physics it asked for (stereo pairs x the CPU cost of a pair + physics steps x the CPU cost of a
step), both costs measured here on the curriculum's own robot and scene.

The ratio CPU / floor says how much of a stage is our own Python rather than the simulator."""

from __future__ import annotations

import time

import numpy as np

TIMED_PAIRS = 30
TIMED_STEPS = 2400  # 10 bursts of 240 steps, every joint group moving to random targets


def _cpu_ms(work, repeats: int) -> float:
    """CPU milliseconds per call of work(), after one call to warm up."""
    work()
    started = time.process_time()
    for _ in range(repeats):
        work()
    return (time.process_time() - started) * 1e3 / repeats


def measure_costs(cfg) -> dict[str, float]:
    """CPU ms of one stereo pair and of one physics step (joints moving) on cfg's robot and
    scene, at cfg's seed."""
    from devstages.sim.world import World

    with World.open(cfg.scene, cfg.robot_dir, seed=cfg.seed) as world:
        pair_ms = _cpu_ms(world.render_eyes, TIMED_PAIRS)
        rng = np.random.default_rng(0)

        def burst() -> None:
            for name, group in world.groups.items():
                world.command_joints(name, rng.uniform(group.lower_rad, group.upper_rad))
            world.step(TIMED_STEPS // 10)

        step_ms = _cpu_ms(burst, 10) / (TIMED_STEPS // 10)
    return {"stereo_pair_cpu_ms": pair_ms, "physics_step_cpu_ms": step_ms}


def floor_rows(summary: dict, costs: dict[str, float] | None) -> list[dict]:
    """One row per stage of the run: CPU s, stereo pairs, physics steps, floor s, CPU / floor."""
    rows = []
    for record in summary.get("stages", []):
        if "cpu_s" not in record:
            continue
        pairs, steps = int(record.get("stereo_pairs", 0)), int(record.get("physics_steps", 0))
        floor_s = 0.0
        if costs:
            floor_s = (pairs * costs["stereo_pair_cpu_ms"]
                       + steps * costs["physics_step_cpu_ms"]) / 1e3
        rows.append({"stage": record["name"], "cpu_s": float(record["cpu_s"]),
                     "stereo_pairs": pairs, "physics_steps": steps, "floor_s": floor_s,
                     "cpu_over_floor_ratio": record["cpu_s"] / floor_s if floor_s > 0 else None})
    return rows


def uses_simulator(summary: dict) -> bool:
    return any(r.get("stereo_pairs") or r.get("physics_steps") for r in summary.get("stages", []))
