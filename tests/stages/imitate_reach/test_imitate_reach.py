"""Stage imitate_reach on short scripted games (small images, few rounds): the seed's predictor
picks the goal of a straight reach, a switch of goal mid-reach is followed by the predictor and by
the robot's VITE target (with continuous velocity), and a gate fails when it should."""

import numpy as np
import pytest

from devstages.testing import run_single_stage
from devstages.record.reader import read_log

IMAGES = {"width_px": 96, "height_px": 72}
SCENE = {
    "image": IMAGES,
    "demonstrator": {"shoulder_m": [0.80, 0.0, 0.85], "rest_hand_m": [0.62, 0.0, 0.72]},
    "objects": [
        {"name": "red_ball", "shape": "sphere", "colour": "red", "size_m": 0.05,
         "position_m": [0.3, -0.12, 0.0]},
        {"name": "green_block", "shape": "box", "colour": "green", "size_m": 0.04,
         "position_m": [0.38, 0.02, 0.0]},
        {"name": "blue_cylinder", "shape": "cylinder", "colour": "blue", "size_m": 0.04,
         "height_m": 0.06, "position_m": [0.34, 0.15, 0.0]},
    ],
}
LOG = {"image_hz": 0.0, "state_hz": 2.0, "tf_hz": 0.0}
PASS = {"rounds": {"min": 0}}


def _rounds(result):
    log = read_log(result.out_dir / "run.mcap")
    return [m.data for m in log.on("/imitate_reach/round")], log


def test_seed_predictor_picks_the_goal_of_straight_reaches_and_turns_do_not_overlap(tmp_path):
    result = run_single_stage(
        "imitate_reach", {"rounds": 2, "switch_fraction": 0.0, "predictor": "nearest",
                          "response": "turn", "lateral_curvature_range": [0.0, 0.0],
                          "targets_per_round": [2, 3]},
        scene=SCENE, seed=3, out_dir=tmp_path, gate=PASS, log=LOG)
    m = result.metrics
    assert m["goal_accuracy_nearest"] == 1.0 and m["goal_accuracy"] == 1.0
    assert m["decision_time_frac_nearest"] < 1.0  # decided before the reach ended
    assert m["turn_overlap_s"] == 0.0  # the robot waited for the partner's hand to rest
    assert 0.0 < m["response_latency_s"] < 1.0
    assert m["reach_success_rate"] >= 0.5 and m["reach_error_cm"] < 3.0
    rounds, log = _rounds(result)
    assert [r["vite_goals"][-1] for r in rounds] == [r["goal"] for r in rounds]
    assert log.on("/imitate_reach/tracks") and log.on("/imitate_reach/goal")


def test_a_switch_of_goal_is_followed_with_continuous_velocity(tmp_path):
    result = run_single_stage(
        "imitate_reach", {"rounds": 1, "switch_fraction": 1.0, "switch_at_range": [0.55, 0.6],
                          "targets_per_round": [2, 2], "lateral_curvature_range": [0.0, 0.0],
                          "speed_range_m_s": [0.3, 0.3], "response": "anticipate",
                          "predictor": "direction",
                          # wide apart, the second goal across the body: a late, clear switch
                          "target_region_m": [0.32, 0.38, -0.18, 0.05]},
        scene=SCENE, seed=1, out_dir=tmp_path, gate=PASS, log=LOG)
    rounds, log = _rounds(result)
    r = rounds[0]
    first, second = r["goal"], r["switch_to"]
    direction = next(p for p in r["predictors"] if p["name"] == "direction")
    assert [d["goal"] for d in direction["decisions"]] == [first, second]
    assert r["vite_goals"] == [first, second]  # the robot's reach switched target too
    assert result.metrics["switch_followed_rate"] == 1.0
    assert result.metrics["started_before_end_rate"] == 1.0  # anticipation: before the end
    hand = np.array([m.data["model_hand_m"] for m in log.on("/imitate_reach/reach")])
    velocity = np.diff(hand, axis=0)
    jumps = np.linalg.norm(np.diff(velocity, axis=0), axis=1)
    assert jumps.max() < 0.35 * np.linalg.norm(velocity, axis=1).max()  # Figure 5: no step


def test_the_gate_fails_when_the_seed_threshold_is_never_reached(tmp_path):
    # the demonstrator's hand stops 8 cm above its goal: a 3 cm threshold never decides
    result = run_single_stage(
        "imitate_reach", {"rounds": 1, "threshold_m": 0.03, "reach_timeout_s": 1.0,
                          "predictor": "nearest"},
        scene=SCENE, seed=0, out_dir=tmp_path, log=LOG)
    assert not result.passed
    assert result.metrics["goal_accuracy"] == 0.0
    assert result.metrics["decision_time_frac"] == 2.0  # no decision counts as late


def test_three_targets_every_round_and_the_robot_starts_before_the_hand_arrives(tmp_path):
    """The default game: three targets a round, the robot reaches as soon as it decided; its
    logged start is before the demonstrator's true arrival."""
    result = run_single_stage("imitate_reach", {"rounds": 2, "switch_fraction": 0.0},
                              scene=SCENE, seed=2, out_dir=tmp_path, gate=PASS, log=LOG)
    m = result.metrics
    rounds, _ = _rounds(result)
    assert [len(r["layout"]) for r in rounds] == [3, 3] and m["targets_per_round_min"] == 3.0
    assert m["anticipation_rate"] == 1.0
    assert all(r["robot_start_s"] < r["arrival_s"] for r in rounds)
    assert m["turn_overlap_s"] > 0.0  # both moved at once: the point of anticipating


def test_a_robot_that_waits_for_the_end_of_the_demonstration_fails_anticipation(tmp_path):
    result = run_single_stage("imitate_reach", {"rounds": 1, "switch_fraction": 0.0,
                                                "response": "turn"},
                              scene=SCENE, seed=2, out_dir=tmp_path, log=LOG)
    assert result.metrics["anticipation_rate"] == 0.0
    assert result.metrics["targets_per_round_min"] == 3.0
    assert result.record["gate"]["anticipation_rate"]["passed"] is False
    assert not result.passed


def test_two_targets_a_round_fail_the_default_gate(tmp_path):
    result = run_single_stage("imitate_reach", {"rounds": 1, "targets_per_round": [2, 2],
                                                "switch_fraction": 0.0},
                              scene=SCENE, seed=2, out_dir=tmp_path, log=LOG)
    assert result.metrics["targets_per_round_min"] == 2.0
    assert result.record["gate"]["targets_per_round_min"]["passed"] is False
    assert not result.passed


def test_bad_targets_are_rejected_before_running(tmp_path):
    from devstages.config.errors import InputError

    with pytest.raises(InputError):
        run_single_stage("imitate_reach", {"targets": ["red_ball", "no_such_thing"]},
                         scene=SCENE, out_dir=tmp_path, gate=PASS, log=LOG)
