"""Is a point inside the region the arm-head map covers? (reachable / not, D5.2 section 4.2:
"It is very useful to know where an object is and whether or not it can be grasped.")

The robot only knows where its hand has been while it babbled: the postures of the babbling
samples, and through its arm's forward kinematics where the palm was at each. A point is covered when it is as densely surrounded by babbled points as the
babbled points are by each other: its k-th nearest babbled point is no farther than the
`quantile` of the babbled set's own (leave-one-out) k-th-neighbour distances, plus a slack
(the hand is several cm wide and reaching ends near the object, not in it).

The same rule serves the robot (its own arm model and object estimates) and the scorer (true
forward kinematics of the babbled postures, true object centres), so a disagreement measures perception and model error,
not two different definitions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class Coverage:
    """k-nearest-neighbour coverage of a point cloud (m)."""

    points_m: np.ndarray  # (n, 3)
    k: int = 5
    quantile: float = 0.95
    slack_m: float = 0.02

    def __post_init__(self) -> None:
        pts = np.asarray(self.points_m, float).reshape(-1, 3)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        object.__setattr__(self, "points_m", pts)
        object.__setattr__(self, "_tree", cKDTree(pts) if len(pts) else None)
        if len(pts) > self.k:
            d, _ = self._tree.query(pts, k=self.k + 1)  # the first neighbour is the point itself
            radius = float(np.quantile(d[:, -1], self.quantile))
        else:
            radius = 0.0
        object.__setattr__(self, "radius_m", radius)

    def margin_m(self, query_m) -> np.ndarray:
        """> 0 inside the covered region, < 0 outside (m); -inf without enough samples."""
        q = np.atleast_2d(np.asarray(query_m, float))
        if self._tree is None or len(self.points_m) <= self.k:
            out = np.full(len(q), -np.inf)
        else:
            d, _ = self._tree.query(q, k=self.k)
            out = self.radius_m + self.slack_m - np.atleast_2d(d)[:, -1]
        return out[0] if np.ndim(query_m) == 1 else out

    def contains(self, query_m) -> np.ndarray:
        return self.margin_m(query_m) > 0.0


def chain_positions(chain, postures, joint_names) -> np.ndarray:
    """(n, 3) tip positions of a chain for arm postures given over `joint_names` (joints of the
    chain outside them stay at 0)."""
    names = list(joint_names)
    index = [names.index(j) if j in names else None for j in chain.joint_names]
    out = []
    for q in np.atleast_2d(postures):
        out.append(chain.position(np.array([0.0 if i is None else q[i] for i in index])))
    return np.array(out).reshape(-1, 3)


def babbled_palm_coverage(arm_head_map, palm_chain, **kwargs) -> Coverage:
    """Coverage of where the palm was during babbling, by `palm_chain`'s forward kinematics of
    the map's babbled postures: the robot's own arm model (`world.chain("hand")`) for the robot,
    the true body for the scorer. An object is reachable when the palm can be put at it."""
    if arm_head_map.samples == 0:
        return Coverage(np.empty((0, 3)), **kwargs)
    postures = arm_head_map.synergy.posture(arm_head_map.arm_latents)
    return Coverage(chain_positions(palm_chain, postures, arm_head_map.synergy.joint_names),
                    **kwargs)
