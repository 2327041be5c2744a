"""Gaze control: eyes (version, vergence, tilt) centre a target in both images, the neck follows.

The target's 3-D point is triangulated from the two blob centroids through the head's own
kinematics (`HeadModel`), so one control step solves for the eye angles that put that point on
both optical axes (fast, saccade-like), while the neck moves a fraction `neck_gain` of the way
towards pointing the head at it (slow). The eyes are solved against where the neck will be after
this step, so the neck's motion does not pull the target off the foveas. A constant-velocity
tracker supplies the target's velocity for smooth pursuit and coasts through short losses; when
the target is lost for longer the head runs a search spiral.

Angles here are errors of the point's direction in each camera, atan2(x, z) and atan2(y, z): for
small errors they are pixel errors divided by the focal length, and they stay defined far off axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from devstages.perception.camera import Intrinsics, pixel_ray
from devstages.perception.stereo import (RayPoint, closest_point_of_rays, point_on_ray_near,
                                         triangulate)
from devstages.perception.tracker import PointTracker

PosesFn = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass
class HeadModel:
    """What gaze control knows of the head: eye poses as a function of (neck, eyes) joints."""

    eye_poses: PosesFn  # (q_neck_rad, q_eyes_rad) -> (world<-left camera, world<-right camera)
    intr_left: Intrinsics
    intr_right: Intrinsics
    neck_lower_rad: np.ndarray
    neck_upper_rad: np.ndarray
    eyes_lower_rad: np.ndarray
    eyes_upper_rad: np.ndarray
    neck_rest_rad: np.ndarray
    eyes_rest_rad: np.ndarray
    neck_max_velocity_rad_s: np.ndarray | None = None

    @property
    def n_neck(self) -> int:
        return len(self.neck_rest_rad)

    @property
    def n_eyes(self) -> int:
        return len(self.eyes_rest_rad)

    def direction_errors_rad(self, point_m, q_neck, q_eyes) -> np.ndarray:
        """(4,) [left x, left y, right x, right y] angle of the point off each eye's fovea ray
        (the ray through the image centre; the optical axis when the intrinsics are exact).

        Aiming at the image centre rather than the model's principal point keeps the loop's
        fixed point where the blob sits at the fovea, whatever the intrinsics error."""
        out = np.empty(4)
        for k, (pose, intr) in enumerate(zip(self.eye_poses(q_neck, q_eyes),
                                             (self.intr_left, self.intr_right))):
            pc = pose[:3, :3].T @ (np.asarray(point_m, float) - pose[:3, 3])
            fovea_x, fovea_y = _fovea_angles_rad(intr)
            out[2 * k] = math.atan2(pc[0], pc[2]) - fovea_x
            out[2 * k + 1] = math.atan2(pc[1], pc[2]) - fovea_y
        return out

    def eye_eccentricity_rad(self, point_m, q_neck) -> float:
        """How far the eyes must turn from rest to fixate `point_m` with the neck at `q_neck`
        (the cyclopean angle): small when the neck has re-centred the eyes."""
        e = self.direction_errors_rad(point_m, q_neck, self.eyes_rest_rad)
        return float(np.hypot(0.5 * (e[0] + e[2]), 0.5 * (e[1] + e[3])))

    def fixation(self, q_neck, q_eyes) -> RayPoint:
        """Where the robot believes its eyes fixate: nearest point of the two fovea rays."""
        left, right = self.eye_poses(q_neck, q_eyes)
        o1, d1 = pixel_ray(self.intr_left.centre_px, left, self.intr_left)
        o2, d2 = pixel_ray(self.intr_right.centre_px, right, self.intr_right)
        return closest_point_of_rays(o1, d1, o2, d2)

    def triangulate(self, uv_left, uv_right, q_neck, q_eyes) -> RayPoint:
        left, right = self.eye_poses(q_neck, q_eyes)
        return triangulate(uv_left, uv_right, left, right, self.intr_left, self.intr_right)

    def ray(self, eye: str, uv, q_neck, q_eyes):
        left, right = self.eye_poses(q_neck, q_eyes)
        pose, intr = (left, self.intr_left) if eye == "left" else (right, self.intr_right)
        return pixel_ray(uv, pose, intr)


def fixation_error_px(uv_left, uv_right, intr_left: Intrinsics, intr_right: Intrinsics) -> float:
    """How far the eyes are from fixating what they see at `uv_left`, `uv_right`, in the image
    errors the eyes can null: each eye's horizontal error (version, vergence) and the two eyes'
    mean vertical error (one tilt for both eyes). The eyes' vertical disparity is not in it: with
    a shared tilt no eye movement changes it, and a head whose eye cameras sit slightly askew
    (any real one, and pathway_realistic's) sees a point 1-3 px higher in one eye than in the
    other wherever it looks."""
    du_left, dv_left = np.asarray(uv_left, float) - intr_left.centre_px
    du_right, dv_right = np.asarray(uv_right, float) - intr_right.centre_px
    return float(max(abs(du_left), abs(du_right), abs(0.5 * (dv_left + dv_right))))


def _fovea_angles_rad(intr: Intrinsics) -> tuple[float, float]:
    """Horizontal and vertical angle of the image centre's ray off the model's optical axis."""
    return (math.atan((intr.width_px / 2.0 - intr.cx_px) / intr.fx_px),
            math.atan((intr.height_px / 2.0 - intr.cy_px) / intr.fy_px))


def _dls_step(jac: np.ndarray, err: np.ndarray, damping: float) -> np.ndarray:
    """Damped least squares: dq minimising |J dq + err|^2 + damping |dq|^2."""
    n = jac.shape[1]
    return -np.linalg.solve(jac.T @ jac + damping * np.eye(n), jac.T @ err)


def _zero_error(error_of, q_start, lower, upper, *, iterations: int, damping: float,
                fd_rad: float) -> np.ndarray:
    """Gauss-Newton with a finite-difference Jacobian and damping, kept inside [lower, upper]."""
    q = np.clip(np.asarray(q_start, float), lower, upper)
    for _ in range(iterations):
        err = error_of(q)
        if np.max(np.abs(err)) < 1e-7:
            break
        jac = np.empty((err.size, q.size))
        for j in range(q.size):
            dq = q.copy()
            dq[j] += fd_rad
            jac[:, j] = (error_of(dq) - err) / fd_rad
        q = np.clip(q + _dls_step(jac, err, damping), lower, upper)
    return q


def solve_eyes(head: HeadModel, point_m, q_neck, q_eyes_start, *, iterations: int = 4,
               damping: float = 1e-6, fd_rad: float = 1e-5) -> np.ndarray:
    """Eye angles that put `point_m` on both optical axes with the neck at `q_neck` (clipped)."""
    return _zero_error(lambda q: head.direction_errors_rad(point_m, q_neck, q), q_eyes_start,
                       head.eyes_lower_rad, head.eyes_upper_rad, iterations=iterations,
                       damping=damping, fd_rad=fd_rad)


def solve_neck(head: HeadModel, point_m, q_neck_start, *, iterations: int = 4,
               damping: float = 1e-6, fd_rad: float = 1e-5) -> np.ndarray:
    """Neck angles that point the head (eyes at rest) at `point_m`: the cyclopean error, mean of
    the two eyes, is zeroed, so the eyes end up near their rest posture."""
    eyes = head.eyes_rest_rad

    def cyclopean(qn):
        e = head.direction_errors_rad(point_m, qn, eyes)
        return 0.5 * (e[0:2] + e[2:4])

    return _zero_error(cyclopean, q_neck_start, head.neck_lower_rad, head.neck_upper_rad,
                       iterations=iterations, damping=damping, fd_rad=fd_rad)


def _grid_axis(rest: float, lo: float, hi: float, spacing: float) -> np.ndarray:
    """Values from `rest` outwards every `spacing`, plus each limit side not yet covered."""
    below = list(np.arange(rest, lo - 1e-9, -spacing))
    above = list(np.arange(rest + spacing, hi + 1e-9, spacing))
    if rest - below[-1] >= 0 and below[-1] - lo > 0.5 * spacing:
        below.append(lo)
    if (above[-1] if above else rest) < hi - 0.5 * spacing:
        above.append(hi)
    return np.array(sorted(below + above))


def search_plan(head: HeadModel, start_rad=None, *, overlap: float = 0.8,
                eye_offset_rad: float = 0.6) -> list[tuple[np.ndarray, float]]:
    """Where to look while searching: (neck posture, horizontal eye offset in rad) pairs.

    At each neck posture the eyes, which are fast, also look `eye_offset_rad` to either side,
    so the slow neck needs few postures: its grid spacing is the image's angular width (times
    `overlap`) plus both eye offsets. Neck postures are visited nearest-first from rest, the eye
    offsets in a snake order, so consecutive looks are close. The tour starts at the posture
    nearest `start_rad` (default: rest), so a search begins where the head already is.
    """
    rest = head.neck_rest_rad
    fov_y = head.intr_left.fov_y_rad
    fov_x = 2.0 * math.atan(head.intr_left.width_px / 2.0 / head.intr_left.fx_px)
    spacing = (overlap * fov_x + 2.0 * eye_offset_rad, overlap * fov_y)  # pan, tilt
    k = min(2, head.n_neck)
    axes = [_grid_axis(rest[j], head.neck_lower_rad[j], head.neck_upper_rad[j], spacing[j])
            for j in range(k)]
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(k, -1).T
    points = np.tile(rest, (len(grid), 1))
    points[:, :k] = grid
    order = []
    current = rest.copy() if start_rad is None else np.asarray(start_rad, float).copy()
    remaining = list(range(len(points)))
    while remaining:
        nearest = min(remaining, key=lambda i: float(np.sum((points[i] - current) ** 2)))
        order.append(nearest)
        remaining.remove(nearest)
        current = points[nearest]
    plan = []
    for n, i in enumerate(order):
        offsets = (0.0, -eye_offset_rad, eye_offset_rad)
        for off in (offsets if n % 2 == 0 else offsets[::-1]):
            plan.append((points[i].copy(), off))
    return plan


def eyes_looking(head: HeadModel, q_neck, offset_rad: float, depth_m: float) -> np.ndarray:
    """Eye angles that fixate a point `depth_m` away, `offset_rad` right of the head's forward
    direction (the eyes' rest posture defines forward)."""
    left, right = head.eye_poses(q_neck, head.eyes_rest_rad)
    origin = 0.5 * (left[:3, 3] + right[:3, 3])
    forward = left[:3, 2] + right[:3, 2]
    forward /= np.linalg.norm(forward)
    rightward = left[:3, 0] + right[:3, 0]
    rightward -= forward * float(rightward @ forward)
    rightward /= np.linalg.norm(rightward)
    direction = math.cos(offset_rad) * forward + math.sin(offset_rad) * rightward
    return solve_eyes(head, origin + depth_m * direction, q_neck, head.eyes_rest_rad)


@dataclass(frozen=True)
class GazeGains:
    neck_gain: float = 0.2  # fraction of the neck's remaining pointing error removed per step
    lead_s: float | None = None  # pursuit feedforward (None: one control period)
    coast_steps: int = 4  # steps to trust the tracker's prediction after losing the target
    search_hold_steps: int = 1  # control steps spent looking at each search posture
    default_depth_m: float = 0.5  # depth assumed for a target seen first by one eye only
    iterations: int = 4


@dataclass
class GazeCommand:
    q_neck_rad: np.ndarray
    q_eyes_rad: np.ndarray
    mode: str  # "track" (both eyes see it), "mono" (one eye), "coast", "search"
    target_m: np.ndarray | None = None


@dataclass
class GazeController:
    """One `step` per control period: centroids in, joint targets out."""

    head: HeadModel
    control_period_s: float
    gains: GazeGains = field(default_factory=GazeGains)

    def __post_init__(self) -> None:
        self.tracker = PointTracker(self.control_period_s)
        self._search = search_plan(self.head)
        self._searching = False
        self.reset()

    def reset(self) -> None:
        self.tracker.reset()
        self._search_index = 0
        self._search_hold = 0
        self._searching = False
        self._last_point: np.ndarray | None = None

    def measure(self, q_neck, q_eyes, uv_left, uv_right) -> tuple[np.ndarray | None, str]:
        """The target's 3-D point from the centroids it is seen at (None if in neither image)."""
        if uv_left is not None and uv_right is not None:
            rp = self.head.triangulate(uv_left, uv_right, q_neck, q_eyes)
            return rp.point_m, "track"
        for eye, uv in (("left", uv_left), ("right", uv_right)):
            if uv is not None:
                origin, direction = self.head.ray(eye, uv, q_neck, q_eyes)
                guess = self._last_point if self._last_point is not None else (
                    origin + self.gains.default_depth_m * direction)
                return point_on_ray_near(origin, direction, guess), "mono"
        return None, "lost"

    def step(self, q_neck, q_eyes, uv_left, uv_right) -> GazeCommand:
        q_neck = np.asarray(q_neck, float)
        q_eyes = np.asarray(q_eyes, float)
        point, mode = self.measure(q_neck, q_eyes, uv_left, uv_right)
        self.tracker.step(point)
        lead = self.control_period_s if self.gains.lead_s is None else self.gains.lead_s
        if point is not None:
            self._last_point = point
            self._searching = False
            aim = point + lead * self.tracker.velocity_m_s if mode == "track" else point
        elif self.tracker.active and self.tracker.misses <= self.gains.coast_steps:
            mode = "coast"
            aim = self.tracker.predict_m(lead)
        else:
            return self._search_step(q_neck, q_eyes)
        neck_goal = solve_neck(self.head, aim, q_neck, iterations=self.gains.iterations)
        neck_cmd = q_neck + self.gains.neck_gain * (neck_goal - q_neck)
        neck_next = self._reachable(q_neck, neck_cmd)
        eyes_cmd = solve_eyes(self.head, aim, neck_next, q_eyes, iterations=self.gains.iterations)
        return GazeCommand(neck_cmd, eyes_cmd, mode, aim)

    def _reachable(self, q_neck, neck_cmd) -> np.ndarray:
        vmax = self.head.neck_max_velocity_rad_s
        if vmax is None:
            return neck_cmd
        limit = np.asarray(vmax, float) * self.control_period_s
        return q_neck + np.clip(neck_cmd - q_neck, -limit, limit)

    def _search_step(self, q_neck: np.ndarray, q_eyes: np.ndarray) -> GazeCommand:
        self.tracker.reset()
        if not self._searching:  # a new search starts its tour at rest: the table is below
            self._searching = True
            self._search_index = 0
            self._search_hold = 0
        neck, offset = self._search[self._search_index % len(self._search)]
        eyes = eyes_looking(self.head, neck, offset, self.gains.default_depth_m)
        arrived = max(np.max(np.abs(q_neck - neck)), np.max(np.abs(q_eyes - eyes))) < 0.02
        if arrived:  # count the hold only once the look is reached
            self._search_hold += 1
        if self._search_hold >= self.gains.search_hold_steps:
            self._search_hold = 0
            self._search_index += 1
        return GazeCommand(neck.copy(), eyes, "search", None)
