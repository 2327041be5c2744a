"""Gaze control in closed loop on a hand-built head with a disc renderer (no simulator)."""

import numpy as np

from devstages.control.gaze import GazeController, GazeGains, HeadModel, solve_eyes
from devstages.kinematics import KinematicChain, homogeneous
from devstages.perception.blobs import find_blob
from devstages.perception.camera import Intrinsics, project

RED = (220, 30, 30)
CAMERA_IN_LINK = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _eye_chain(side: float) -> KinematicChain:
    """neck pan (z), neck tilt (y), eye tilt (y), eye pan (z); camera looks along link +x."""
    origins = np.stack([homogeneous(translation=[0, 0, 0.5]), homogeneous(translation=[0, 0, 0.1]),
                        homogeneous(translation=[0.06, side * 0.034, 0.05]), np.eye(4)])
    axes = np.array([[0, 0, 1], [0, 1, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    lo, hi = np.radians([-80, -50, -40, -40]), np.radians([80, 50, 40, 40])
    return KinematicChain(("pan", "tilt", "eye_tilt", "eye_pan"), origins, axes,
                          (False,) * 4, lo, hi, np.eye(4), homogeneous(CAMERA_IN_LINK))


def make_head(width=96, height=72, fov_deg=60.0) -> HeadModel:
    left, right = _eye_chain(1.0), _eye_chain(-1.0)

    def poses(qn, qe):
        return (left.pose(np.r_[qn, qe[0], qe[1]]), right.pose(np.r_[qn, qe[0], qe[2]]))

    intr = Intrinsics.from_vertical_fov(width, height, fov_deg)
    return HeadModel(poses, intr, intr, np.radians([-80, -50]), np.radians([80, 50]),
                     np.radians([-40, -40, -40]), np.radians([40, 40, 40]), np.zeros(2),
                     np.zeros(3), neck_max_velocity_rad_s=np.array([2.0, 2.0]))


def render(head, qn, qe, point, radius=0.015):
    images = []
    for pose in head.eye_poses(qn, qe):
        intr = head.intr_left
        img = np.full((intr.height_px, intr.width_px, 3), 90, np.uint8)
        uv, depth = project(point, pose, intr)
        if depth[0] > 0:
            r_px = intr.fx_px * radius / depth[0]
            v, u = np.mgrid[0:intr.height_px, 0:intr.width_px] + 0.5
            img[(u - uv[0, 0]) ** 2 + (v - uv[0, 1]) ** 2 <= r_px ** 2] = RED
        images.append(img)
    return images


def true_error_px(head, qn, qe, point):
    errs = []
    for pose in head.eye_poses(qn, qe):
        uv, _ = project(point, pose, head.intr_left)
        errs.append(np.linalg.norm(uv[0] - head.intr_left.centre_px))
    return float(np.mean(errs))


def run_loop(head, ctrl, qn, qe, target_fn, steps):
    errors, modes = [], []
    for k in range(steps):
        point = target_fn(k)
        imgs = render(head, qn, qe, point)
        blobs = [find_blob(img, RED) for img in imgs]
        cmd = ctrl.step(qn, qe, *(b.centroid_px if b else None for b in blobs))
        qn = np.clip(cmd.q_neck_rad, qn - 0.08, qn + 0.08)  # neck speed limit per period
        qe = cmd.q_eyes_rad
        errors.append(true_error_px(head, qn, qe, target_fn(k + 1)))
        modes.append(cmd.mode)
    return qn, qe, errors, modes


def test_solve_eyes_centres_a_near_point():
    head = make_head()
    point = np.array([0.3, 0.1, 0.55])
    qe = solve_eyes(head, point, np.zeros(2), np.zeros(3))
    assert true_error_px(head, np.zeros(2), qe, point) < 1e-3
    assert qe[1] < qe[2]  # converging: the left eye turns right (negative pan), the right eye left


def test_fixation_settles_under_one_pixel_and_the_neck_takes_over():
    head = make_head()
    ctrl = GazeController(head, 0.04, GazeGains(neck_gain=0.3))
    point = np.array([0.45, 0.12, 0.45])
    qn, qe, errors, _ = run_loop(head, ctrl, np.zeros(2), np.zeros(3), lambda k: point, 30)
    assert errors[-1] < 0.5 and max(errors[-10:]) < 1.0
    assert np.linalg.norm(qe[1:] - qe[1:].mean()) < 0.2  # eyes near centred in the head...
    assert abs(qn[0]) > 0.15  # ...because the neck turned towards the target
    fix = head.fixation(qn, qe)
    assert np.linalg.norm(fix.point_m - point) < 0.02


def test_smooth_pursuit_of_a_moving_target():
    head = make_head()
    ctrl = GazeController(head, 0.04)
    start, vel = np.array([0.5, -0.1, 0.5]), np.array([0.0, 0.1, 0.03])  # m/s
    target = lambda k: start + vel * 0.04 * k  # noqa: E731
    _, _, errors, _ = run_loop(head, ctrl, np.zeros(2), np.zeros(3), target, 60)
    assert np.mean(errors[20:]) < 1.5


def test_search_finds_a_target_outside_the_view():
    head = make_head()
    ctrl = GazeController(head, 0.04, GazeGains(search_hold_steps=3))
    point = np.array([0.35, 0.35, 0.3])  # 45 degrees to the left and low: not in view at rest
    assert find_blob(render(head, np.zeros(2), np.zeros(3), point)[0], RED) is None
    _, _, errors, modes = run_loop(head, ctrl, np.zeros(2), np.zeros(3), lambda k: point, 200)
    assert "search" in modes and modes[-1] == "track"
    assert errors[-1] < 1.0


def test_search_plan_covers_the_neck_range_and_eyes_look_aside():
    from devstages.control.gaze import eyes_looking, search_plan
    head = make_head()
    plan = search_plan(head)
    necks = np.array([n for n, _ in plan])
    assert np.allclose(necks[0], head.neck_rest_rad)
    assert necks[:, 0].min() <= head.neck_lower_rad[0] + 1e-9
    assert necks[:, 0].max() >= head.neck_upper_rad[0] - 1e-9
    right = eyes_looking(head, np.zeros(2), 0.4, 0.5)
    left = eyes_looking(head, np.zeros(2), -0.4, 0.5)
    assert right[1] < 0 and right[2] < 0 and left[1] > 0 and left[2] > 0  # pan about +z


def _erred_model(head, shift_px, focal_scale):
    """The same head believed with a principal point `shift_px` off and a scaled focal length."""
    import dataclasses

    i = head.intr_left
    wrong = Intrinsics(i.width_px, i.height_px, i.fx_px * focal_scale, i.fy_px * focal_scale,
                       i.cx_px + shift_px[0], i.cy_px + shift_px[1])
    return dataclasses.replace(head, intr_left=wrong, intr_right=wrong)


def test_an_erred_principal_point_still_fixates_the_image_centre():
    """Gaze aims each image's centre (the fovea), not the model's principal point, so the loop,
    closed on pixels, centres the target whatever the intrinsics error; the robot's belief of
    where it fixates (depth) carries the error instead."""
    head = make_head()
    model = _erred_model(head, (2.5, -2.0), 1.03)
    ctrl = GazeController(model, 0.04, GazeGains(neck_gain=0.3))
    point = np.array([0.45, 0.12, 0.45])
    qn, qe = np.zeros(2), np.zeros(3)
    for _ in range(30):
        blobs = [find_blob(img, RED) for img in render(head, qn, qe, point)]
        cmd = ctrl.step(qn, qe, *(b.centroid_px if b else None for b in blobs))
        qn, qe = np.clip(cmd.q_neck_rad, qn - 0.08, qn + 0.08), cmd.q_eyes_rad
    assert true_error_px(head, qn, qe, point) < 0.5  # the true images are centred
    believed = model.fixation(qn, qe).point_m
    assert np.linalg.norm(head.fixation(qn, qe).point_m - point) < 0.01
    assert np.linalg.norm(believed - point) > 0.01  # the belief is off by the model error
