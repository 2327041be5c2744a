"""Stage `visual_grasp`: the strong open-loop baseline beside D5.2's, and the held-out learning
measurement (frozen memories, probes counted apart) with a gate that a memory that never learns
fails."""

import numpy as np
import pytest

from devstages.control.broyden import JacobianMemory
from devstages.stages.visual_grasp.learning import FrozenMemory, learning_metrics
from devstages.stages.visual_grasp.params import VisualGraspParams, visual_grasp_problems
from devstages.testing import run_single_stage
from grasp_fixtures import kinematic_arm_head_map

SCENE = {"table": True, "image": {"width_px": 64, "height_px": 48},
         "objects": [{"name": "ball", "shape": "sphere", "colour": "red", "size_m": 0.05,
                      "position_m": [0.3, -0.15, 0.0]}]}
LEARN = {"trials": 2, "align_tolerance_px": 1.0, "memory_radius": 1.0, "heldout_placements": 1,
         "learning_checkpoints": [0, 2], "compare_open_loop": False,
         "compare_model_open_loop": False, "grasp_attempts": 1}


@pytest.fixture(scope="module")
def products():
    return {"arm_head_map": kinematic_arm_head_map(samples=300)}


def _record(mark, steps, probes, lifted=True):
    return {"placement": 0, "checkpoint": mark, "found": True, "lifted": lifted,
            "servo_steps": steps, "probes": probes, "final_alignment_px": 1.0}


def test_learning_gain_counts_servo_steps_not_the_probes():
    """Skipping the 3 probes alone is no gain; fewer servo steps are."""
    same = [_record(0, 4, 3), _record(20, 4, 0)]
    assert learning_metrics(same, (0, 20))["learning_gain"] == 0.0
    fewer = [_record(0, 4, 3), _record(0, 2, 3), _record(20, 2, 0), _record(20, 1, 0)]
    m = learning_metrics(fewer, (0, 20))
    assert m["learning_gain"] == pytest.approx(0.5)
    assert m["heldout_probes_after_0"] == 3.0 and m["heldout_probes_after_20"] == 0.0
    missed = [_record(0, 2, 3), {"placement": 1, "checkpoint": 0, "found": False,
                                 "lifted": False}]
    assert learning_metrics(missed, (0,))["heldout_first_attempt_success_after_0"] == 0.5


def test_a_frozen_memory_recalls_and_never_stores():
    memory = JacobianMemory(0.5)
    memory.store(np.zeros(3), np.ones((4, 3)))
    frozen = FrozenMemory(memory)
    memory.store(np.ones(3), 2 * np.ones((4, 3)))   # later training does not reach the copy
    frozen.store(np.ones(3), 3 * np.ones((4, 3)))   # and the copy itself keeps nothing
    assert len(frozen) == 1 and np.all(frozen.recall(np.ones(3) * 0.1) == 1.0)


def test_checkpoints_are_checked_against_the_trials():
    bad = VisualGraspParams(trials=10, learning_checkpoints=(0, 5, 20))
    keys = [k for k, _ in visual_grasp_problems(bad, _Scene(), _Robot())]
    assert keys == ["learning_checkpoints"]
    ok = VisualGraspParams(trials=10, heldout_placements=0, learning_checkpoints=(0, 5, 20))
    assert visual_grasp_problems(ok, _Scene(), _Robot()) == []


class _Obj:
    name, kinematic = "ball", False


class _Scene:
    objects = [_Obj()]


class _Robot:
    name, groups = "r", {"arm": None, "hand": None}


def test_a_memory_that_never_learns_fails_the_learning_gate(tmp_path, products, monkeypatch):
    """Training stores nothing: every checkpoint explores the held-out placement afresh and
    steers as well as no memory, so learning_gain is 0 and its gate fails, while the grasps
    themselves still succeed."""
    monkeypatch.setattr(JacobianMemory, "store", lambda self, key, jacobian: None)
    r = run_single_stage("visual_grasp", LEARN, scene=SCENE, out_dir=tmp_path, products=products,
                         gate={"learning_gain": {"min": 0.2}})
    m = r.metrics
    assert not r.passed
    assert m["learning_gain"] == 0.0
    assert m["heldout_probes_after_0"] == m["heldout_probes_after_2"] == 3.0
    assert m["heldout_first_attempt_success_after_0"] == 1.0
    assert (r.out_dir / "plots" / "visual_grasp_learning.png").exists()


def test_the_strong_baseline_grasps_and_a_learning_memory_passes(tmp_path, products):
    """With an exact own model the open loop to the servo's own target lifts the object too:
    the servo is not credited with what knowing the object's position alone gives. The memory
    that did learn steers the held-out grasp without probes and in fewer servo steps."""
    params = {**LEARN, "compare_model_open_loop": True}
    r = run_single_stage("visual_grasp", params, scene=SCENE, out_dir=tmp_path, products=products,
                         gate={"grasp_gain_over_model_open_loop": {"min": 0.0},
                               "learning_gain": {"min": 0.2}})
    m = r.metrics
    assert m["model_open_loop_success_rate"] == 1.0 and m["grasp_success_rate"] == 1.0, m
    assert m["grasp_gain_over_model_open_loop"] == 0.0 and m["model_open_loop_reach_error_cm"] < 2
    assert np.isnan(m["open_loop_success_rate"])  # not run: compare_open_loop false
    assert m["heldout_probes_after_0"] == 3.0 and m["heldout_probes_after_2"] == 0.0
    assert m["learning_gain"] >= 0.2 and r.passed, m
