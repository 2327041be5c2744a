"""The metrics of stage `visual_grasp` from its training trials' records: the servo's grasps and
both paired open-loop baselines (`map`: D5.2's, through the arm-head map; `model`: the strong one,
to the servo's own target through the robot's arm model)."""

from __future__ import annotations

import numpy as np

NAN = float("nan")

# metric prefix of each baseline and the trial-record key its figures are stored under
BASELINES = (("open_loop", "open_loop"), ("model_open_loop", "model_open_loop"))

TRIAL_METRICS = (
    "grasp_success_rate", "open_loop_success_rate", "model_open_loop_success_rate",
    "grasp_gain_over_open_loop", "grasp_gain_over_model_open_loop",
    "grasp_first_attempt_success_rate", "open_loop_first_attempt_success_rate",
    "model_open_loop_first_attempt_success_rate", "grasp_attempts_mean",
    "open_loop_attempts_mean", "model_open_loop_attempts_mean", "open_loop_reach_error_cm",
    "open_loop_reach_error_max_cm", "open_loop_reach_success_rate",
    "model_open_loop_reach_error_cm", "model_open_loop_reach_error_max_cm",
    "object_belief_error_cm", "servo_steps_median", "servo_probes_mean",
    "servo_steps_explored_median", "servo_steps_recalled_median", "final_alignment_px",
    "touch_to_close_steps", "aligned_rate", "found_rate")


def _median(values, scale: float = 1.0) -> float:
    return scale * float(np.median(values)) if len(values) else NAN


def _baseline_metrics(results, key: str, tolerance_m: float, lifted, n: int) -> dict:
    ol = np.array([r[f"{key}_lifted"] for r in results], float)
    first = np.array([r.get(f"{key}_first_lifted", False) for r in results], float)
    tried = [r for r in results if r["found"]]
    err = np.array([r[f"{key}_reach_error_m"] for r in results if f"{key}_reach_error_m" in r])
    out = {f"{key}_success_rate": float(ol.sum() / n),
           f"{key}_first_attempt_success_rate": float(first.sum() / n),
           f"{key}_attempts_mean": float(np.mean([r[f"{key}_attempts"] for r in tried]))
           if tried else NAN,
           f"grasp_gain_over_{key}": float((lifted.sum() - ol.sum()) / n),
           f"{key}_reach_error_cm": _median(err, 100.0),
           f"{key}_reach_error_max_cm": 100 * float(np.max(err)) if len(err) else NAN}
    if key == "open_loop":
        out["open_loop_reach_success_rate"] = (float(np.sum(err <= tolerance_m) / n)
                                               if len(err) else NAN)
    return out


def trial_metrics(results, params) -> dict[str, float]:
    """The training trials' figures; a baseline not run reports NaN."""
    n = max(len(results), 1)
    lifted = np.array([r["lifted"] for r in results], float)
    first = np.array([r.get("first_lifted", False) for r in results], float)
    tried = [r for r in results if r["found"]]
    out = {k: NAN for k in TRIAL_METRICS}
    for prefix, key in BASELINES:
        if getattr(params, f"compare_{prefix}"):
            out.update(_baseline_metrics(results, key, params.success_tolerance_m, lifted, n))
    steps = [r["servo_steps"] for r in results if "servo_steps" in r]
    probes = [r["probes"] for r in results if "probes" in r]
    aligned = [r.get("final_alignment_px") for r in results if r.get("aligned")]
    close = [r["touch_to_close_steps"] for r in results
             if r.get("touch_to_close_steps", -1) >= 0]
    out.update({
        "grasp_success_rate": float(lifted.sum() / n),
        "grasp_first_attempt_success_rate": float(first.sum() / n),
        "grasp_attempts_mean": float(np.mean([r["attempts"] for r in tried])) if tried else NAN,
        "object_belief_error_cm": _median([r["object_belief_error_m"] for r in results
                                           if "object_belief_error_m" in r], 100.0),
        "servo_steps_median": _median(steps),
        "servo_probes_mean": float(np.mean(probes)) if probes else NAN,
        "servo_steps_explored_median": _median([r["servo_steps"] for r in results
                                                if r.get("explored")]),
        "servo_steps_recalled_median": _median([r["servo_steps"] for r in results
                                                if "servo_steps" in r and not r.get("explored")
                                                and r.get("aligned")]),
        "final_alignment_px": _median(aligned),
        "touch_to_close_steps": _median(close),
        "aligned_rate": float(len(aligned) / n),
        "found_rate": float(np.mean([r["found"] for r in results])) if results else NAN})
    return out
