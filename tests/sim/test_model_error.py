"""scene.model_error: the robot's chains and intrinsics are erred, the simulated body is not.

A point the robot projects with its own model lands a few pixels off where it is rendered, while
the truth's projection and the rendered images are exactly those of the error-free world.
"""

from pathlib import Path

import numpy as np
import pytest

from devstages.cli import main
from devstages.config.errors import InputError
from devstages.config.loader import load_config
from devstages.perception.camera import project
from devstages.sim.scene_config import ImageConfig, ModelErrorConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World

ROOT = Path(__file__).resolve().parents[2]
BALTAZAR = ROOT / "robots" / "baltazar"
ERROR = ModelErrorConfig(joint_origin_m=0.002, joint_origin_rad=0.003, camera_focal_frac=0.02,
                         camera_centre_px=1.0)
TIPS = ("left_eye", "right_eye", "hand", "hand_marker")


def _scene(model_error):
    return SceneConfig(table=False, image=ImageConfig(width_px=64, height_px=48),
                       model_error=model_error,
                       objects=(ObjectConfig(name="dot", shape="sphere", colour="red",
                                             size_m=0.02, on_table=False, kinematic=True),))


def _red_centroid(image):
    a = image.astype(int)
    rows, cols = np.nonzero((a[:, :, 0] > 100) & (a[:, :, 1] < 80) & (a[:, :, 2] < 80))
    return None if len(rows) < 4 else np.array([cols.mean() + 0.5, rows.mean() + 0.5])


def _offsets(world, rng, n=12):
    """Per visible placement: (|robot-model projection - rendered|, |truth projection -
    rendered|) in px, left eye."""
    model_off, truth_off = [], []
    for _ in range(n):
        world.set_joints("head", [rng.uniform(-0.3, 0.3), rng.uniform(0.0, 0.6)])
        world.set_joints("eyes", [rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.0),
                                  rng.uniform(0.0, 0.2)])
        true_pose = world.truth.eye_pose("left")
        point = true_pose[:3, 3] + true_pose[:3, :3] @ [rng.uniform(-0.04, 0.04),
                                                        rng.uniform(-0.03, 0.03), 0.4]
        world.experimenter.place("dot", point)
        seen = _red_centroid(world.render_eyes()["left"])
        if seen is None:
            continue
        js = world.joint_state()
        uv_model, _ = project(point, world.eye_poses(js)["left"], world.camera_intrinsics("left"))
        uv_truth = world.truth.project("left", point, inside_only=False)
        model_off.append(float(np.linalg.norm(uv_model[0] - seen)))
        truth_off.append(float(np.linalg.norm(np.array(uv_truth) - seen)))
    return np.array(model_off), np.array(truth_off)


def test_erred_model_projects_off_the_rendered_pixel_and_truth_does_not():
    rng = np.random.default_rng(0)
    with World.open(_scene(ERROR), BALTAZAR, seed=3) as world:
        model_off, truth_off = _offsets(world, rng)
    assert len(model_off) >= 8
    assert np.max(truth_off) < 1.0  # the simulator (render + truth) is the exact body
    assert np.median(model_off) > 0.5  # the robot's own model is off by a few px ...
    assert np.max(model_off) < 8.0  # ... but only a few


def test_without_model_error_the_robot_model_is_the_body():
    with World.open(_scene(None), BALTAZAR, seed=3) as world:
        js = world.joint_state()
        for tip in TIPS:
            q = world.chain_q(tip, js)
            assert np.allclose(world.chain(tip).pose(q), world.truth.chain(tip).pose(q))
        assert world.camera_intrinsics("left") == world.truth.camera_intrinsics("left")


