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
