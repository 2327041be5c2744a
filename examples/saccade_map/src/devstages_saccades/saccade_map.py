"""The product `saccade_map`: retinal position of a target -> the eye movement that foveates it.

Learned, not computed: the robot is not told its cameras' focal lengths or where its eye axes
are, and under `scene.model_error` its own camera model is wrong anyway. A target seen at
image offset o (per eye) lies at an angle theta(o) from that eye's fovea; an eye movement dq
changes the angles by dq, so two looks at one still target before and after a movement give
    theta(o_before) - theta(o_after) = dq.
With theta(o) = W phi(o) (phi: odd cubic features of the offset, in image heights, so the map
holds for any image size) every pair is a linear equation in W, solved by ridge regression. A
saccade to a target seen at o is then dq = theta(o) - theta(0) = W phi(o).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FEATURES_PER_EYE = 4


def offset_features(centroid_px, width_px: int, height_px: int) -> np.ndarray:
    """(x, y, x r^2, y r^2) of a centroid's offset from the image centre, in image heights."""
    x = (float(centroid_px[0]) - width_px / 2.0) / height_px
    y = (float(centroid_px[1]) - height_px / 2.0) / height_px
    r2 = x * x + y * y
    return np.array([x, y, x * r2, y * r2])


@dataclass
class SaccadeMap:
    """theta(offsets) = weights @ features: the eye-joint change that foveates a seen target."""

    kind = "saccade_map"
    joint_names: tuple[str, ...]   # the eye group's joints, in the order of the rows
    eyes: tuple[str, ...]          # the eyes whose features make the columns, in order
    weights: np.ndarray            # (n_joints, FEATURES_PER_EYE * n_eyes), rad per feature
    samples: int = 0               # babbling pairs it was fitted to

    def saccade(self, centroids_px: dict, width_px: int, height_px: int) -> np.ndarray:
        """Eye-joint change (rad, one per joint) that brings the target seen at
        `centroids_px[eye] = (u, v)` onto every eye's image centre."""
        features = np.concatenate([offset_features(centroids_px[eye], width_px, height_px)
                                   for eye in self.eyes])
        return self.weights @ features

    @classmethod
    def fit(cls, joint_names, eyes, before: np.ndarray, after: np.ndarray, moves: np.ndarray,
            ridge: float = 1e-4) -> "SaccadeMap":
        """Least squares W (phi_before - phi_after) = dq over the babbling pairs (rows)."""
        design = np.asarray(before) - np.asarray(after)          # (n, features)
        moves = np.asarray(moves)                                 # (n, joints)
        gram = design.T @ design + ridge * len(design) * np.eye(design.shape[1])
        weights = np.linalg.solve(gram, design.T @ moves).T
        return cls(tuple(joint_names), tuple(eyes), weights, samples=len(design))

    def save(self, path: Path) -> Path:
        path = Path(path).with_suffix(".json")
        path.write_text(json.dumps({
            "kind": self.kind, "joint_names": list(self.joint_names), "eyes": list(self.eyes),
            "features_per_eye": FEATURES_PER_EYE, "weights": self.weights.tolist(),
            "samples": self.samples}, indent=1))
        return path

    @classmethod
    def load(cls, path: Path) -> "SaccadeMap":
        data = json.loads(Path(path).read_text())
        return cls(tuple(data["joint_names"]), tuple(data["eyes"]),
                   np.array(data["weights"], dtype=float), samples=int(data["samples"]))
