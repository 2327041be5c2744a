"""Stage `vergence` on tiny images: measured fixation, pursuit and depth outcomes."""

import pytest

from devstages.testing import run_single_stage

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
    params = {**TINY, "settle_tolerance_px": 12.0, "hold_steps": 1, "neck_gain": 0.0}
    r = run_single_stage("vergence", params, scene=SCENE, out_dir=tmp_path, seed=3,
                         gate={"fixation_error_px": {"max": 1.0}})
    assert r.metrics["fixation_error_px"] > 1.0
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


def test_the_worst_sensing_profile_fixates_every_trial(tmp_path):
    """Encoder noise 0.01 rad, pixel noise 10 and an erred self-model (the limits of the
    realistic profile): the robot still reports a stable fixation in every trial and the true
    image errors meet the gate; the true eyes verge on the target while the robot's own belief
    of the fixation point carries its model error."""
    scene = {**SCENE, "pixel_noise_std": 10.0, "encoder_noise_rad": 0.01,
             "model_error": {"joint_origin_m": 0.002, "joint_origin_rad": 0.003,
                             "camera_focal_frac": 0.02, "camera_centre_px": 1.0}}
    r = run_single_stage("vergence", {**TINY, "trials": 5}, scene=scene, out_dir=tmp_path,
                         seed=2)
    m = r.metrics
    assert r.passed and m["fixated_rate"] == 1.0
    assert m["fixation_error_px"] < 1.0 and m["pursuit_error_px"] < 3.0
    assert m["settle_steps"] <= 12
    assert m["true_depth_error_cm"] < 2.0
    assert m["depth_error_cm"] > m["true_depth_error_cm"]


def _load(tmp_path, params):
    """Validate a one-stage vergence config (no run)."""
    import yaml

    from devstages.config.loader import load_config

    path = tmp_path / "vergence.yaml"
    path.write_text(yaml.safe_dump({"name": "bad", "robot": "baltazar", "scene": SCENE,
                                    "stages": [{"stage": "vergence", "params": params}]}))
    return load_config(path)


@pytest.mark.parametrize("params, message", [
    ({"distance_range_m": [0.2, 0.5, 0.9]},
     r"params\.distance_range_m: expected 2 values \(min, max\), got 3"),
    ({"distance_range_m": [0.8, 0.2]}, r"params\.distance_range_m: min 0\.8 is greater than max"),
    ({"distance_range_m": [0.0, 0.5]}, r"params\.distance_range_m: .*must be above 0"),
    ({"azimuth_range_rad": [0.1]}, r"params\.azimuth_range_rad: expected 2 values"),
    ({"elevation_range_rad": [2.0, 2.5]},
     r"params\.elevation_range_rad: \[2\.0, 2\.5\] is outside .*behind the eyes"),
    ({"arm_rest_rad": [0.0, 0.1, 0.0]},
     r"params\.arm_rest_rad: expected 6 values \(one per joint of the arm"),
    ({"moving_fraction": 0.0},
     r"params\.moving_fraction: .*pursuit_error_px cannot be measured"),
])
def test_parameters_that_cannot_run_are_bad_input(tmp_path, params, message):
    from devstages.config.errors import InputError

    with pytest.raises(InputError, match=r"stages\[0\]\." + message):
        _load(tmp_path, params)


def test_valid_ranges_load(tmp_path):
    cfg = _load(tmp_path, {"distance_range_m": [0.3, 0.3], "moving_fraction": 0.1, "trials": 3})
    assert cfg.stages[0].params.distance_range_m == (0.3, 0.3)


def test_a_range_with_no_place_above_the_table_fails_with_a_clear_message(tmp_path):
    """Straight down from the eyes, 0.5-0.8 m away, is under the table top: no trial can start."""
    params = {**TINY, "elevation_range_rad": [-1.5, -1.4], "distance_range_m": [0.5, 0.8]}
    with pytest.raises(ValueError, match="vergence: no target position satisfies the ranges.*"
                                         "elevation_range_rad"):
        run_single_stage("vergence", params, scene=SCENE, out_dir=tmp_path)
