"""imitate_reach under a wrong head model: the robot's own reach gets to the target because every
stereo point goes through the fixation correction babbling taught (`self_calibration`), paired
against the head model's raw points on the same demonstrations.

The arm-head map is filled as babbling would fill it under that model error, without rendering:
the true marker position at each babbled posture is projected into the TRUE eyes (home posture)
and triangulated back with the robot's erred eyes; that belief, in fixation coordinates, is what
the map holds against the posture."""

import numpy as np
import pytest
import yaml

from devstages.testing import run_single_stage
from devstages.record.reader import read_log

from test_imitate_reach import LOG, SCENE

# realistic amounts (configs/pathway_realistic.yaml), drawn once from a fixed seed: the head
# model then puts the table's targets ~5 cm off
MODEL_ERROR = {"joint_origin_m": 0.002, "joint_origin_rad": 0.003, "camera_focal_frac": 0.02,
               "camera_centre_px": 1.0, "seed": 22}
ERRED_SCENE = {**SCENE, "model_error": MODEL_ERROR}
PASS = {"rounds": {"min": 0}}
PARAMS = {"rounds": 3, "switch_fraction": 0.0, "targets_per_round": [2, 2]}


def _babbled_map_under_model_error(tmp_path, samples: int = 300):
    from devstages.bench.world_awareness import table_synergy
    from devstages.config.loader import load_config
    from devstages.learning.arm_head_map import ArmHeadMap, FixationFrame
    from devstages.perception.stereo import triangulate
    from devstages.sim.world import World

    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump({"name": "map", "robot": "baltazar", "scene": ERRED_SCENE,
                                    "stages": [{"stage": "imitate_reach"}]}))
    cfg = load_config(path)
    with World.open(cfg.scene, cfg.robot_dir, seed=0) as world:
        synergy = table_synergy(world.groups["arm"])
        model_eyes = world.eye_poses()  # the robot's own (erred) eye poses at home
        left, right = model_eyes["left"][:3, 3], model_eyes["right"][:3, 3]
        frame = FixationFrame(tuple(0.5 * (left + right)), float(np.linalg.norm(left - right)))
        out = ArmHeadMap(synergy, frame)
        true_marker = world.truth.chain("hand_marker")
        postures, believed = [], []
        for q in synergy.posture(np.random.default_rng(0).uniform(-1, 1, (samples, 3))):
            p = true_marker.position(q)
            uv = [world.truth.project(eye, p, inside_only=False) for eye in ("left", "right")]
            if None in uv:
                continue
            point = triangulate(uv[0], uv[1], model_eyes["left"], model_eyes["right"],
                                world.camera_intrinsics("left"),
                                world.camera_intrinsics("right")).point_m
            postures.append(q)
            believed.append(point)
        out.add(frame.coords(np.array(believed)), np.array(postures))
        raw_error = float(np.median(np.linalg.norm(
            np.array(believed) - [true_marker.position(q) for q in postures], axis=1)))
    return out, raw_error


def _target_errors_m(result) -> list[float]:
    rounds = [m.data for m in read_log(result.out_dir / "run.mcap").on("/imitate_reach/round")]
    return [r["target_error_m"] for r in rounds]


@pytest.fixture(scope="module")
def babbled_map(tmp_path_factory):
    return _babbled_map_under_model_error(tmp_path_factory.mktemp("map"))


def test_the_head_model_is_wrong_by_centimetres_in_this_scene(babbled_map):
    _, raw_error_m = babbled_map
    assert raw_error_m > 0.02  # what the correction has to take away


def test_self_calibrated_stereo_gets_the_reach_to_the_target(tmp_path, babbled_map):
    ahm, _ = babbled_map
    runs = {}
    for calibrate in (True, False):
        runs[calibrate] = run_single_stage(
            "imitate_reach", {**PARAMS, "self_calibration": calibrate}, scene=ERRED_SCENE,
            seed=2, out_dir=tmp_path / str(calibrate), gate=PASS, log=LOG,
            products={"arm_head_map": ahm})
    calibrated, raw = (_target_errors_m(runs[c]) for c in (True, False))
    # the same demonstrations, the robot's VITE target against the true pre-grasp point
    assert max(calibrated) < 0.02  # raw: 1.7-3.4 cm here
    assert np.median(raw) > np.median(calibrated) + 0.01
    m = runs[True].metrics
    assert m["reach_success_rate"] == 1.0 and m["reach_error_cm"] < 1.5
    assert m["goal_accuracy"] == 1.0 and m["anticipation_rate"] == 1.0
    log = read_log(runs[True].out_dir / "run.mcap")
    assert log.on("/imitate_reach/fixation_correction")  # what the robot learnt is logged
    assert not read_log(runs[False].out_dir / "run.mcap").on("/imitate_reach/fixation_correction")