def test_model_error_changes_chains_not_images_nor_true_chains():
    with World.open(_scene(None), BALTAZAR, seed=3) as exact, \
            World.open(_scene(ERROR), BALTAZAR, seed=3) as erred:
        for w in (exact, erred):
            w.experimenter.place("dot", [0.45, 0.0, 0.85])
        images_exact, images_erred = exact.render_eyes(), erred.render_eyes()
        for eye in ("left", "right"):
            assert np.array_equal(images_exact[eye], images_erred[eye])
            assert np.allclose(exact.truth.eye_pose(eye), erred.truth.eye_pose(eye))
            assert erred.truth.camera_intrinsics(eye) == exact.camera_intrinsics(eye)
            model, true = erred.camera_intrinsics(eye), erred.truth.camera_intrinsics(eye)
            assert 0 < abs(model.fx_px / true.fx_px - 1.0) <= 0.02
            assert np.all(np.abs(model.principal_point_px - true.principal_point_px) <= 1.0)
            assert np.array_equal(model.centre_px, true.centre_px)  # the fovea is exact
        js = erred.joint_state()
        for tip in TIPS:
            q = erred.chain_q(tip, js)
            true = erred.truth.chain(tip).pose(q)
            assert np.allclose(true, exact.chain(tip).pose(q))  # truth untouched
            offset_m = np.linalg.norm(erred.chain(tip).pose(q)[:3, 3] - true[:3, 3])
            assert 0.0005 < offset_m < 0.02, tip
        # the true chain is pybullet's body
        q = erred.chain_q("left_eye", js)
        assert np.allclose(erred.truth.chain("left_eye").pose(q), erred.truth.eye_pose("left"),
                           atol=1e-6)
        # world.reset does not redraw the body's error
        before = erred.chain("hand").pose(erred.chain_q("hand", js))
        erred.reset(11)
        assert np.allclose(erred.chain("hand").pose(erred.chain_q("hand", js)), before)


def _hand_offset(scene, seed):
    with World.open(scene, BALTAZAR, seed=seed) as w:
        js = w.joint_state()
        q = w.chain_q("hand", js)
        return w.chain("hand").position(q) - w.truth.chain("hand").position(q)


def test_model_error_is_seeded():
    a, b = _hand_offset(_scene(ERROR), 1), _hand_offset(_scene(ERROR), 1)
    assert np.array_equal(a, b)
    assert not np.allclose(a, _hand_offset(_scene(ERROR), 2))  # seed null: the run's seed
    fixed = ModelErrorConfig(joint_origin_m=0.002, seed=5)
    assert np.array_equal(_hand_offset(_scene(fixed), 1), _hand_offset(_scene(fixed), 2))


@pytest.mark.parametrize("override, message", [
    ("scene.model_error.joint_origin_m=-0.001", "below the minimum"),
    ("scene.model_error.joint_origin_rad=1.0", "above the maximum"),
    ("scene.model_error.camera_focal_frac=abc", "expected number"),
    ("scene.model_error.seed=1.5", "expected int"),
    ("scene.model_error.centre_px=1", "unknown key"),
    ("scene.model_error=3", "expected a mapping"),
])
def test_bad_model_error_is_one_line_exit_2(override, message, capsys):
    config = ROOT / "configs" / "pathway_realistic.yaml"
    with pytest.raises(InputError) as info:
        load_config(config, overrides=[override])
    assert "scene.model_error" in str(info.value) and message in str(info.value)
    assert main(["validate", str(config), "--set", override]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "scene.model_error" in err


def test_realistic_config_sets_noise_and_model_error():
    cfg = load_config(ROOT / "configs" / "pathway_realistic.yaml")
    base = load_config(ROOT / "configs" / "pathway.yaml")
    assert cfg.scene.encoder_noise_rad > 0 and cfg.scene.pixel_noise_std > 0
    me = cfg.scene.model_error
    assert me is not None and me.joint_origin_m > 0 and me.joint_origin_rad > 0
    assert me.camera_focal_frac > 0 and me.camera_centre_px > 0
    assert [s.label for s in cfg.stages] == [s.label for s in base.stages]
