"""Reachability scoring: a wrong in/out answer counts unless the object lies within the
borderline band of the true babbled region's edge; the strict figure counts every object."""

import pytest

from devstages.stages.near_space_map.trials import pooled_metrics


def _match(reach_true: bool, reach_mapped: bool, margin_cm: float) -> dict:
    return {"true": "o", "colour": "red", "error_cm": 0.5, "reach_true": reach_true,
            "reach_mapped": reach_mapped, "reach_margin_cm": margin_cm, "shape_true": "box",
            "shape_mapped": "box", "size_true_m": 0.04, "size_mapped_m": 0.04,
            "hidden_fraction": 0.0}


def _scores(matches):
    return [{"true": len(matches), "mapped": len(matches), "tp": len(matches),
             "matches": matches, "missed": [], "false": []}]


def test_a_wrong_answer_at_the_edge_is_borderline_and_a_clear_one_counts():
    matches = [_match(True, True, 5.0), _match(False, False, -6.0),
               _match(True, False, 0.4),    # 4 mm inside: borderline, not held against it
               _match(False, True, -3.0)]   # 3 cm outside, judged reachable: a real error
    m = pooled_metrics(_scores(matches), borderline_m=0.01)
    assert m["reachable_accuracy"] == pytest.approx(0.75)
    assert m["reachable_accuracy_strict"] == pytest.approx(0.5)
    assert m["reachable_borderline_objects"] == 1.0


def test_without_a_band_every_object_counts_and_a_robot_saying_all_reachable_fails():
    matches = [_match(False, True, -m) for m in (2.0, 4.0, 8.0)] + [_match(True, True, 3.0)]
    strict = pooled_metrics(_scores(matches))
    assert strict["reachable_accuracy"] == strict["reachable_accuracy_strict"] == 0.25
    banded = pooled_metrics(_scores(matches), borderline_m=0.01)
    assert banded["reachable_accuracy"] == 0.25  # nothing near the edge: the band changes nothing


def test_only_the_calibration_the_robot_fits_reports_a_residual():
    """A residual of a fit not made is no metric at all (never a stand-in such as -1)."""
    from devstages.stages.near_space_map import NearSpaceMapParams, NearSpaceMapStage

    names = NearSpaceMapStage.metric_names
    default = names(NearSpaceMapParams())
    assert "correction_residual_cm" in default and "calibration_residual_cm" not in default
    looks = names(NearSpaceMapParams(self_calibration=False, calibration_looks=6))
    assert "calibration_residual_cm" in looks and "correction_residual_cm" not in looks
    neither = names(NearSpaceMapParams(self_calibration=False, calibration_looks=0))
    assert not [n for n in neither if "residual" in n]
