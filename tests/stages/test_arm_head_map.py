"""Stage `arm_head_map` on tiny images: measured reach/look outcomes, products, retries."""

import numpy as np

from devstages.core.testing import run_single_stage
from devstages.learning.arm_head_map import ArmHeadMap

SCENE = {"image": {"width_px": 64, "height_px": 48},
         "objects": [{"name": "target", "shape": "sphere", "colour": "orange", "size_m": 0.03,
                      "kinematic": True, "on_table": False, "position_m": [0.4, 0.0, 0.8]}]}
TINY = {"samples": 60, "test_targets": 8, "test_postures": 8, "curve_samples": [20, 40, 60]}


def test_babbled_map_reaches_and_looks(tmp_path):
    r = run_single_stage("arm_head_map", TINY, scene=SCENE, out_dir=tmp_path)
    m = r.metrics
    assert r.passed, m
    assert m["samples"] >= 55 and m["hand_found_rate"] >= 0.9
    assert m["reach_error_cm"] < 2.5 and m["reach_error_cm"] < 0.3 * m["reach_error_constant_cm"]
    assert m["look_error_px"] < 4.0 and m["hand_in_image_rate"] == 1.0
    plots = r.out_dir / "plots"
    assert (plots / "arm_head_map_learning_curve.png").exists()
    assert (plots / "arm_head_map_workspace.png").exists()
    saved = r.out_dir / r.summary["stages"][0]["products"]["arm_head_map"]
    loaded = ArmHeadMap.load(saved)
    assert loaded.samples == m["samples"]
    h = loaded.head_coords[0]
    assert np.allclose(loaded.arm_for_head(h), r.products["arm_head_map"].arm_for_head(h))


def test_too_few_samples_fail_the_gate(tmp_path):
    params = {**TINY, "samples": 3, "curve_samples": [3]}
    r = run_single_stage("arm_head_map", params, scene=SCENE, out_dir=tmp_path)
    assert not r.passed and r.metrics["reach_error_cm"] > 2.5


def test_a_retry_continues_goal_babbling(tmp_path):
    params = {**TINY, "babbling": "goal", "samples": 25, "goal_bootstrap": 10}
    r = run_single_stage("arm_head_map", params, scene=SCENE, out_dir=tmp_path, max_attempts=2,
                         gate={"reach_error_cm": {"max": 0.0}})  # cannot pass: forces a retry
    assert r.summary["stages"][0]["attempts"] == 2
    assert r.metrics["samples"] >= 45  # the second attempt added to the first one's samples
    assert r.metrics["reach_error_cm"] < 0.3 * r.metrics["reach_error_constant_cm"]


def test_babbling_that_finds_no_hand_fails_the_gate_and_retries(tmp_path):
    """A zero-pixel tolerance ends no foveation: no hand, no target, an empty map. The stage
    measures what it can, reports NaN for the rest (NaN fails a gate) and the retry runs."""
    params = {**TINY, "samples": 3, "test_targets": 2, "test_postures": 2, "curve_samples": [3],
              "fixation_tolerance_px": 0.0, "max_fixation_steps": 2}
    r = run_single_stage("arm_head_map", params, scene=SCENE, out_dir=tmp_path, max_attempts=2)
    m = r.metrics
    assert not r.passed and r.summary["stages"][0]["attempts"] == 2
    assert m["samples"] == 0 and m["hand_found_rate"] == 0.0  # (a centred target may be found)
    for metric in ("reach_error_cm", "look_error_px", "hand_in_image_rate",
                   "reach_error_constant_cm"):
        assert np.isnan(m[metric]), metric
    assert (r.out_dir / "plots" / "arm_head_map_learning_curve.png").exists()


def test_found_rates_are_gated_by_default():
    from devstages.stages.arm_head_map import ArmHeadMapStage

    gate = ArmHeadMapStage.default_gate
    assert gate["target_found_rate"] == {"min": 0.9} and gate["hand_found_rate"] == {"min": 0.9}


def test_a_non_finite_joint_command_never_reaches_the_physics():
    from pathlib import Path

    import pytest

    from devstages.sim.scene_config import SceneConfig
    from devstages.sim.world import World

    robot = Path(__file__).resolve().parents[2] / "robots" / "baltazar"
    with World.open(SceneConfig(objects=()), robot, seed=0) as world:
        before = world.commanded_joints("arm")
        with pytest.raises(ValueError, match="group 'arm': non-finite joint target"):
            world.command_joints("arm", [0.0, np.nan, 0.0, 0.0, 0.0, 0.0])
        with pytest.raises(ValueError, match="group 'head': non-finite"):
            world.command_joints("head", [np.inf, 0.0])
        assert np.array_equal(world.commanded_joints("arm"), before)


def _load(tmp_path, params):
    """Validate a one-stage arm_head_map config (no run)."""
    import yaml

    from devstages.config.loader import load_config

    path = tmp_path / "arm_head_map.yaml"
    path.write_text(yaml.safe_dump({"name": "bad", "robot": "baltazar", "scene": SCENE,
                                    "stages": [{"stage": "arm_head_map", "params": params}]}))
    return load_config(path)


def test_parameters_that_cannot_run_are_bad_input(tmp_path):
    import pytest

    from devstages.config.errors import InputError

    cases = [
        ({"synergy_lower_rad": [0.62, -0.6]},
         r"params\.synergy_lower_rad: expected 3 values \(one per synergy_joints entry\), got 2"),
        ({"synergy_upper_rad": [1.25, 0.3, 1.9, 0.0]},
         r"params\.synergy_upper_rad: expected 3 values"),
        ({"synergy_joints": ["shoulder_flexion", "shoulder_rotaton", "elbow"]},
         r"params\.synergy_joints: the arm has no joint 'shoulder_rotaton'; did you mean "
         r"'shoulder_rotation'\?"),
        ({"synergy_joints": ["shoulder_flexion", "elbow"], "synergy_lower_rad": [0.6, 1.1],
          "synergy_upper_rad": [1.2, 1.9]},
         r"params\.synergy_joints: expected 3 different arm joints"),
        ({"synergy_lower_rad": [0.62, 0.5, 1.1]},
         r"params\.synergy_lower_rad: shoulder_rotation: lower 0\.5 is greater than upper 0\.3"),
        ({"pitch_joints": ["shoulder_flexion", "knee"]},
         r"params\.pitch_joints: the arm has no joint 'knee'"),
        ({"wrist_joint": "wrist"}, r"params\.wrist_joint: the arm has no joint 'wrist'"),
        ({"fixed_posture_rad": [0.0, 0.1]}, r"params\.fixed_posture_rad: expected 6 values"),
        ({"arm_rest_rad": [0.0] * 7}, r"params\.arm_rest_rad: expected 6 values"),
        ({"curve_samples": [0, 10]}, r"params\.curve_samples: sample counts must be >= 1"),
    ]
    for params, message in cases:
        with pytest.raises(InputError, match=r"stages\[0\]\." + message):
            _load(tmp_path, params)
    assert _load(tmp_path, {"wrist_joint": ""}).stages[0].params.wrist_joint == ""
