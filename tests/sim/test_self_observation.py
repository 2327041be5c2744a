"""The hand marker can be foveated by both eyes over much of the arm's workspace in front of the
robot, and is then actually visible (not hidden behind the hand) in most postures."""

from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from devstages.perception.camera import project
from devstages.sim.scene_config import ImageConfig, SceneConfig
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"


def test_marker_foveated_and_visible_over_the_front_workspace():
    scene = SceneConfig(objects=(), image=ImageConfig(width_px=64, height_px=48))
    with World.open(scene, BALTAZAR, seed=0) as world:
        marker = world.chain("hand_marker")
        left, right = world.chain("left_eye"), world.chain("right_eye")
        assert left.joint_names == ("neck_pan", "neck_tilt", "eye_tilt", "left_eye_pan")
        intr = world.camera_intrinsics("left")
        lo = np.r_[world.groups["head"].lower_rad, world.groups["eyes"].lower_rad]
        hi = np.r_[world.groups["head"].upper_rad, world.groups["eyes"].upper_rad]
        arm = world.groups["arm"]
        rng = np.random.default_rng(0)
        tried = foveated = visible = 0
        while tried < 30:
            q = rng.uniform(arm.lower_rad, arm.upper_rad)
            p = marker.position(q)
            if not (p[0] > 0.12 and p[2] > world.table.top_z_m + 0.02):
                continue  # only postures with the marker above the table in front
            tried += 1

            def off_centre(h):
                ul = project(p, left.pose(h[[0, 1, 2, 3]]), intr)[0][0]
                ur = project(p, right.pose(h[[0, 1, 2, 4]]), intr)[0][0]
                return np.nan_to_num(np.r_[ul, ur] - np.r_[intr.centre_px, intr.centre_px],
                                     nan=1e3)

            h0 = np.clip([np.arctan2(p[1], p[0]), 0.6, 0.0, -0.05, 0.05], lo, hi)
            fit = least_squares(off_centre, h0, bounds=(lo, hi))
            if np.abs(fit.fun).max() > 0.5:
                continue
            foveated += 1
            world.set_joints("arm", q)
            world.set_joints("head", fit.x[:2])
            world.set_joints("eyes", fit.x[2:])
            images = world.render_eyes()
            seen = True
            for image in images.values():
                a = image.astype(int)
                magenta = (a[:, :, 0] > 150) & (a[:, :, 1] < 90) & (a[:, :, 2] > 150)
                seen &= magenta[20:28, 28:36].sum() > 3
            visible += seen
        assert foveated / tried > 0.8, (foveated, tried)
        assert visible / tried > 0.6, (visible, tried)
