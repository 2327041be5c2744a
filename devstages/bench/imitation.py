"""Bench figures for the reaching-imitation game (`imitate_reach`): wall time per round, images,
and the paired comparison of the two goal predictors on the same demonstrations.

The stage runs once at its defaults (20 rounds, D5.2's predictor acting, turn-taking) in the
pathway's scene (three targets, the demonstrator across the table); then the same
demonstrations are replayed with the robot anticipating (starting before the end of the
demonstration), which shows what the turn-taking costs in response time.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import yaml

REPO_ROOT = Path(__file__).resolve().parents[2]


def _scene() -> dict:
    config = yaml.safe_load((REPO_ROOT / "configs" / "pathway.yaml").read_text())
    return config["scene"]


def _run(params: dict, out: Path):
    from devstages.testing import run_single_stage

    started = time.perf_counter()
    result = run_single_stage("imitate_reach", params, scene=_scene(), out_dir=out,
                              gate={"rounds": {"min": 0}})
    return result.metrics, time.perf_counter() - started


def figures() -> dict[str, float]:
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="devstages-bench-imitation-") as tmp:
        m, wall = _run({}, Path(tmp) / "turn")
        out["imitate_reach_wall_s"] = wall
        out["imitate_reach_s_per_round"] = wall / max(m["rounds"], 1.0)
        out["imitate_reach_stereo_pairs_per_round"] = m["images_rendered"] / max(m["rounds"], 1)
        for key in ("goal_accuracy_nearest", "goal_accuracy_direction",
                    "decision_time_frac_nearest", "decision_time_frac_direction",
                    "decision_time_gain_frac", "reach_success_rate", "reach_error_cm",
                    "turn_overlap_s", "response_latency_s", "hand_track_error_cm"):
            out[f"imitate_reach_{key}"] = m[key]
        m, wall = _run({"response": "anticipate"}, Path(tmp) / "anticipate")
        out["imitate_reach_anticipate_reach_start_frac"] = m["reach_start_frac"]
        out["imitate_reach_anticipate_turn_overlap_s"] = m["turn_overlap_s"]
        out["imitate_reach_anticipate_goal_accuracy"] = m["goal_accuracy"]
    return out


if __name__ == "__main__":
    for name, value in figures().items():
        print(f"{name:48s} {value:.4g}")
