"""Bench figures for the reaching controller: controller speed; and the reaching study, run by the
bench like a curriculum (its gate metrics and D5.2's claims over seeds, its timing)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[2]


def _hoap2_chain():
    """HOAP-2's hand chain as the study uses it (forward kinematics cached per posture)."""
    from devstages.control.fast_chain import CachedChain
    from devstages.sim.scene_config import SceneConfig
    from devstages.sim.world import World

    world = World.open(SceneConfig(table=False, objects=()), REPO_ROOT / "robots" / "hoap2_arm", 0)
    try:
        return CachedChain(world.chain("hand"))
    finally:
        world.close()


def controller_steps_per_s(controller: str, steps: int = 2000) -> float:
    """Pure-numpy controller steps per second on the HOAP-2 chain (no physics)."""
    from devstages.control.multimodal import MultimodalReacher, ReachingGains

    chain = _hoap2_chain()
    lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
    q0 = lower + 0.35 * (upper - lower)
    target = chain.position(lower + 0.6 * (upper - lower))
    reacher = MultimodalReacher(chain, ReachingGains(controller),
                                levers_m=(0.217, 0.217, 0.101, 0.101))
    reacher.start(q0, target)
    started = time.perf_counter()
    for _ in range(steps):
        reacher.step()
    return steps / (time.perf_counter() - started)


def curricula() -> list[Path]:
    """The full study (configs/reaching_study.yaml: 3 draws x 2 sets x 20 movements x 5
    controllers, each until settled, plus the Figure 4 grid) takes minutes per seed on 2 cores;
    set DEVSTAGES_BENCH_QUICK=1 to run configs/reaching_study_quick.yaml instead."""
    name = "reaching_study_quick.yaml" if os.environ.get("DEVSTAGES_BENCH_QUICK") \
        else "reaching_study.yaml"
    return [REPO_ROOT / "configs" / name]


def figures() -> dict[str, float]:
    """Controller steps/s (multimodal, adaptive), pure numpy on the HOAP-2 chain."""
    return {"controller_steps_per_s": controller_steps_per_s("multimodal"),
            "adaptive_controller_steps_per_s": controller_steps_per_s("adaptive")}
