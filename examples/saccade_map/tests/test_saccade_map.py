"""The example stage's tests: the contract (devstages.testing.check_stage: through the real
loader and scheduler, twice with one seed), what it measures, and its product alone."""

import numpy as np
import pytest

from devstages.testing import check_stage, run_stage
from devstages_saccades.saccade_map import SaccadeMap, offset_features
from devstages_saccades.stage import SaccadeMapStage

TARGET = {"name": "target", "shape": "sphere", "colour": "orange", "size_m": 0.03,
          "kinematic": True, "on_table": False, "position_m": [0.45, 0.0, 0.85]}
SCENE = {"image": {"width_px": 64, "height_px": 48}, "objects": [TARGET]}
ARM_DOWN = {"arm_rest_rad": [0.0, 0.15, 0.0, 0.0, 0.0, 0.0]}  # baltazar's, out of view
TINY = {"babble_moves": 16, "test_saccades": 4, **ARM_DOWN}


def test_the_stage_keeps_the_contract(tmp_path):
    check = check_stage(SaccadeMapStage, tmp_path, TINY, scene=SCENE, seed=5,
                        gate={"babble_pairs": {"min": 0}})
    smap = check.runs[0].products["saccade_map"]
    assert smap.weights.shape == (3, 8) and smap.samples >= 9


def test_one_learned_saccade_brings_targets_near_the_fovea(tmp_path):
    run = run_stage(SaccadeMapStage, tmp_path, {"babble_moves": 30, "test_saccades": 8, **ARM_DOWN},
                    scene=SCENE, seed=1)
    m = run.metrics
    assert run.passed, run.record["gate"]
    # measured, not assumed: targets start several pixels out and end within about one
    assert m["initial_error_px"] > 4.0
    assert m["saccade_error_px"] < 0.3 * m["initial_error_px"]
    assert m["corrected_error_px"] <= m["saccade_error_px"] + 0.2


def test_a_map_that_learned_nothing_fails_its_gate(tmp_path):
    # a ridge of 10 shrinks the map to almost nothing: saccades barely move (measured: 10.0 px
    # before, 9.97 px after), so the gate must fail
    run = run_stage(SaccadeMapStage, tmp_path, {"babble_moves": 12, "test_saccades": 6,
                                                 "ridge": 10.0, **ARM_DOWN}, scene=SCENE, seed=1)
    assert not run.passed
    assert run.metrics["saccade_error_px"] > 1.0


def test_bad_parameters_are_bad_input(tmp_path):
    from devstages.config.errors import InputError

    with pytest.raises(InputError, match=r"stages\[0\]\.params\.target: the scene has no "
                                         "object 'ball'"):
        run_stage(SaccadeMapStage, tmp_path, {"target": "ball"}, scene=SCENE)
    with pytest.raises(InputError, match="no joint group 'eyeballs'"):
        run_stage(SaccadeMapStage, tmp_path, {"eye_group": "eyeballs"}, scene=SCENE)


def test_the_fit_recovers_a_known_retinotopic_map():
    """Synthetic pinhole eyes (focal length 90 px, 128x96): the fitted map inverts them."""
    rng = np.random.default_rng(0)
    f, w, h = 90.0, 128, 96

    def seen(angles):  # per eye (pan, tilt) of the target from the fovea -> centroid
        return w / 2 + f * np.tan(angles[0]), h / 2 + f * np.tan(angles[1])

    before, after, moves = [], [], []
    for _ in range(60):
        start = rng.uniform(-0.3, 0.3, 2)
        move = rng.uniform(-0.2, 0.2, 2)
        before.append(offset_features(seen(start), w, h))
        after.append(offset_features(seen(start - move), w, h))
        moves.append(move)
    smap = SaccadeMap.fit(("pan", "tilt"), ("left",), np.array(before), np.array(after),
                          np.array(moves), ridge=0.0)
    for angles in ([0.25, -0.1], [-0.05, 0.2]):
        move = smap.saccade({"left": seen(np.array(angles))}, w, h)
        assert np.allclose(move, angles, atol=5e-3)  # 0.3 deg: the cubic features
