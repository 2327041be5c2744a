"""Stage `near_space_map` on tiny scenes: objects found, told apart by disparity, not reported
twice, classified reachable; gates that fail when they should."""

import math

import pytest

from devstages.testing import run_single_stage
from near_space_helpers import synthetic_arm_head_map

IMAGES = {"width_px": 96, "height_px": 72}


def _obj(name, shape, colour, size, x, y, **kw):
    return {"name": name, "shape": shape, "colour": colour, "size_m": size,
            "position_m": [x, y, 0.0], **kw}


@pytest.fixture(scope="module")
def ahm():
    return synthetic_arm_head_map()


def _run(tmp_path, ahm, objects, params=None, **kw):
    scene = {"image": IMAGES, "objects": objects}
    return run_single_stage("near_space_map", {"scenes": 0, **(params or {})}, scene=scene,
                            out_dir=tmp_path, products={"arm_head_map": ahm}, **kw)


def test_two_objects_of_one_colour_at_two_depths_are_both_found_and_reachability_told(
        tmp_path, ahm):
    """A red ball in front of (and touching in the image) a red block 10 cm further away, one
    colour region in each eye: disparity (3 px apart) tells them apart. The ball lies where the babbled palm was,
    the far blue cylinder does not."""
    objects = [_obj("ball", "sphere", "red", 0.05, 0.30, -0.07),
               _obj("block", "box", "red", 0.04, 0.40, -0.05),
               _obj("far", "cylinder", "blue", 0.04, 0.55, 0.22, height_m=0.06)]
    r = _run(tmp_path, ahm, objects)
    m = r.metrics
    assert r.passed
    assert m["configured_objects"] == 3 and m["detection_recall"] == 1.0
    assert m["detection_precision"] == 1.0 and m["localization_error_cm"] < 2.0
    smap = r.products["near_space_map"]
    reds = sorted(smap.by_colour("red"), key=lambda o: o.position_m[0])
    assert len(reds) == 2 and reds[1].position_m[0] - reds[0].position_m[0] > 0.04
    assert reds[0].head_coords[2] > reds[1].head_coords[2]  # nearer: more vergence
    assert reds[0].reachable and not smap.by_colour("blue")[0].reachable
    assert m["reachable_accuracy"] == 1.0
    assert (r.out_dir / "plots" / "near_space_map_map.png").exists()
    # exact self-observation: the self-calibration is fitted and is (nearly) the identity
    assert 0.0 <= m["correction_residual_cm"] < 0.2
    for o in smap:
        assert math.dist(o.position_m, o.extra["position_head_model_m"]) < 0.005


def test_a_partly_hidden_object_is_reported_once(tmp_path, ahm):
    """A box partly hidden behind a ball (seen in several glances, from several postures): one
    box in the map, and it is where the box is."""
    objects = [_obj("ball", "sphere", "green", 0.05, 0.33, 0.02),
               _obj("box", "box", "yellow", 0.05, 0.40, 0.045)]
    r = _run(tmp_path, ahm, objects)
    smap = r.products["near_space_map"]
    assert len(smap.by_colour("yellow")) == 1 and len(smap.by_colour("green")) == 1
    assert r.metrics["detection_precision"] == 1.0 and r.metrics["detection_recall"] == 1.0
    assert r.metrics["localization_error_cm"] < 2.0


@pytest.mark.xfail(strict=True, reason="known limit: a wide box cut in two by a thin post in "
                                       "front is mapped as two boxes (the pieces' occluding "
                                       "edges mislead the disparity match)")
def test_an_object_cut_in_two_by_an_occluder_is_reported_once(tmp_path, ahm):
    objects = [_obj("post", "cylinder", "green", 0.02, 0.34, 0.0, height_m=0.08),
               _obj("wall", "box", "yellow", 0.06, 0.42, 0.0)]
    r = _run(tmp_path, ahm, objects, gate={"detection_precision": {"min": 0.0}})
    assert len(r.products["near_space_map"].by_colour("yellow")) == 1


