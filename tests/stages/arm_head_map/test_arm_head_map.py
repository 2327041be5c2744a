"""Stage `arm_head_map` on tiny images: measured reach/look outcomes, products, retries."""

import numpy as np

from devstages.testing import run_single_stage
from devstages.learning.arm_head_map import ArmHeadMap
from devstages.stages.arm_head_map.params import ArmHeadMapParams

SCENE = {"image": {"width_px": 64, "height_px": 48},
         "objects": [{"name": "target", "shape": "sphere", "colour": "orange", "size_m": 0.03,
                      "kinematic": True, "on_table": False, "position_m": [0.4, 0.0, 0.8]}]}
TINY = {"samples": 60, "test_targets": 8, "test_postures": 8, "curve_samples": [20, 40, 60]}


def test_babbled_map_reaches_and_looks(tmp_path):
    r = run_single_stage("arm_head_map", TINY, scene=SCENE, out_dir=tmp_path)
    m = r.metrics
    assert r.passed, m
    assert m["samples"] >= 55 and m["hand_found_rate"] >= 0.9
    assert m["images_per_sample"] < 2.0  # a pre-pointed head measures the hand in one image
    # held-out targets drawn in space: the learned map beats both baselines on the same targets
    assert m["reach_error_cm"] < 2.5
    assert m["reach_error_cm"] < 0.6 * m["reach_error_nn_cm"]
    assert m["reach_error_nn_cm"] < 0.5 * m["reach_error_constant_cm"]
    assert m["reach_error_covered_cm"] <= m["reach_error_cm"] and m["coverage_rate"] > 0.5
    assert 0.0 < m["reach_error_image_frac"] < 0.1
    assert m["look_error_px"] < 4.0 and m["hand_in_image_rate"] == 1.0
    plots = r.out_dir / "plots"
    assert (plots / "arm_head_map_learning_curve.png").exists()
    assert (plots / "arm_head_map_workspace.png").exists()
    saved = r.out_dir / r.summary["stages"][0]["products"]["arm_head_map"]
    loaded = ArmHeadMap.load(saved)
    assert loaded.samples == m["samples"]
    h = loaded.head_coords[0]
    assert np.allclose(loaded.arm_for_head(h), r.products["arm_head_map"].arm_for_head(h))
    targets = _logged(r, "reach_targets")[0]
    points = np.array([[t["x"], t["y"], t["z"]] for t in targets["targets_m"]])
    lower, upper = (np.array(ArmHeadMapParams().test_region_lower_m),
                    np.array(ArmHeadMapParams().test_region_upper_m))
    assert len(points) == TINY["test_targets"] and targets["drawn"] >= len(points)
    assert np.all(points >= lower) and np.all(points <= upper)


def test_noisy_sensing_is_filtered_not_waited_out(tmp_path):
    """Encoder noise 0.01 rad and pixel noise 10 (the issue's upper end): the gate still passes
    and the hand is still measured in about one image per sample."""
    scene = {**SCENE, "encoder_noise_rad": 0.01, "pixel_noise_std": 10}
    params = {**TINY, "samples": 40, "curve_samples": [40]}
    r = run_single_stage("arm_head_map", params, scene=scene, out_dir=tmp_path, seed=3)
    m = r.metrics
    assert r.passed, m
    # (issue 8: 17.5 images per sample before; one lost hand searched for 40 steps costs 1)
    assert m["images_per_sample"] < 5.0 and m["frames_per_fixation"] <= 3.0
    assert m["hand_found_rate"] >= 0.95
    assert m["reach_error_cm"] < 0.6 * m["reach_error_nn_cm"]


def _logged(result, signal):
    from devstages.record.reader import read_log

    topic = f"/arm_head_map/{signal}"
    return [m.data for m in read_log(result.out_dir / "run.mcap",
                                     keep=lambda t: t == topic).on(topic)]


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
    assert r.metrics["reach_error_cm"] < 0.5 * r.metrics["reach_error_constant_cm"]


def test_babbling_that_finds_no_hand_fails_the_gate_and_retries(tmp_path):
    """A zero-pixel tolerance ends no foveation: no hand, no target, an empty map. The stage
    measures what it can, reports NaN for the rest (NaN fails a gate) and the retry runs."""
    params = {**TINY, "samples": 3, "test_targets": 2, "test_postures": 2, "curve_samples": [3],
              "settle_tolerance_px": 0.0, "max_fixation_steps": 2}
    r = run_single_stage("arm_head_map", params, scene=SCENE, out_dir=tmp_path, max_attempts=2)
    m = r.metrics
    assert not r.passed and r.summary["stages"][0]["attempts"] == 2
    assert m["samples"] == 0 and m["hand_found_rate"] == 0.0  # (a centred target may be found)
    for metric in ("reach_error_cm", "look_error_px", "hand_in_image_rate",
                   "reach_error_constant_cm", "reach_error_nn_cm", "reach_error_image_frac"):
        assert np.isnan(m[metric]), metric
    assert (r.out_dir / "plots" / "arm_head_map_learning_curve.png").exists()


def test_found_rates_are_gated_by_default():
    from devstages.stages.arm_head_map.stage import ArmHeadMapStage

    gate = ArmHeadMapStage.default_gate
    assert gate["target_found_rate"] == {"min": 0.9} and gate["hand_found_rate"] == {"min": 0.9}


def test_a_non_finite_joint_command_never_reaches_the_physics():
    from pathlib import Path

    import pytest

    from devstages.sim.scene_config import SceneConfig
    from devstages.sim.world import World

    robot = Path(__file__).resolve().parents[3] / "robots" / "baltazar"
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

    axes = [{"name": "a", "delta_rad": [0.3, 0, 0, 0, 0, 0]},
            {"name": "b", "delta_rad": [0, 0.3, 0, 0, 0, 0]}]
    cases = [
        ({"synergy_axes": axes}, r"params\.synergy_axes: expected 3 axes"),
        ({"synergy_axes": axes + [{"name": "c", "delta_rad": [0.1, 0.2]}]},
         r"params\.synergy_axes\[2\]\.delta_rad: expected 6 values"),
        ({"synergy_axes": axes + [{"name": "c", "delta_rad": [0.6, 0, 0, 0, 0, 0]}]},
         r"params\.synergy_axes: the three axes must be independent"),
        ({"palm_hold_joints": ["wrist_rotation", "wrist"]},
         r"params\.palm_hold_joints: the arm has no joint 'wrist'"),
        ({"palm_hold_joints": ["wrist_flexion"]},
         r"params\.palm_hold_joints: expected two different arm joints"),
        ({"palm_tip": "hnad"}, r"params\.palm_tip: robot 'baltazar' has no tip 'hnad'"),
        ({"palm_level_axis": [0, 0, 0]}, r"params\.palm_level_axis: expected a non-zero"),
        ({"synergy_centre_rad": [0.0, 0.1]}, r"params\.synergy_centre_rad: expected 6 values"),
        ({"arm_rest_rad": [0.0] * 7}, r"params\.arm_rest_rad: expected 6 values"),
        ({"test_region_lower_m": [0.3, -0.3, 0.7], "test_region_upper_m": [0.2, 0.0, 0.8]},
         r"params\.test_region_lower_m: every lower corner value must be below"),
        ({"curve_samples": [0, 10]}, r"params\.curve_samples: sample counts must be >= 1"),
    ]
    for params, message in cases:
        with pytest.raises(InputError, match=r"stages\[0\]\." + message):
            _load(tmp_path, params)
    assert _load(tmp_path, {"palm_hold_joints": []}).stages[0].params.palm_hold_joints == ()
