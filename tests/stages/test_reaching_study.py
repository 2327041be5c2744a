"""A tiny reaching study through the real loader and scheduler (few short movements)."""

import math

import pytest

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


class _Limits:
    """The two attributes of a chain `_score` reads."""

    lower = (-3.0, -3.0, -3.0, -3.0)
    upper = (3.0, 3.0, 3.0, 3.0)


def _score_hand(hand, dt):
    from types import SimpleNamespace

    import numpy as np

    from devstages.stages.reaching_study import Trace

    n = len(hand)
    zeros = np.zeros((n, 4))
    trace = Trace(hand_m=hand, model_hand_m=hand, q_cmd=zeros, q_meas=zeros, qd_meas=zeros,
                  targets_m=np.repeat(hand[-1:], n, axis=0), dt_s=dt)
    stage = SimpleNamespace(params=ReachingStudyParams())
    return ReachingStudyStage._score(stage, trace, _Limits())


def test_minjerk_ratio_of_an_exact_minimum_jerk_hand_is_one():
    """Scored by the study's own code: the ISJ and the bound 720 D^2/T^5 cover the same window."""
    import numpy as np
    import pytest

    from devstages.metrics.smoothness import minimum_jerk_trajectory

    p, dt = ReachingStudyParams(), 0.0125
    start, end = np.array([0.15, -0.1, 0.75]), np.array([0.05, -0.2, 0.9])
    hand = minimum_jerk_trajectory(start, end, p.max_steps * dt, dt)
    score = _score_hand(hand, dt)
    assert score.minjerk_ratio == pytest.approx(1.0, rel=0.03)
    # the same movement done in half the window, then at rest: 2^5 above the window's bound
    half = minimum_jerk_trajectory(start, end, p.max_steps * dt / 2, dt)
    rested = np.vstack([half, np.repeat(half[-1:], len(hand) - len(half), axis=0)])
    assert _score_hand(rested, dt).minjerk_ratio == pytest.approx(32.0, rel=0.03)
    assert _score_hand(rested, dt).isj == pytest.approx(32.0 * score.isj, rel=0.03)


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