def test_random_scenes_meet_the_gate_and_a_far_tighter_tolerance_fails(tmp_path, ahm):
    """Two random scenes of the pool; a 1 mm localisation gate fails although detection holds."""
    pool = [_obj("a", "sphere", "red", 0.05, 0.3, 0.1), _obj("b", "box", "green", 0.04, 0.4, 0.0),
            _obj("c", "cylinder", "blue", 0.04, 0.35, -0.1, height_m=0.06)]
    r = _run(tmp_path, ahm, pool, {"scenes": 2, "objects_per_scene": [3, 3]},
             gate={"localization_error_cm": {"max": 0.1}, "detection_recall": {"min": 0.9}})
    m = r.metrics
    assert m["objects_total"] == 6 and m["detection_recall"] >= 0.8
    assert 0.1 < m["localization_error_cm"] < 2.0
    assert not r.passed
    assert m["images_rendered"] > 0 and math.isfinite(m["images_per_object"])


def test_an_empty_table_fails_the_gate(tmp_path, ahm):
    """Nothing to map: recall cannot be measured, so the gate fails instead of passing."""
    parked = [_obj("p", "sphere", "red", 0.04, 0.0, -2.0, on_table=False, kinematic=True)]
    parked[0]["position_m"] = [0.0, -2.0, -5.0]
    r = _run(tmp_path, ahm, parked)
    assert r.metrics["configured_objects"] == 0
    assert not r.passed


def test_a_pool_too_small_for_the_scenes_is_bad_input(tmp_path, ahm):
    from devstages.config.errors import InputError

    with pytest.raises(InputError, match=r"params\.objects_per_scene: scenes of up to 6 objects "
                                         r"need as many pool objects; the scene has 1"):
        _run(tmp_path, ahm, [_obj("a", "sphere", "red", 0.05, 0.3, 0.1)], {"scenes": 1})


def test_a_stray_uncentred_foveation_next_to_a_centred_one_of_its_colour_is_dropped():
    """Under pixel noise tracking can go astray: the one-frame estimate of a foveation that
    never centred, near a centred one of its colour, is that object seen badly."""
    from types import SimpleNamespace as F

    import numpy as np

    from devstages.stages.near_space_map.explore import drop_strays

    good = F(colour="red", centred=True, point_m=np.array([0.3, 0.0, 0.65]))
    stray = F(colour="red", centred=False, point_m=np.array([0.25, 0.03, 0.66]))
    far = F(colour="red", centred=False, point_m=np.array([0.5, 0.2, 0.65]))
    other = F(colour="blue", centred=False, point_m=np.array([0.26, 0.02, 0.65]))
    kept = drop_strays([good, stray, far, other], 0.12)
    assert kept == [good, far, other]


def test_reaching_refutes_a_robot_that_calls_everything_reachable(tmp_path, ahm):
    """Two scenes of objects mostly far out of the babbled region: reached for through the
    arm-head map, the objects judged unreachable are not reached. With a coverage slack of
    50 cm the robot calls everything reachable; the coverage score shares the rule and is
    fooled (accuracy 1), the reaches are not: the palm never gets to the far objects."""
    pool = [_obj("a", "sphere", "red", 0.05, 0.3, -0.1),
            _obj("b", "box", "green", 0.04, 0.5, 0.2),
            _obj("c", "cylinder", "blue", 0.04, 0.35, -0.1, height_m=0.06)]
    params = {"scenes": 2, "objects_per_scene": [3, 3], "reach_checks_per_class": 2}
    honest = _run(tmp_path / "honest", ahm, pool, params).metrics
    assert honest["reachability_checks_in"] + honest["reachability_checks_out"] >= 2
    assert honest["reachability_confirmed_rate"] >= 0.75
    boastful = _run(tmp_path / "boastful", ahm, pool, {**params, "coverage_slack_m": 0.5},
                    gate={"reachable_accuracy": {"min": 0.9},
                          "reachability_confirmed_rate": {"min": 0.8}})  # the pathway's
    m = boastful.metrics
    assert m["reachability_checks_out"] == 0 and m["reachability_checks_in"] >= 2
    assert m["reachable_accuracy"] == 1.0
    assert m["reachability_confirmed_rate"] < 0.5 and not boastful.passed
