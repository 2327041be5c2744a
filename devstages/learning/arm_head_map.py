"""The bidirectional arm-head map (seed section 4.1), learned from self-observation.

Representations (why these):
- Head side: the head is redundant (neck and eyes share pan and tilt), so a head posture is
  reduced to its three fixation coordinates (azimuth, elevation, vergence) of the fixated point
  seen from a torso-fixed cyclopean origin with the eye baseline: every neck/eye split that
  fixates the same point has the same coordinates. `FixationFrame` converts both ways.
- Arm side: the 6-dof arm is redundant for a 3-D hand position. Babbling moves it on a 3-D
  synergy manifold q = clip(centre + A z), z in [-1, 1]^3 (`ArmSynergy`), so each fixation
  point corresponds to one posture and head -> arm is a function.
- Regression: locally weighted affine regression over the k nearest stored samples, in both
  directions (h -> z and z -> h). Adding samples is appending rows, so the map improves as
  samples arrive and a retry continues from all samples so far.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree


class LocalLinearRegressor:
    """y(x) from a tricube-weighted affine fit to the k nearest samples (inputs standardised)."""

    def __init__(self, dim_in: int, dim_out: int, *, k: int = 12, ridge: float = 1e-3) -> None:
        self.dim_in, self.dim_out = dim_in, dim_out
        self.k = k
        self.ridge = ridge
        self.x = np.empty((0, dim_in))
        self.y = np.empty((0, dim_out))
        self._tree: cKDTree | None = None
        self._scale: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.x)

    def add(self, x, y) -> None:
        x = np.atleast_2d(np.asarray(x, float)).reshape(-1, self.dim_in)
        y = np.atleast_2d(np.asarray(y, float)).reshape(-1, self.dim_out)
        keep = np.all(np.isfinite(x), axis=1) & np.all(np.isfinite(y), axis=1)
        self.x = np.vstack([self.x, x[keep]])
        self.y = np.vstack([self.y, y[keep]])
        self._tree = None

    def _fit_index(self) -> None:
        scale = self.x.std(axis=0) if len(self.x) > 1 else np.ones(self.dim_in)
        self._scale = np.where(scale > 1e-12, scale, 1.0)
        self._tree = cKDTree(self.x / self._scale)

    def predict(self, x) -> np.ndarray:
        """(dim_out,) for one input, (n, dim_out) for (n, dim_in) inputs; NaN without samples."""
        x = np.asarray(x, float)
        single = x.ndim == 1
        xs = np.atleast_2d(x)
        if len(self.x) == 0:
            out = np.full((len(xs), self.dim_out), np.nan)
            return out[0] if single else out
        if self._tree is None:
            self._fit_index()
        k = min(self.k + 1, len(self.x))
        dist, idx = self._tree.query(xs / self._scale, k=k)
        dist, idx = np.atleast_2d(dist).reshape(len(xs), k), np.atleast_2d(idx).reshape(len(xs), k)
        out = np.empty((len(xs), self.dim_out))
        for i in range(len(xs)):
            out[i] = self._local_fit(xs[i], dist[i], idx[i])
        return out[0] if single else out

    def _local_fit(self, x, dist, idx) -> np.ndarray:
        radius = max(float(dist[-1]), 1e-9) * 1.01
        w = (1.0 - (dist / radius) ** 3) ** 3
        xs = (self.x[idx] - x) / self._scale
        ys = self.y[idx]
        if len(idx) < self.dim_in + 2:
            return (w[:, None] * ys).sum(axis=0) / w.sum()
        design = np.hstack([np.ones((len(idx), 1)), xs])
        sw = np.sqrt(w)[:, None]
        a, b = design * sw, ys * sw
        reg = self.ridge * np.eye(self.dim_in + 1)
        reg[0, 0] = 0.0
        coef = np.linalg.solve(a.T @ a + reg, a.T @ b)
        return coef[0]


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


@dataclass(frozen=True)
class ArmSynergy:
    """q = clip(centre + A z): the 3-D manifold of arm postures babbling moves on."""

    joint_names: tuple[str, ...]
    centre_rad: np.ndarray  # (n,)
    matrix: np.ndarray  # (n, 3)
    lower_rad: np.ndarray
    upper_rad: np.ndarray

    def posture(self, z) -> np.ndarray:
        z = np.clip(np.asarray(z, float), -1.0, 1.0)
        q = self.centre_rad + z @ self.matrix.T if z.ndim > 1 else self.centre_rad + self.matrix @ z
        return np.clip(q, self.lower_rad, self.upper_rad)

    def latent(self, q) -> np.ndarray:
        """Least-squares z of a posture (exact for postures on the manifold)."""
        dq = np.asarray(q, float) - self.centre_rad
        z, *_ = np.linalg.lstsq(self.matrix, dq.T, rcond=None)
        return np.clip(z.T, -1.0, 1.0)


class ArmHeadMap:
    """Head fixation coordinates <-> arm posture, learned from (head, arm) babbling pairs."""

    kind = "arm_head_map"

    def __init__(self, synergy: ArmSynergy, frame: FixationFrame, *, k: int = 12,
                 ridge: float = 1e-3) -> None:
        self.synergy = synergy
        self.frame = frame
        self.k, self.ridge = k, ridge
        self.head_to_arm = LocalLinearRegressor(3, 3, k=k, ridge=ridge)
        self.arm_to_head = LocalLinearRegressor(3, 3, k=k, ridge=ridge)

    @property
    def samples(self) -> int:
        return len(self.head_to_arm)

    @property
    def head_coords(self) -> np.ndarray:
        return self.head_to_arm.x.copy()

    @property
    def arm_latents(self) -> np.ndarray:
        return self.head_to_arm.y.copy()

    def add(self, head_coords, arm_q) -> None:
        """Record babbling pairs: fixation coordinates (n, 3) and the arm postures (n, n_arm)."""
        z = self.synergy.latent(np.atleast_2d(arm_q))
        h = np.atleast_2d(np.asarray(head_coords, float))
        self.head_to_arm.add(h, z)
        self.arm_to_head.add(z, h)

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

    def save(self, path: Path) -> Path:
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        meta = {"kind": self.kind, "k": self.k, "ridge": self.ridge,
                "joint_names": list(self.synergy.joint_names),
                "origin_m": list(self.frame.origin_m), "baseline_m": self.frame.baseline_m}
        np.savez(path, meta=json.dumps(meta), head_coords=self.head_to_arm.x,
                 arm_latents=self.head_to_arm.y, centre_rad=self.synergy.centre_rad,
                 matrix=self.synergy.matrix, lower_rad=self.synergy.lower_rad,
                 upper_rad=self.synergy.upper_rad)
        return path

    @classmethod
    def load(cls, path: Path) -> "ArmHeadMap":
        with np.load(Path(path), allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            synergy = ArmSynergy(tuple(meta["joint_names"]), data["centre_rad"], data["matrix"],
                                 data["lower_rad"], data["upper_rad"])
            frame = FixationFrame(tuple(meta["origin_m"]), float(meta["baseline_m"]))
            out = cls(synergy, frame, k=int(meta["k"]), ridge=float(meta["ridge"]))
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

