"""A tiny reaching study through the real loader and scheduler (few short movements)."""

import math

import pytest

from devstages.testing import run_single_stage
from devstages.stages.reaching_study import ReachingStudyParams, ReachingStudyStage

TINY = {
    "max_steps": 400, "movement_seeds": 1, "bootstrap_resamples": 200,
    "alpha": 0.08, "beta": 0.02,
    "levers_m": [0.217, 0.217, 0.101, 0.101],
    "go_ramp_steps": 20, "go_compare_ramp_steps": 20,
    "settle_s": 0.05,
    "movement_sets": [
        {"name": "centre", "movements": 1, "start_low": [0.2, 0.4, 0.5, 0.3],
         "start_high": [0.5, 0.65, 0.85, 0.7], "target_low": [0.2, 0.4, 0.5, 0.3],
         "target_high": [0.5, 0.65, 0.85, 0.7]},
        {"name": "boundary", "movements": 1, "start_low": [0.2, 0.45, 0.5, 0.4],
         "start_high": [0.4, 0.6, 0.8, 0.65], "target_low": [0.88, 0.7, 0.3, 0.85],
         "target_high": [0.97, 0.95, 0.8, 0.97], "min_distance_m": 0.1, "max_distance_m": 0.4},
    ],
    "grid_cartesian_influence": [0.3, 3.0, 30.0], "grid_rest_influence": [0.0, 0.0003],
    "grid_movements": 1, "switch_trials": 1, "switch_step": 30,
}


def test_tiny_reaching_study_measures_every_metric_and_its_claims(tmp_path):
    from devstages.metrics.claims import ClaimsTable

    result = run_single_stage("reaching_study", TINY, robot="hoap2_arm",
                              scene={"table": False, "objects": []}, out_dir=tmp_path)
    params = ReachingStudyParams(**{**TINY, "movement_sets": ReachingStudyParams().movement_sets,
                                    "levers_m": None, "grid_cartesian_influence": (0.3, 3, 30),
                                    "grid_rest_influence": (0.0, 0.0003)})
    for name in ReachingStudyStage.metric_names(params):
        assert name in result.metrics, name
        assert math.isfinite(result.metrics[name]), name
    assert result.metrics["control_dt_ms"] > 0
    # every gated claim is a 0/1 metric, and the totals count them
    claims = [k for k in result.metrics if k.startswith("claim_")]
    assert len(claims) == result.metrics["claims_total"] == 6
    assert result.metrics["claims_held"] == sum(result.metrics[k] for k in claims)
    # the gate is the claims: it passed exactly when every claim held
    assert result.passed == (result.metrics["claims_held"] == result.metrics["claims_total"])
    # one movement per set cannot give a sign test p < 0.05: the paired claims fail here
    assert result.metrics["claim_cartesian_jerkiest_boundary"] == 0.0
    assert not result.passed
    # movements end when settled: well before the cap, and not all at the same step
    assert result.metrics["movements_capped"] < 10
    assert result.metrics["final_error_mm_angular_centre"] < 5.0
    assert result.metrics["duration_s_angular_centre"] != result.metrics["duration_s_rest_centre"]
    table = ClaimsTable.load(result.out_dir / "reaching_study_claims.json")
    assert table.total == 6 and table.held == result.metrics["claims_held"]
    assert "paper's words" in (result.out_dir / "reaching_study_claims.md").read_text()
    plots = {p.name for p in (result.out_dir / "plots").glob("*.png")}
    for fig in ("fig2_hand_paths", "fig3_joints", "fig4_isj_grid", "fig5_switch", "go_signal",
                "summary"):
        assert any(fig in p for p in plots), fig


BASE_PARAMS = {
    "max_steps": 100, "switch_trials": 1, "switch_step": 30,
    "levers_m": [0.217, 0.217, 0.101, 0.101],
    "movement_sets": [{"name": "centre", "start_low": [0.2, 0.4, 0.5, 0.3]},
                      {"name": "boundary", "start_low": [0.2]}],
}


