"""Bench figures for the self-awareness stages: wall time at default settings, images rendered,
and both stages again at the worst sensing they must pass (0.01 rad, 10 grey levels, erred
self-model).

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
# the sensing of configs/pathway_realistic.yaml, at the top of the range stages must pass
WORST_SENSING = {"encoder_noise_rad": 0.01, "pixel_noise_std": 10.0,
                 "model_error": {"joint_origin_m": 0.002, "joint_origin_rad": 0.003,
                                 "camera_focal_frac": 0.02, "camera_centre_px": 1.0}}


def _run(stage: str, out: Path, scene: dict = TARGET_SCENE):
    from devstages.testing import run_single_stage

    started, cpu = time.perf_counter(), time.process_time()
    result = run_single_stage(stage, {}, scene=scene, out_dir=out)
    return result, time.perf_counter() - started, time.process_time() - cpu


def figures() -> dict[str, float]:
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="devstages-bench-self-") as tmp:
        vergence, wall, clean_cpu = _run("vergence", Path(tmp) / "vergence")
        m = vergence.metrics
        out["vergence_wall_s"] = wall
        out["vergence_stereo_pairs"] = m["images_rendered"]
        out["vergence_ms_per_stereo_pair"] = 1000.0 * wall / max(m["images_rendered"], 1.0)
        out["vergence_fixation_error_px"] = m["fixation_error_px"]
        out["vergence_pursuit_error_px"] = m["pursuit_error_px"]
        out["vergence_depth_error_cm"] = m["depth_error_cm"]

        noisy, noisy_wall, noisy_cpu = _run("vergence", Path(tmp) / "vergence_noisy",
                                            {**TARGET_SCENE, **WORST_SENSING})
        n = noisy.metrics
        out["vergence_worst_sensing_wall_s"] = noisy_wall
        out["vergence_worst_sensing_cpu_ratio"] = noisy_cpu / max(clean_cpu, 1e-9)
        out["vergence_worst_sensing_stereo_pairs"] = n["images_rendered"]
        out["vergence_worst_sensing_fixated_rate"] = n["fixated_rate"]
        out["vergence_worst_sensing_fixation_error_px"] = n["fixation_error_px"]
        out["vergence_worst_sensing_pursuit_error_px"] = n["pursuit_error_px"]
        out["vergence_worst_sensing_true_depth_error_cm"] = n["true_depth_error_cm"]
        out["vergence_worst_sensing_belief_depth_error_cm"] = n["depth_error_cm"]

        ahm, wall, ahm_cpu = _run("arm_head_map", Path(tmp) / "arm_head_map")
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

        noisy, noisy_wall, noisy_cpu = _run("arm_head_map", Path(tmp) / "arm_head_map_noisy",
                                            {**TARGET_SCENE, **WORST_SENSING})
        n = noisy.metrics
        out["arm_head_map_worst_sensing_wall_s"] = noisy_wall
        out["arm_head_map_worst_sensing_cpu_ratio"] = noisy_cpu / max(ahm_cpu, 1e-9)
        out["arm_head_map_worst_sensing_images_per_sample"] = n["images_per_sample"]
        out["arm_head_map_worst_sensing_hand_found_rate"] = n["hand_found_rate"]
        out["arm_head_map_worst_sensing_reach_error_cm"] = n["reach_error_cm"]
        out["arm_head_map_worst_sensing_look_error_px"] = n["look_error_px"]
    return out


if __name__ == "__main__":
    for name, value in figures().items():
        print(f"{name:36s} {value:.4g}")
