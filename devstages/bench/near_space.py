"""Bench figures for the world-awareness stage `near_space_map`: wall time, stereo pairs rendered
and what was measured, at its pathway settings on the pathway scene.

It runs the pathway's arm-head map at reduced size first (the stage needs that product; its
coverage decides reachability), then the near-space map at the parameters of
configs/pathway.yaml; the figures are the near-space map's alone.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
CONFIG = """extends: {pathway}
name: bench-world-awareness
log: {{image_hz: 0.0, state_hz: 5.0, tf_hz: 0.0}}
stages:
  - stage: arm_head_map
    params: {{samples: 150, compare_babbling: false, test_targets: 5, test_postures: 5,
             curve_samples: [150]}}
    gate: {{samples: {{min: 0}}}}
    max_attempts: 1
  - stage: near_space_map
"""


def figures() -> dict[str, float]:
    from devstages.config.loader import load_config
    from devstages.core.gates import metric_value
    from devstages.core.progress import Progress
    from devstages.core.scheduler import Scheduler

    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="devstages-bench-world-aw-") as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(CONFIG.format(pathway=REPO_ROOT / "configs" / "pathway.yaml"))
        cfg = load_config(path)
        started = time.process_time()
        summary = Scheduler(cfg, Path(tmp) / "run", progress=Progress(quiet=True)).run()
        record = {s["name"]: s for s in summary["stages"]}.get("near_space_map")
        if record is None:
            return {"near_space_map_ran": 0.0}
        m = record["metrics"]
        wall = record["wall_s"]
        out["near_space_map_wall_s"] = wall
        out["near_space_map_scenes"] = m["scenes"]
        out["near_space_map_objects"] = m["objects_total"]
        out["near_space_map_stereo_pairs"] = m["images_rendered"]
        out["near_space_map_pairs_per_object"] = m["images_per_object"]
        out["near_space_map_ms_per_pair"] = 1000.0 * wall / max(m["images_rendered"], 1.0)
        for key in ("detection_recall", "detection_precision", "localization_error_cm",
                    "reachable_accuracy", "shape_accuracy"):
            out[f"near_space_map_{key}"] = metric_value(m[key])
        out["bench_near_space_cpu_s"] = time.process_time() - started
    return out


if __name__ == "__main__":
    for name, value in figures().items():
        print(f"{name:40s} {value:.4g}")
