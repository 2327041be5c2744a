"""A point projected with the reported intrinsics and head kinematics lands on the pixel where
the renderer draws it (within a pixel, and without a systematic shift)."""

from pathlib import Path

import numpy as np
import pytest

from devstages.perception.camera import project
from devstages.sim.scene_config import ImageConfig, ObjectConfig, SceneConfig
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


def _red_centroid(image):
    a = image.astype(int)
    mask = (a[:, :, 0] > 100) & (a[:, :, 1] < 80) & (a[:, :, 2] < 80)
    rows, cols = np.nonzero(mask)
    if len(rows) < 4:
        return None
    return np.array([cols.mean() + 0.5, rows.mean() + 0.5])


@pytest.mark.parametrize("size", [(64, 48), (128, 96)])
def test_rendered_point_matches_projection(size):
    scene = SceneConfig(table=False, image=ImageConfig(width_px=size[0], height_px=size[1]),
                        objects=(ObjectConfig(name="dot", shape="sphere", colour="red",
                                              size_m=0.03, on_table=False, kinematic=True),))
    rng = np.random.default_rng(3)
    with World.open(scene, BALTAZAR, seed=0) as world:
        errors, offsets = [], []
        for trial in range(20):
            world.set_joints("head", [rng.uniform(-0.4, 0.4), rng.uniform(-0.3, 0.6)])
            world.set_joints("eyes", [rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.1),
                                      rng.uniform(-0.1, 0.3)])
            poses = world.eye_poses()  # head kinematics from the read joints
            left = poses["left"]
            point = left[:3, 3] + left[:3, :3] @ [rng.uniform(-0.08, 0.08),
                                                  rng.uniform(-0.05, 0.05), rng.uniform(0.3, 0.6)]
            world.experimenter.place("dot", point)
            images = world.render_eyes()
            for eye in ("left", "right"):
                uv, depth = project(point, poses[eye], world.camera_intrinsics(eye))
                seen = _red_centroid(images[eye])
                truth_uv = world.truth.project(eye, point)
                if seen is None or truth_uv is None:
                    continue
                assert np.allclose(truth_uv, uv[0], atol=1e-3)  # noiseless: same kinematics
                errors.append(np.linalg.norm(seen - uv[0]))
                offsets.append(seen - uv[0])
        assert len(errors) >= 30
        assert max(errors) < 1.0, errors
        # a half-pixel convention slip would pass the bound above (the vergence gate's size) but
        # not this one: the mean signed offset, u and v apart (measured ~0.01-0.04 px; its
        # standard error over 40 detections is ~0.02 px)
        bias = np.mean(offsets, axis=0)
        assert np.all(np.abs(bias) < 0.1), bias


def test_intrinsics_follow_the_yaml_and_overrides():
    with World.open(SceneConfig(objects=()), BALTAZAR, seed=0) as world:
        intr = world.camera_intrinsics("left")
        assert (intr.width_px, intr.height_px) == (128, 96)
        assert intr.fov_y_rad == pytest.approx(np.radians(55.0))
        assert world.render_eyes()["right"].shape == (96, 128, 3)
    scene = SceneConfig(objects=(), image=ImageConfig(width_px=80, height_px=60, fov_y_deg=40))
    with World.open(scene, BALTAZAR, seed=0) as world:
        intr = world.camera_intrinsics("right")
        assert (intr.width_px, intr.height_px, intr.cx_px) == (80, 60, 40.0)
        assert intr.fy_px == pytest.approx(30.0 / np.tan(np.radians(20.0)))
