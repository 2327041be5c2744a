"""Stage `vergence` on tiny images: measured fixation, pursuit and depth outcomes."""

import pytest

from devstages.core.testing import run_single_stage

SCENE = {"image": {"width_px": 64, "height_px": 48},
         "objects": [{"name": "target", "shape": "sphere", "colour": "orange", "size_m": 0.04,
                      "kinematic": True, "on_table": False, "position_m": [0.4, 0.0, 0.8]}]}
TINY = {"trials": 4, "pursuit_steps": 15}


def test_fixation_and_pursuit_meet_the_gate(tmp_path):
    r = run_single_stage("vergence", TINY, scene=SCENE, out_dir=tmp_path)
    m = r.metrics
    assert r.passed
    assert m["fixation_error_px"] < 1.0 and m["fixated_rate"] == 1.0
    assert m["pursuit_error_px"] < 3.0
    assert m["depth_error_cm"] < 3.0  # vergence gives depth from the head's own angles
    assert m["settle_steps"] <= 10
    assert (r.out_dir / "plots" / "vergence_fixation.png").exists()


def test_a_loose_tolerance_fails_the_gate(tmp_path):
    """Stopping as soon as the blob is within 12 px leaves the eyes off target: the gate sees it."""
    params = {**TINY, "settle_tolerance_px": 12.0, "hold_steps": 1, "moving_fraction": 0.0,
              "neck_gain": 0.0}
    r = run_single_stage("vergence", params, scene=SCENE, out_dir=tmp_path, seed=3)
    assert r.metrics["fixation_error_px"] > 1.0
    assert r.metrics["pursuit_error_px"] != r.metrics["pursuit_error_px"]  # NaN: no pursuit
    assert not r.passed


def test_missing_target_object_is_bad_input_before_the_run(tmp_path):
    from devstages.config.errors import InputError

    with pytest.raises(InputError, match=r"stages\[0\]\.params\.target: the scene has no object "
                                         "'target'"):
        run_single_stage("vergence", TINY, scene={"image": SCENE["image"]}, out_dir=tmp_path)
    assert not (tmp_path / "run").exists()


def test_noisy_pixels_and_encoders_still_fixate(tmp_path):
    scene = {**SCENE, "pixel_noise_std": 8.0, "encoder_noise_rad": 0.002}
    r = run_single_stage("vergence", {**TINY, "trials": 3}, scene=scene, out_dir=tmp_path, seed=1)
    assert r.metrics["fixation_error_px"] < 1.0 and r.metrics["pursuit_error_px"] < 3.0
