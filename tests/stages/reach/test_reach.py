"""Stage `reach` on a tiny scene: the open-loop reach through the arm-head map is measured
against where the object truly was, and a worse map gives a measurably worse reach."""

import pytest

from devstages.testing import run_single_stage
from grasp_fixtures import kinematic_arm_head_map

SCENE = {"table": True, "image": {"width_px": 64, "height_px": 48},
         "objects": [{"name": "ball", "shape": "sphere", "colour": "red", "size_m": 0.05,
                      "position_m": [0.3, -0.15, 0.0]},
                     {"name": "block", "shape": "box", "colour": "green", "size_m": 0.04,
                      "position_m": [0.3, -0.2, 0.0]}]}


@pytest.fixture(scope="module")
def dense_map():
    return kinematic_arm_head_map(samples=300)


def test_reach_measures_the_open_loop_error(tmp_path, dense_map):
    r = run_single_stage("reach", {"trials": 3}, scene=SCENE, out_dir=tmp_path,
                         products={"arm_head_map": dense_map})
    m = r.metrics
    assert m["found_rate"] == 1.0 and m["trials"] == 3
    assert 0.0 < m["reach_error_cm"] < 10.0  # near the object, not on it: the map's error
    assert 0.0 <= m["reach_success_rate"] <= 1.0 and m["images_rendered"] > 0


def test_a_sparser_arm_head_map_reaches_worse_and_fails_a_tight_gate(tmp_path, dense_map):
    """The same placements (same seed) through a map of 3 babbled postures instead of 300: the
    open-loop reach has nothing to correct it, so its error grows and the gate catches it."""
    params = {"trials": 3, "use_near_space_map": False}
    gate = {"reach_error_cm": {"max": 3.0}}
    dense = run_single_stage("reach", params, scene=SCENE, out_dir=tmp_path / "dense",
                             products={"arm_head_map": dense_map}, gate=gate)
    sparse = run_single_stage("reach", params, scene=SCENE, out_dir=tmp_path / "sparse",
                              products={"arm_head_map": kinematic_arm_head_map(samples=3)},
                              gate=gate)
    assert dense.passed, dense.metrics
    assert sparse.metrics["reach_error_cm"] > dense.metrics["reach_error_cm"] + 2.0
    assert not sparse.passed
