"""Is a point inside the region the arm-head map covers? (reachable / not, seed section 4.2:
"It is very useful to know where an object is and whether or not it can be grasped.")

The robot only knows where its hand has been while it babbled: the fixation points of the
babbling samples. A point is covered when it is as densely surrounded by babbled points as the
babbled points are by each other: its k-th nearest babbled point is no farther than the
`quantile` of the babbled set's own (leave-one-out) k-th-neighbour distances, plus a slack
(the hand is several cm wide and reaching ends near the object, not in it).

The same rule serves the robot (its own fixation estimates) and the scorer (true positions of
the babbled hand and of the objects), so a disagreement measures perception and model error,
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


def map_coverage(arm_head_map, **kwargs) -> Coverage:
    """The robot's own coverage: its babbled fixation points (from head coordinates)."""
    points = arm_head_map.frame.point(arm_head_map.head_coords) if arm_head_map.samples else \
        np.empty((0, 3))
    return Coverage(np.atleast_2d(points).reshape(-1, 3), **kwargs)