def _load(tmp_path, **over):
    import yaml

    from devstages.config.loader import load_config

    params = {**BASE_PARAMS, **over}
    path = tmp_path / "rs.yaml"
    path.write_text(yaml.safe_dump({"name": "rs", "robot": "hoap2_arm",
                                    "scene": {"table": False, "objects": []},
                                    "stages": [{"stage": "reaching_study", "params": params,
                                                "gate": {"control_dt_ms": {"min": 0}}}]}))
    return load_config(path)


def test_a_consistent_tiny_config_loads(tmp_path):
    _load(tmp_path)


def _with_set(**fields):
    sets = [dict(s) for s in BASE_PARAMS["movement_sets"]]
    sets[1].update(fields)
    return sets


BAD = [
    ({"levers_m": [0.2, 0.1]}, "params.levers_m: levers_m: give 1 value or 4"),
    ({"levers_m": [0.2, 0.0, 0.1, 0.1]}, "params.levers_m: levers_m: every value must be > 0"),
    ({"rest_posture_fraction": [0.5, 0.5]}, "params.rest_posture_fraction: rest_posture_fraction: "
                                            "give 1 value or 4"),
    ({"rest_posture_fraction": [1.5]}, "rest_posture_fraction: every value must be a fraction"),
    ({"movement_sets": _with_set(start_high=[0.6, 0.6, 0.6])},
     "params.movement_sets: set 'boundary' start_high: give 1 value or 4 (one per arm joint: "
     "SFE, SAA, SHR, EB), got 3"),
    ({"movement_sets": _with_set(target_low=[0.1, 0.2])}, "set 'boundary' target_low: give 1"),
    ({"movement_sets": _with_set(target_high=[0.1, 0.2, 0.3, 0.4, 0.5])},
     "set 'boundary' target_high: give 1 value or 4"),
    ({"movement_sets": _with_set(start_low=[0.8], start_high=[0.5, 0.9, 0.9, 0.9])},
     "set 'boundary': start_low > start_high for SFE"),
    ({"movement_sets": _with_set(target_low=[0.2, 0.7, 0.2, 0.2], target_high=[0.5])},
     "set 'boundary': target_low > target_high for SAA"),
    ({"movement_sets": _with_set(min_distance_m=0.3, max_distance_m=0.2)},
     "set 'boundary': min_distance_m 0.3 > max_distance_m 0.2"),
    ({"switch_step": 100}, "params.switch_step: the target switch must happen inside the movement"),
    ({"jerk_filter_samples": 4}, "params.jerk_filter_samples: use an odd width"),
    ({"grid_rest_influence": []}, "params.grid_rest_influence: give at least one"),
    ({"grid_cartesian_influence": [1.0, 0.1, 10.0]},
     "params.grid_cartesian_influence: give distinct influences in increasing order"),
    ({"grid_rest_influence": [0.0, 0.0]}, "params.grid_rest_influence: give distinct"),
]


@pytest.mark.parametrize("over,message", BAD, ids=[str(i) for i in range(len(BAD))])
def test_parameters_that_would_crash_the_run_are_bad_input(tmp_path, over, message):
    from devstages.config.errors import InputError

    with pytest.raises(InputError) as err:
        _load(tmp_path, **over)
    line = err.value.line()
    assert message in line and "\n" not in line


def test_no_switch_movements_no_switch_step_check(tmp_path):
    _load(tmp_path, switch_trials=0, switch_step=500)


def test_a_robot_without_an_arm_group_is_bad_input():
    import dataclasses

    from devstages.config.loader import REPO_ROOT
    from devstages.sim.robot_spec import load_robot_spec

    spec = load_robot_spec(REPO_ROOT / "robots" / "hoap2_arm")
    headless = dataclasses.replace(spec, groups={k: v for k, v in spec.groups.items()
                                                 if k != "arm"})
    problems = ReachingStudyStage.check_params(ReachingStudyParams(), None, headless)
    assert any("needs an 'arm' joint group" in m for _, m in problems)
    assert ReachingStudyStage.check_params(ReachingStudyParams(), None, spec) == []
