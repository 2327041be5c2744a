"""Where the robot of `imitate_task` can put its objects and pick them up again: the placement
cells whose grasp and carry postures its own arm model solves (with `palm_coverage_cut`, only
those inside the arm-head map's babbled palm coverage too), and the direction the hand
approaches from at each (for the hand's keep-out around an object, `placement.Clearance`)."""

from __future__ import annotations

import numpy as np

from devstages.imitation.placement import Region

NODE_M = 0.02  # lattice of the reachability and approach-direction look-ups (smooth over the table)
# an object this far past the region is still worth a pick (pushed a little, or put down with a
# centimetre's miss at the edge)
REACH_SLACK_M = 0.04


class ReachableRegion:
    """The robot's side of the table as its own arm reaches it: `region` (the placement cells),
    `yaw_nodes` (the hand's approach direction over it) and `reachable` (worth a pick). Asks
    the bench's own arm model (`family`, `family_start`) and arm-head map (`map`, chains)."""

    def __init__(self, params, bench, table_z_m: float) -> None:
        self.params, self.bench, self.table_z_m = params, bench, table_z_m
        self._margins: dict[tuple, float] = {}
        full = Region(tuple(params.region_x_m), tuple(params.region_y_m), params.grid_m)
        # (one node beyond the region: approach directions near its edge)
        self._nodes = self._posture_nodes(Region(
            (full.x_m[0] - NODE_M, full.x_m[1] + NODE_M),
            (full.y_m[0] - NODE_M, full.y_m[1] + NODE_M), params.grid_m))
        self.region = self._reachable_cells(full)
        self.yaw_nodes = tuple((i * NODE_M, j * NODE_M, yaw)
                               for (i, j), (_, yaw) in self._nodes.items())

    def _reachable_cells(self, full: Region) -> Region:
        """The placement cells the robot can reach: where its own arm model puts the grasp and
        the carry postures (an object's resting height, and carry_up_m above); with
        palm_coverage_cut, only inside the arm-head map's babbled palm coverage."""
        cells = [tuple(float(v) for v in c) for c in full.grid()
                 if self._inside_reach(self._node(c)) and self._covered(c)]
        return Region(full.x_m, full.y_m, full.grid_m, tuple(cells))

    def _inside_reach(self, node) -> bool:
        """The node's postures solve, and so do its sideways neighbours': at the sideways edge
        of what the arm reaches it is outstretched or against its torso, and picks and places
        there go wrong far more often than where the arm still solves a little beyond."""
        i, j = node
        return all(self._nodes.get((i, j + step), (False,))[0] for step in (-1, 0, 1))

    @staticmethod
    def _node(xy) -> tuple[int, int]:
        return (round(float(xy[0]) / NODE_M), round(float(xy[1]) / NODE_M))

    def _posture_nodes(self, region: Region) -> dict[tuple, tuple[bool, float]]:
        """(solvable, approach yaw) on a NODE_M lattice over the region, own kinematics: the palm
        over an object's centre (grasp_height_m up) and carry_up_m above that."""
        p, f = self.params, self.bench.family
        z = self.table_z_m + 0.025 + p.grasp_height_m
        xs = np.arange(round(region.x_m[0] / NODE_M), round(region.x_m[1] / NODE_M) + 1)
        ys = np.arange(round(region.y_m[0] / NODE_M), round(region.y_m[1] / NODE_M) + 1)
        out, row_start = {}, f.servo_of(self.bench.family_start())
        for i in xs:
            warm = row_start
            for j in ys:
                xy = (i * NODE_M, j * NODE_M)
                low, e_low = f.solve(np.array([*xy, z]), warm, iterations=15, tolerance_m=1e-3)
                high, e_high = f.solve(np.array([*xy, z + p.carry_up_m]), low, iterations=15,
                                       tolerance_m=1e-3)
                axis = f.approach_axis(low)
                out[(int(i), int(j))] = (max(e_low, e_high) < 0.005,
                                         float(np.arctan2(axis[1], axis[0])))
                warm = low
                if j == ys[0]:
                    row_start = low
        return out

    def _palm_margin(self, xy) -> float:
        """The arm-head map's palm coverage margin over (x, y) at a grasp's palm height, asked on
        a 2 cm lattice (the coverage is smooth), nearest node."""
        lattice = 0.02
        node = (round(xy[0] / lattice), round(xy[1] / lattice))
        if node not in self._margins:
            z = self.table_z_m + 0.025 + self.params.grasp_height_m
            self._margins[node] = float(self.bench.map.palm_coverage_margin(
                np.array([node[0] * lattice, node[1] * lattice, z]), self.bench.marker_chain,
                self.bench.hand_chain))
        return self._margins[node]

    def _covered(self, xy, slack_m: float = 0.0) -> bool:
        p = self.params
        if not p.palm_coverage_cut or self.bench.map is None:
            return True
        return self._palm_margin(xy) > p.reach_margin_m - slack_m

    def reachable(self, where_m) -> bool:
        """An object the robot can try to pick: on its table (not fallen off), on its side of it
        (the region and `REACH_SLACK_M` beyond: the visual servo closes what the own model's
        grasp solve leaves there; by the solve alone, from the grasp plan's start, cells at the
        region's torso-limited left edge failed by 2 cm yet were picked), with
        palm_coverage_cut inside what its arm-head map covers (2 cm slack)."""
        p = self.params
        if abs(where_m[2] - self.table_z_m) > 0.1:
            return False
        if not (p.region_x_m[0] - REACH_SLACK_M <= where_m[0] <= p.region_x_m[1] + REACH_SLACK_M
                and p.region_y_m[0] - REACH_SLACK_M <= where_m[1]
                <= p.region_y_m[1] + REACH_SLACK_M):
            return False
        return self._covered(where_m[:2], slack_m=0.02)
