"""Bench figures for the self-awareness stages: wall time at default settings, images rendered.

Both stages run once at their default parameters on baltazar, in the scene the pathway uses
(a kinematic orange target sphere); rendering is what they spend their time on, so the figures
count stereo pairs.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

TARGET_SCENE = {"objects": [{"name": "target", "shape": "sphere", "colour": "orange",
                             "size_m": 0.03, "kinematic": True, "on_table": False,
                             "position_m": [0.4, 0.0, 0.8]}]}


def _run(stage: str, out: Path):
    from devstages.core.testing import run_single_stage

    started = time.perf_counter()
    result = run_single_stage(stage, {}, scene=TARGET_SCENE, out_dir=out)
    return result, time.perf_counter() - started


def figures() -> dict[str, float]:
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="devstages-bench-self-") as tmp:
        vergence, wall = _run("vergence", Path(tmp) / "vergence")
        m = vergence.metrics
        out["vergence_wall_s"] = wall
        out["vergence_stereo_pairs"] = m["images_rendered"]
        out["vergence_ms_per_stereo_pair"] = 1000.0 * wall / max(m["images_rendered"], 1.0)
        out["vergence_fixation_error_px"] = m["fixation_error_px"]
        out["vergence_pursuit_error_px"] = m["pursuit_error_px"]
        out["vergence_depth_error_cm"] = m["depth_error_cm"]

        ahm, wall = _run("arm_head_map", Path(tmp) / "arm_head_map")
        m = ahm.metrics
        out["arm_head_map_wall_s"] = wall
        out["arm_head_map_samples"] = m["samples"]
        out["images_per_sample"] = m["images_per_sample"]
        out["arm_head_map_stereo_pairs"] = m["images_rendered"]
        out["arm_head_map_ms_per_sample"] = 1000.0 * wall / max(m["samples"], 1.0)
        out["arm_head_map_reach_error_cm"] = m["reach_error_cm"]
        out["arm_head_map_reach_error_nn_cm"] = m["reach_error_nn_cm"]
        out["arm_head_map_reach_error_constant_cm"] = m["reach_error_constant_cm"]
        out["arm_head_map_reach_error_image_frac"] = m["reach_error_image_frac"]
        out["arm_head_map_coverage_rate"] = m["coverage_rate"]
        out["arm_head_map_look_error_px"] = m["look_error_px"]
    return out


if __name__ == "__main__":
    for name, value in figures().items():
        print(f"{name:36s} {value:.4g}")
