"""The bidirectional arm-head map (D5.2 section 4.1), learned from self-observation.

Representations (why these):
- Head side: the head is redundant (neck and eyes share pan and tilt), so a head posture is
  reduced to its three fixation coordinates (azimuth, elevation, vergence) of the fixated point
  seen from a torso-fixed cyclopean origin with the eye baseline: every neck/eye split that
  fixates the same point has the same coordinates. `FixationFrame` converts both ways.
- Arm side: the 6-dof arm is redundant for a 3-D hand position. Babbling moves it on a 3-D
  synergy manifold q(z), z in [-1, 1]^3 (`devstages.learning.synergy`), so each fixation point
  corresponds to one posture and head -> arm is a function.
- Regression: locally weighted affine regression over the k nearest stored samples, in both
  directions (h -> z and z -> h). Adding samples is appending rows, so the map improves as
  samples arrive and a retry continues from all samples so far; one robustness reweighting
  per local fit keeps a wrongly fixated sample from bending the map (`local_regression`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from devstages.learning.local_regression import LocalLinearRegressor
from devstages.learning.synergy import ArmSynergy, PalmHold

__all__ = ["ArmHeadMap", "ArmSynergy", "FixationFrame", "LocalLinearRegressor", "PalmHold",
           "goal_babble", "motor_babble"]


@dataclass(frozen=True)
class FixationFrame:
    """Fixation coordinates (azimuth, elevation, vergence) of a point seen from `origin_m`."""

    origin_m: tuple[float, float, float]
    baseline_m: float

    def coords(self, point_m) -> np.ndarray:
        p = np.atleast_2d(np.asarray(point_m, float)) - np.asarray(self.origin_m)
        horizontal = np.hypot(p[:, 0], p[:, 1])
        dist = np.linalg.norm(p, axis=1)
        out = np.stack([np.arctan2(p[:, 1], p[:, 0]), np.arctan2(p[:, 2], horizontal),
                        2.0 * np.arctan(self.baseline_m / (2.0 * np.maximum(dist, 1e-6)))],
                       axis=1)
        return out[0] if np.ndim(point_m) == 1 else out

    def point(self, coords) -> np.ndarray:
        c = np.atleast_2d(np.asarray(coords, float))
        az, el, verg = c[:, 0], c[:, 1], c[:, 2]
        dist = self.baseline_m / (2.0 * np.tan(np.maximum(verg, 1e-6) / 2.0))
        d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)
        out = np.asarray(self.origin_m) + dist[:, None] * d
        return out[0] if np.ndim(coords) == 1 else out


class ArmHeadMap:
    """Head fixation coordinates <-> arm posture, learned from (head, arm) babbling pairs.

    Head side: fixation coordinates of the hand marker (`FixationFrame`). Arm side: the
    synergy's latent z (`ArmSynergy`), so every prediction is a posture on the manifold.
    Other stages use: `arm_for_head` / `arm_for_point` (reach the marker to a fixated point),
    `arm_for_palm_point` (reach the palm, with the marker-to-palm offset from the robot's own
    chains), `head_for_arm` / `point_for_arm` (where to look for the hand), and
    `coverage_margin` (is a fixated point inside what babbling has seen).
    """

    kind = "arm_head_map"

    def __init__(self, synergy: ArmSynergy, frame: FixationFrame, *, k: int = 12,
                 ridge: float = 1e-3, robust: bool = True) -> None:
        self.synergy = synergy
        self.frame = frame
        self.k, self.ridge, self.robust = k, ridge, robust
        self.head_to_arm = LocalLinearRegressor(3, 3, k=k, ridge=ridge, robust=robust)
        self.arm_to_head = LocalLinearRegressor(3, 3, k=k, ridge=ridge, robust=robust)
        self._hull: np.ndarray | None = None  # facet equations (n, 4) of the coverage hull

    @property
    def samples(self) -> int:
        return len(self.head_to_arm)

    @property
    def head_coords(self) -> np.ndarray:
        return self.head_to_arm.x.copy()

    @property
    def arm_latents(self) -> np.ndarray:
        return self.head_to_arm.y.copy()

    def add(self, head_coords, arm_q, latents=None) -> None:
        """Record babbling pairs: fixation coordinates (n, 3) and the arm postures (n, n_arm).
        `latents` (n, 3): the synergy coordinates that were commanded, when known (exact even
        where a joint limit clipped the posture)."""
        z = (self.synergy.latent(np.atleast_2d(arm_q)) if latents is None
             else np.atleast_2d(np.asarray(latents, float)))
        h = np.atleast_2d(np.asarray(head_coords, float))
        self.head_to_arm.add(h, z)
        self.arm_to_head.add(z, h)
        self._hull = None

    # ---- the two directions -------------------------------------------------------------------
    def arm_for_head(self, head_coords) -> np.ndarray:
        """Arm posture that brings the hand (marker) to the fixated point."""
        return self.synergy.posture(self.head_to_arm.predict(head_coords))

    def head_for_arm(self, arm_q) -> np.ndarray:
        """Fixation coordinates that put the hand (marker) at both foveas."""
        return self.arm_to_head.predict(self.synergy.latent(arm_q))

    def arm_for_point(self, point_m) -> np.ndarray:
        return self.arm_for_head(self.frame.coords(point_m))

    def point_for_arm(self, arm_q) -> np.ndarray:
        return self.frame.point(self.head_for_arm(arm_q))

    def arm_for_palm_point(self, palm_point_m, marker_chain, palm_chain, *,
                           iterations: int = 3) -> tuple[np.ndarray, np.ndarray]:
        """(posture, marker point) that put the PALM (the chain tip `palm_chain`) at a point.

        The map knows where the marker goes; the palm is offset from it by the hand's own
        geometry, which the robot knows from its kinematic model (`world.chain("hand")` and
        `world.chain("hand_marker")`). The offset depends on the posture, so it is re-read
        at the predicted posture a few times (converges in 2-3: the palm's orientation is held
        by the synergy). Both chains' joints must be arm joints (in any order)."""
        target = np.asarray(palm_point_m, float).reshape(3)
        pick_marker = self._chain_picks(marker_chain)
        pick_palm = self._chain_picks(palm_chain)
        marker_point = target.copy()
        q = self.arm_for_point(marker_point)
        for _ in range(iterations):
            if not np.all(np.isfinite(q)):
                break
            offset = marker_chain.position(q[pick_marker]) - palm_chain.position(q[pick_palm])
            marker_point = target + offset
            q = self.arm_for_point(marker_point)
        return q, marker_point

    def _chain_picks(self, chain) -> list[int]:
        names = list(self.synergy.joint_names)
        missing = [j for j in chain.joint_names if j not in names]
        if missing:
            raise ValueError(f"chain joints {missing} are not arm joints {names}")
        return [names.index(j) for j in chain.joint_names]

    # ---- coverage ------------------------------------------------------------------------------
    def coverage_margin(self, head_coords):
        """Signed distance (m) of fixated points from the boundary of the babbled region: > 0
        inside, < 0 outside. Float for one (3,) input, (n,) array for (n, 3).

        The region is the convex hull of the babbled hand positions (the robot's own fixation
        frame, so objects fixated by the same head are compared in the same frame), after
        dropping isolated samples (a wrong fixation must not grow the region). Inside, the
        value is the distance to the nearest hull face; outside, the largest face violation (a
        lower bound of the distance)."""
        h = np.asarray(head_coords, float)
        points = self.frame.point(np.atleast_2d(h))
        hull = self._coverage_hull()
        if hull is None:
            out = np.full(len(points), -np.inf)
        else:
            out = -np.max(points @ hull[:, :3].T + hull[:, 3], axis=1)
        return float(out[0]) if h.ndim == 1 else out

    def palm_coverage_margin(self, palm_point_m, marker_chain, palm_chain) -> float:
        """`coverage_margin` of the marker point that reaching a palm point needs."""
        _, marker_point = self.arm_for_palm_point(palm_point_m, marker_chain, palm_chain)
        return self.coverage_margin(self.frame.coords(marker_point))

    def _coverage_hull(self) -> np.ndarray | None:
        if self._hull is not None:
            return self._hull
        points = self.frame.point(self.head_to_arm.x)
        if len(points) < 8:
            return None
        tree = cKDTree(points)
        dist, _ = tree.query(points, k=4)
        spacing = dist[:, -1]
        keep = spacing <= 4.0 * np.median(spacing)
        try:
            self._hull = ConvexHull(points[keep]).equations
        except (QhullError, ValueError):
            return None
        return self._hull

    # ---- persistence ---------------------------------------------------------------------------
    def save(self, path: Path) -> Path:
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        meta = {"kind": self.kind, "k": self.k, "ridge": self.ridge, "robust": self.robust,
                "joint_names": list(self.synergy.joint_names),
                "origin_m": list(self.frame.origin_m), "baseline_m": self.frame.baseline_m}
        np.savez(path, meta=json.dumps(meta), head_coords=self.head_to_arm.x,
                 arm_latents=self.head_to_arm.y, **self.synergy.to_arrays())
        return path

    @classmethod
    def load(cls, path: Path) -> "ArmHeadMap":
        with np.load(Path(path), allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            synergy = ArmSynergy.from_arrays(meta["joint_names"], data)
            frame = FixationFrame(tuple(meta["origin_m"]), float(meta["baseline_m"]))
            out = cls(synergy, frame, k=int(meta["k"]), ridge=float(meta["ridge"]),
                      robust=bool(meta.get("robust", True)))
            h, z = data["head_coords"], data["arm_latents"]
        out.head_to_arm.add(h, z)
        out.arm_to_head.add(z, h)
        return out


def motor_babble(rng: np.random.Generator) -> np.ndarray:
    """Random motor babbling: a uniform synergy coordinate."""
    return rng.uniform(-1.0, 1.0, size=3)


def goal_babble(arm_head_map: ArmHeadMap, rng: np.random.Generator, *,
                exploration: float = 0.15, goal_margin: float = 0.1,
                bootstrap: int = 20) -> np.ndarray:
    """Goal babbling (Rolf et al.): pick a fixation goal in (a slightly grown box around) the
    head coordinates reached so far, ask the current inverse map for it, explore around it."""
    if arm_head_map.samples < bootstrap:
        return motor_babble(rng)
    h = arm_head_map.head_coords
    lo, hi = h.min(axis=0), h.max(axis=0)
    grow = goal_margin * (hi - lo)
    goal = rng.uniform(lo - grow, hi + grow)
    z = arm_head_map.head_to_arm.predict(goal)
    return np.clip(z + rng.normal(0.0, exploration, size=3), -1.0, 1.0)

