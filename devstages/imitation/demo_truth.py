"""What a demonstration truly was, for scoring its imitation (plain numpy, no world).

`observe_task` records, next to the robot's description, the true task states of each
demonstration: the stretches where every object stood still and the demonstrator's hand rested
(`scoring.true_states`), each with the true object positions, the frames it lasted, the object
that moved to make it and the step's true kind (absolute when no ordering changed from the true
viewpoint, D5.2 section 4.3). `imitate_task` scores the robot against this record, never against
the description. The record is plain data (it is saved inside the `task_description` product
under `truth`, which only scoring and trial set-up read):

{"viewer_yaw_rad": the demonstrator's true facing, "margin_m": ..., "objects": [{"name",
 "colour", "shape"}], "states": [{"first_frame", "last_frame", "required", "step", "moved",
 "positions_m": {name: [x, y]}}]}
"""

from __future__ import annotations

import numpy as np

from devstages.imitation.relations import Viewer, orderings_equal, ordering_slots
from devstages.imitation.slots import robot_displacement
from devstages.imitation.task_description import ABSOLUTE, INITIAL, RELATIONAL


def demonstration_truth(states, objects: list[dict], viewer_yaw_rad: float, margin_m: float,
                        change_m: float = 0.03) -> dict:
    """The record of one demonstration from its true task states (`scoring.TruthState`, in
    order) and its true objects ({"name", "colour", "shape"}); only the states an online
    detector must find (`required`) are steps of the task."""
    viewer = Viewer("demonstrator", float(viewer_yaw_rad))
    out, last = [], None
    for s in states:
        if not s.required:
            continue
        xy = {n: np.asarray(p, float)[:2] for n, p in s.arrangement_m.items()}
        if last is None:
            step, moved = INITIAL, []
        else:
            moved = [n for n in sorted(xy) if np.linalg.norm(xy[n] - last[n]) > change_m]
            step = ABSOLUTE if orderings_equal(last, xy, viewer, margin_m) else RELATIONAL
        out.append({"first_frame": int(s.first), "last_frame": int(s.last), "required": True,
                    "step": step, "moved": moved,
                    "positions_m": {n: [round(float(v), 5) for v in p] for n, p in xy.items()}})
        last = xy
    return {"viewer_yaw_rad": float(viewer_yaw_rad), "margin_m": float(margin_m),
            "objects": [dict(o) for o in objects], "states": out}


def true_viewer(truth: dict) -> Viewer:
    return Viewer("demonstrator", float(truth["viewer_yaw_rad"]))


def true_positions(truth: dict, j: int) -> dict[str, np.ndarray]:
    return {n: np.asarray(p, float) for n, p in truth["states"][j]["positions_m"].items()}


def true_slots(truth: dict, j: int) -> dict[tuple, str]:
    """The orderings the demonstrator truly produced at state j, from its own viewpoint (no
    band: the relation as it truly was)."""
    return ordering_slots(true_positions(truth, j), true_viewer(truth), truth["margin_m"])


def demonstrated_displacement(truth: dict, j: int, name: str) -> np.ndarray:
    """How far `name` truly moved from state j-1 to state j, carried into the robot's frame the
    way the demonstrator has it (its lateral and depth become the robot's left and away:
    `slots.robot_displacement`; across the table, a 180 degree turn of the vector)."""
    delta = true_positions(truth, j)[name] - true_positions(truth, j - 1)[name]
    return robot_displacement(delta, true_viewer(truth))


def align_key_points(truth: dict, key_points: list[dict], tolerance_frames: int = 3
                     ) -> dict[int, int]:
    """Described key point index -> true state index: the state whose quiet stretch holds the
    key point's frame (within `tolerance_frames`), each state at most once (the first key point
    that falls in it)."""
    out: dict[int, int] = {}
    taken: set[int] = set()
    for k, point in enumerate(key_points):
        frame = int(point.get("frame", -10 ** 9))
        for j, s in enumerate(truth["states"]):
            if j in taken:
                continue
            if s["first_frame"] - tolerance_frames <= frame <= s["last_frame"] + tolerance_frames:
                out[k] = j
                taken.add(j)
                break
    return out


def truth_from_layouts(layouts: list[dict], objects: list[dict], viewer_yaw_rad: float,
                       margin_m: float, frames: list[int]) -> dict:
    """The record of a scripted demonstration (tests, bench): each true state's layout (name ->
    (x, y)) and the frame it was seen at."""
    from devstages.imitation.scoring import TruthState

    states = [TruthState(f, f, 1, {n: np.asarray(xy, float) for n, xy in layout.items()},
                         required=True) for layout, f in zip(layouts, frames)]
    return demonstration_truth(states, objects, viewer_yaw_rad, margin_m)
