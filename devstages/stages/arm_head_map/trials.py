"""Held-out trials of stage `arm_head_map`: the experimenter's set-up and the scoring.

Reach targets are NOT drawn on the babbling manifold: they are points drawn uniformly in a box
of space (the table-top zone the later stages reach into, and the air above it), kept when the
TRUE arm (ground-truth kinematics, any posture, not the synergy) can put the hand marker there
with the synergy's palm orientation and every joint clear of the table. That is the region
"the hand can reach", so the map is tested where it will be used, including the parts babbling
covered thinly. Ground truth is read only here, in `_setup_trial*` and `_score*` functions.

Image fraction: `reach_error_image_frac` is the reach error seen from the eyes, as a fraction of
the image: the angle the 3-D error subtends at the cyclopean eye (its component across the line
of sight) over the eyes' horizontal field of view. D5.2's "about 5 cm, 15 % of the image"
is that ratio for its camera and distance (5 cm at ~0.5 m is ~5.7 deg of a ~38 deg field of
view); here it is computed per target with our cameras and distances.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from devstages.learning.synergy import ArmSynergy


def _measure_true_chain(world, tip: str):
    return world.truth.chain(tip)


class _TrueArm:
    """Inverse kinematics on the TRUE chains (`marker`, and `palm` when the synergy holds the
    palm): the marker on a point, the palm held as the synergy holds it, the joints inside the
    synergy's limits; and how high the joint frames over the table stay."""

    def __init__(self, synergy: ArmSynergy, marker, palm, table) -> None:
        names = list(synergy.joint_names)
        self.pick = [names.index(j) for j in marker.joint_names]
        if palm is not None and tuple(palm.joint_names) != tuple(marker.joint_names):
            raise ValueError("arm_head_map: the palm and marker tips must share their joints")
        self.marker, self.palm, self.table, self.hold = marker, palm, table, synergy.hold
        self.lo = np.asarray(synergy.lower_rad, float)
        self.hi = np.asarray(synergy.upper_rad, float)
        # initial guesses: synergy postures on a coarse grid, the one whose marker is nearest
        grid = np.linspace(-1.0, 1.0, 4)
        self.guesses = synergy.posture(np.array(np.meshgrid(grid, grid, grid)).reshape(3, -1).T)
        self.guess_points = np.array([marker.position(q[self.pick]) for q in self.guesses])

    def marker_and_palm(self, q):
        frames = self.marker.joint_frames(q[self.pick])
        last = frames[-2]
        marker_pose = frames[-1]
        palm_rotation = (last @ self.palm.tip_offset)[:3, :3] if self.palm is not None else None
        return marker_pose[:3, 3], palm_rotation, frames

    def palm_errors(self, rotation):
        hold = self.hold
        if hold is None:
            return np.zeros(0)
        a = rotation @ np.asarray(hold.approach_axis)
        b = rotation @ np.asarray(hold.level_axis)
        return np.array([a[2] - math.sin(hold.approach_elevation_rad), b[2]])

    def clearance(self, frames):
        table = self.table
        if table is None:
            return np.inf
        over = [f[2, 3] - table.top_z_m for f in frames[:-1] if f[0, 3] > table.near_edge_x_m]
        return min(over) if over else np.inf

    def solve(self, point):
        """(marker position, palm rotation, joint frames) of the best of two solves started
        from the guesses whose markers lie nearest the point."""
        def residual(q):
            position, rotation, _ = self.marker_and_palm(q)
            return np.concatenate([10.0 * (position - point), self.palm_errors(rotation)])

        order = np.argsort(np.linalg.norm(self.guess_points - point, axis=1))[:2]
        best = None
        for start in self.guesses[order]:
            sol = least_squares(residual, np.clip(start, self.lo, self.hi),
                                bounds=(self.lo, self.hi), max_nfev=40)
            if best is None or sol.cost < best.cost:
                best = sol
            if best.cost < 1e-8:
                break
        return self.marker_and_palm(best.x)


def _setup_trial_reach_targets(world, synergy: ArmSynergy, params, rng: np.random.Generator,
                               n_targets: int, marker_tip: str = "hand_marker",
                               max_draws: int = 40) -> tuple[np.ndarray, dict]:
    """(n_targets, 3) marker targets in the test box that the true arm can reach; and counts.

    Draws up to `max_draws` x n_targets candidates, uniformly in the box; each is checked by
    inverse kinematics on the TRUE chains: marker on the point, palm held as the synergy holds
    it, joints inside their limits, every joint frame over the table at least
    `test_clearance_m` above its top."""
    marker = _measure_true_chain(world, marker_tip)
    palm = _measure_true_chain(world, params.palm_tip) if synergy.hold is not None else None
    arm = _TrueArm(synergy, marker, palm, world.table)
    box_lo, box_hi = np.array(params.test_region_lower_m), np.array(params.test_region_upper_m)
    kept, draws, ik_fail, low = [], 0, 0, 0
    while len(kept) < n_targets and draws < max_draws * n_targets:
        point = rng.uniform(box_lo, box_hi)
        draws += 1
        position, rotation, frames = arm.solve(point)
        if np.linalg.norm(position - point) > 0.003 or np.any(
                np.abs(arm.palm_errors(rotation)) > 0.02):
            ik_fail += 1
            continue
        if arm.clearance(frames) < params.test_clearance_m:
            low += 1
            continue
        kept.append(point)
    counts = {"drawn": draws, "unreachable": ik_fail, "too_low": low, "kept": len(kept)}
    return np.array(kept).reshape(-1, 3), counts


def _score_hand_marker_m(world) -> np.ndarray:
    """Where the hand marker really is (metric)."""
    return world.truth.hand_marker_position()


def _score_image_fraction(world, error_vectors_m: np.ndarray, targets_m: np.ndarray,
                          fov_x_rad: float) -> np.ndarray:
    """Each reach error across the line of sight from the true cyclopean eye, as an angle over
    the horizontal field of view (see the module docstring)."""
    truth = world.truth
    eye = 0.5 * (truth.eye_pose("left")[:3, 3] + truth.eye_pose("right")[:3, 3])
    out = []
    for err, target in zip(error_vectors_m, targets_m):
        sight = target - eye
        dist = float(np.linalg.norm(sight))
        across = err - (err @ sight) / dist ** 2 * sight
        out.append(math.atan2(float(np.linalg.norm(across)), dist) / fov_x_rad)
    return np.array(out)


def _score_look(world, marker_m: np.ndarray) -> tuple[float, bool]:
    """Mean pixel distance of the true marker from both true image centres (capped at the
    image diagonal, also when behind the camera); and whether it is inside both images."""
    truth = world.truth
    errs, inside = [], True
    for eye in ("left", "right"):
        intr = truth.camera_intrinsics(eye)
        diagonal = math.hypot(intr.width_px, intr.height_px)
        uv = truth.project(eye, marker_m, inside_only=False)
        centre = np.array([intr.width_px / 2.0, intr.height_px / 2.0])
        errs.append(diagonal if uv is None else min(float(np.linalg.norm(
            np.asarray(uv, float) - centre)), diagonal))
        inside = inside and truth.project(eye, marker_m) is not None
    return float(np.mean(errs)), bool(inside)


def horizontal_fov_rad(intrinsics) -> float:
    """Horizontal field of view of a pinhole camera from its intrinsics."""
    return 2.0 * math.atan(intrinsics.width_px / (2.0 * intrinsics.fx_px))
