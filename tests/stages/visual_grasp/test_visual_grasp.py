"""Stage `visual_grasp` on a tiny scene: measured grasps, the paired open-loop
baseline, the Jacobian memory product, and gates that fail when the servo cannot work."""

import numpy as np
import pytest

from devstages.control.broyden import JacobianMemory
from devstages.testing import run_single_stage
from grasp_fixtures import kinematic_arm_head_map

SCENE = {"table": True, "image": {"width_px": 64, "height_px": 48},
         "objects": [{"name": "ball", "shape": "sphere", "colour": "red", "size_m": 0.05,
                      "position_m": [0.3, -0.15, 0.0]},
                     {"name": "block", "shape": "box", "colour": "green", "size_m": 0.04,
                      "position_m": [0.3, -0.2, 0.0]}]}
SMALL = {"trials": 3, "align_tolerance_px": 1.0, "heldout_placements": 0,
         "compare_model_open_loop": False}  # test_learning_and_baselines.py covers both
# the default gate without the learning gate (no held-out evaluation here)
GATE = {"grasp_success_rate": {"min": 0.9}, "grasp_gain_over_open_loop": {"min": 0.05}}


@pytest.fixture(scope="module")
def products():
    return {"arm_head_map": kinematic_arm_head_map(samples=300)}


def test_visual_grasp_lifts_and_keeps_its_jacobians(tmp_path, products):
    r = run_single_stage("visual_grasp", SMALL, scene=SCENE, out_dir=tmp_path, products=products,
                         gate={"grasp_success_rate": {"min": 0.66}})
    m = r.metrics
    assert r.passed, m
    assert m["aligned_rate"] >= 0.66 and m["final_alignment_px"] <= 1.0
    assert 0 < m["touch_to_close_steps"] < 120
    assert np.isfinite(m["open_loop_success_rate"]) and np.isfinite(m["servo_steps_median"])
    memory = r.products["image_jacobian"]
    assert isinstance(memory, JacobianMemory) and len(memory) == m["jacobians_stored"] >= 1
    assert memory.jacobians.shape[1:] == (4, 3)
    saved = r.out_dir / r.summary["stages"][0]["products"]["image_jacobian"]
    assert JacobianMemory.load(saved).keys.shape == memory.keys.shape
    assert (r.out_dir / "plots" / "visual_grasp_servo_error.png").exists()
    assert (r.out_dir / "plots" / "visual_grasp_strip.png").exists()


def test_the_gate_fails_when_the_servo_cannot_align(tmp_path, products):
    """One servo step allowed: the exploratory moves use it up, nothing aligns, no grasp."""
    params = {**SMALL, "trials": 2, "max_servo_steps": 1, "compare_open_loop": False,
              "grasp_attempts": 1}
    r = run_single_stage("visual_grasp", params, scene=SCENE, out_dir=tmp_path, products=products,
                         gate=GATE)
    assert not r.passed
    assert r.metrics["grasp_success_rate"] == 0.0 and r.metrics["aligned_rate"] == 0.0


def test_a_grasp_the_hand_felt_fail_is_restarted(tmp_path, products, monkeypatch):
    """The first approach of each placement misses (the servo gives up without a touch): the
    hand feels nothing, withdraws, the eyes find the object again and the restart grasps it.
    What the restarts add is measured apart from the first grasps."""
    from devstages.grasping.servo import VisualServo

    real, calls = VisualServo.run, []

    def first_misses(self, ctx, k, seen, pre, frames=None, **kw):
        calls.append(k)
        if calls.count(k) == 1:
            return {"touched": False, "touch_step": -1, "aligned": False, "servo_steps": 0,
                    "servo_errors": [], "explored": False}
        return real(self, ctx, k, seen, pre, frames, **kw)

    monkeypatch.setattr(VisualServo, "run", first_misses)
    params = {**SMALL, "trials": 1, "compare_open_loop": False}
    once = run_single_stage("visual_grasp", {**params, "grasp_attempts": 1}, scene=SCENE,
                            out_dir=tmp_path / "once", products=products, gate=GATE)
    assert once.metrics["grasp_success_rate"] == 0.0
    calls.clear()
    r = run_single_stage("visual_grasp", {**params, "grasp_attempts": 2}, scene=SCENE,
                         out_dir=tmp_path / "twice", products=products, gate=GATE)
    m = r.metrics
    assert m["grasp_first_attempt_success_rate"] == 0.0 and m["grasp_attempts_mean"] == 2.0
    assert m["grasp_success_rate"] == 1.0, m


def test_reach_uses_the_reachable_objects_of_a_near_space_map(tmp_path, products):
    from devstages.perception.near_space_map import MappedObject, NearSpaceMap

    def mapped(i, colour, reachable):
        return MappedObject(id=i, colour=colour, rgb=(200.0, 0.0, 0.0), shape="sphere",
                            head_coords=(-0.6, -0.7, 0.18), head_rad=(-0.1, 0.75),
                            eyes_rad=(0.0, -0.08, 0.08), position_m=(0.3, -0.15, 0.66),
                            apparent_size_px=8.0, size_m=0.05, reachable=reachable)

    nsm = NearSpaceMap([mapped(0, "red", True), mapped(1, "green", False)])
    r = run_single_stage("reach", {"trials": 1}, scene=SCENE, out_dir=tmp_path,
                         products={**products, "near_space_map": nsm})
    assert r.metrics["trials"] == 2  # the one reachable mapped object, then one placement
    assert r.metrics["found_rate"] == 1.0 and r.metrics["reach_error_cm"] < 10.0
