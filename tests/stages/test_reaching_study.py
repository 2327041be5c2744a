"""A tiny reaching study through the real loader and scheduler (few short movements)."""

import math

from devstages.core.testing import run_single_stage
from devstages.stages.reaching_study import ReachingStudyParams, ReachingStudyStage

TINY = {
    "max_steps": 120,
    "alpha": 0.08, "beta": 0.02,
    "levers_m": [0.217, 0.217, 0.101, 0.101],
    "go_ramp_steps": 20, "go_compare_ramp_steps": 20,
    "settle_s": 0.05,
    "movement_sets": [
        {"name": "centre", "movements": 1, "start_low": [0.2, 0.4, 0.5, 0.3],
         "start_high": [0.5, 0.65, 0.85, 0.7], "target_low": [0.2, 0.4, 0.5, 0.3],
         "target_high": [0.5, 0.65, 0.85, 0.7]},
        {"name": "boundary", "movements": 1, "start_low": [0.2, 0.45, 0.5, 0.4],
         "start_high": [0.4, 0.6, 0.8, 0.65], "target_low": [0.88, 0.1, 0.3, 0.85],
         "target_high": [0.97, 0.35, 0.8, 0.97], "min_distance_m": 0.1, "max_distance_m": 0.4},
    ],
    "grid_cartesian_influence": [1.0, 3.0], "grid_rest_influence": [0.0, 0.0003],
    "grid_movements": 1, "switch_trials": 1, "switch_step": 30,
}


def test_tiny_reaching_study_measures_every_metric_and_its_gate_can_fail(tmp_path):
    impossible = {"switch_velocity_jump": {"max": 0.0}, "cartesian_isj_rank_boundary": {"min": 0}}
    result = run_single_stage("reaching_study", TINY, robot="hoap2_arm",
                              scene={"table": False, "objects": []}, out_dir=tmp_path,
                              gate=impossible)
    assert not result.passed  # a one-step velocity change of exactly 0 is impossible
    params = ReachingStudyParams()  # names depend only on set names and switches used here
    names = ReachingStudyStage.metric_names(params)
    for name in names:
        assert name in result.metrics, name
        assert math.isfinite(result.metrics[name]), name
    assert result.metrics["control_dt_ms"] > 0
    # every movement ends near its target except, possibly, the Cartesian one at the boundary
    assert result.metrics["final_error_mm_angular_centre"] < 10.0
    plots = {p.name for p in (result.out_dir / "plots").glob("*.png")}
    for fig in ("fig2_hand_paths", "fig3_joints", "fig4_isj_grid", "fig5_switch", "go_signal"):
        assert any(fig in p for p in plots), fig
