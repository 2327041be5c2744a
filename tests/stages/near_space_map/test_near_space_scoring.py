"""Reachability scoring: every matched object counts, at the region's edge too (objects near
it are only reported); a reach for an object confirms or refutes its in/out judgement."""

import pytest

from devstages.stages.near_space_map.reach_check import confirmed, pooled_checks
from devstages.stages.near_space_map.trials import pooled_metrics


def _match(reach_true: bool, reach_mapped: bool, margin_cm: float) -> dict:
    return {"true": "o", "colour": "red", "error_cm": 0.5, "reach_true": reach_true,
            "reach_mapped": reach_mapped, "reach_margin_cm": margin_cm, "shape_true": "box",
            "shape_mapped": "box", "size_true_m": 0.04, "size_mapped_m": 0.04,
            "hidden_fraction": 0.0}


def _scores(matches):
    return [{"true": len(matches), "mapped": len(matches), "tp": len(matches),
             "matches": matches, "missed": [], "false": []}]


def test_a_wrong_answer_at_the_edge_counts_as_wrong():
    matches = [_match(True, True, 5.0), _match(False, False, -6.0),
               _match(True, False, 0.4),    # 4 mm inside, judged out: wrong, near the edge
               _match(False, True, -3.0)]   # 3 cm outside, judged reachable: wrong
    m = pooled_metrics(_scores(matches), borderline_m=0.01)
    assert m["reachable_accuracy"] == pytest.approx(0.5)
    assert m["reachable_borderline_objects"] == 1.0
    assert "reachable_accuracy_strict" not in m


def test_a_robot_saying_all_reachable_fails_whatever_the_band():
    matches = [_match(False, True, -m) for m in (0.2, 0.5, 8.0)] + [_match(True, True, 3.0)]
    assert pooled_metrics(_scores(matches))["reachable_accuracy"] == 0.25
    assert pooled_metrics(_scores(matches), borderline_m=0.01)["reachable_accuracy"] == 0.25


def test_a_reach_confirms_a_judgement_only_when_it_agrees():
    assert confirmed(True, 0.01, 0.03) and not confirmed(True, 0.05, 0.03)
    assert confirmed(False, 0.20, 0.03) and not confirmed(False, 0.02, 0.03)
    checks = [{"judged_reachable": True, "confirmed": True},
              {"judged_reachable": True, "confirmed": False},
              {"judged_reachable": False, "confirmed": True},
              {"judged_reachable": False, "confirmed": True}]
    m = pooled_checks(checks)
    assert m["reachability_confirmed_rate"] == 0.75
    assert m["reachability_checks_in"] == 2 and m["reachability_confirmed_in"] == 1
    assert m["reachability_checks_out"] == 2 and m["reachability_confirmed_out"] == 2
    assert pooled_checks([])["reachability_confirmed_rate"] != \
        pooled_checks([])["reachability_confirmed_rate"]  # nan: no reaches fail a gate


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
