"""Scoring an observed demonstration against the script's ground truth (plain numpy).

The stage records, per frame, what really happened (true object and hand positions, how much
of each object the demonstrator covered, what it held) next to what the robot believed; these
functions turn the two records into the metrics. True key points: the stretches of frames where
every object is still, nothing is held, the hand is still and covers no object; consecutive
stretches over one arrangement of the objects are one task state. A state must be found if it
lasted long enough for an online detector to confirm it (`required_frames`); a detection within
`tolerance` frames of a state's stretch finds it; a second detection of one state, or one far
from every state, is a false positive. Detections in short, optional states count neither way.

Relations are scored against what the demonstrator truly saw: the robot's relations come from
its own positions and its own estimate of where the demonstrator faces (`seen_viewers`), the
true ones from the true positions and the true facing (`true_viewers`), viewer by viewer (by
name), so a wrong viewpoint costs relation accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from devstages.imitation.relations import Viewer, ordering_slots, orderings_equal, slot_agreement
from devstages.perception.multi_tracker import BEING_MOVED, MOVING, STATIC


@dataclass
class TruthFrame:
    positions_m: dict[str, np.ndarray]
    hand_m: np.ndarray | None
    occlusion: dict[str, float]  # fraction of each object covered by the demonstrator
    holding: str | None


@dataclass
class SeenFrame:
    tracks: dict[int, tuple[np.ndarray, bool, str, str]]  # id -> (position, measured, state,
    #                                                          colour)
    hand_m: np.ndarray | None
    key_point: int | None = None  # index of the key point marked in this frame


@dataclass
class TruthState:
    first: int
    last: int
    quiet_frames: int
    arrangement_m: dict[str, np.ndarray]
    required: bool = False


@dataclass
class DemoScore:
    true_positives: int = 0
    false_positives: int = 0
    required_states: int = 0
    delays: list = field(default_factory=list)
    relations_correct: int = 0  # D5.2's relations: left of / right of / between
    relations_judged: int = 0
    depth_correct: int = 0  # in front of / behind (ours, not D5.2's)
    depth_judged: int = 0
    kinds_correct: int = 0
    kinds_judged: int = 0
    absolute_errors_m: list = field(default_factory=list)
    position_errors_m: list = field(default_factory=list)
    near_correct: int = 0  # the relations among them whose true separation is near the margin
    near_judged: int = 0
    id_switches: int = 0
    occluded_frames: int = 0
    states_correct: int = 0
    states_judged: int = 0
    hand_errors_m: list = field(default_factory=list)
    matched: dict = field(default_factory=dict)  # key point index -> truth state index


def true_quiet_frames(truth: list[TruthFrame], dt_s: float, *, object_speed_m_s: float = 0.01,
                      hand_speed_m_s: float = 0.02, covered_frac: float = 0.02) -> np.ndarray:
    quiet = np.zeros(len(truth), dtype=bool)
    for k, f in enumerate(truth):
        prev = truth[k - 1] if k else f
        still = all(np.linalg.norm(f.positions_m[n] - prev.positions_m[n]) / dt_s
                    < object_speed_m_s for n in f.positions_m)
        hand = f.hand_m is None or prev.hand_m is None or \
            np.linalg.norm(f.hand_m - prev.hand_m) / dt_s < hand_speed_m_s
        covered = any(v > covered_frac for v in f.occlusion.values())
        quiet[k] = still and hand and not covered and f.holding is None
    return quiet


def true_states(truth: list[TruthFrame], quiet: np.ndarray, change_m: float,
                required_frames: int) -> list[TruthState]:
    states: list[TruthState] = []
    k = 0
    while k < len(truth):
        if not quiet[k]:
            k += 1
            continue
        end = k
        while end + 1 < len(truth) and quiet[end + 1]:
            end += 1
        arrangement = truth[k].positions_m
        if states and all(np.linalg.norm(arrangement[n] - states[-1].arrangement_m[n])
                          <= change_m for n in arrangement):
            states[-1].last = end
            states[-1].quiet_frames += end - k + 1
        else:
            states.append(TruthState(k, end, end - k + 1, arrangement))
        k = end + 1
    for s in states:
        s.required = s.quiet_frames >= required_frames
    return states


def identity_map(tracks: dict[int, tuple], positions_m: dict[str, np.ndarray],
                 colours: dict[str, str], max_m: float = 0.25) -> dict[int, str]:
    """Track id -> true object: the nearest assignment of measured tracks to true objects of
    their colour. The bound is loose on purpose: a robot whose head model is wrong believes
    every object some centimetres off (all about the same way), which is not a wrong identity."""
    ids = [i for i, t in tracks.items() if t[1]]
    names = sorted(positions_m)
    if not ids or not names:
        return {}
    cost = np.array([[np.linalg.norm(tracks[i][0] - positions_m[n]) +
                      (0.0 if tracks[i][3] == colours[n] else 1e3) for n in names] for i in ids])
    rows, cols = linear_sum_assignment(cost)
    return {ids[r]: names[c] for r, c in zip(rows, cols) if cost[r, c] <= max_m}


def score_demonstration(truth: list[TruthFrame], seen: list[SeenFrame], key_points: list,
                        seen_viewers: tuple[Viewer, ...], *, true_viewers: tuple[Viewer, ...],
                        colours: dict[str, str], dt_s: float, margin_m: float,
                        band_m: float, change_m: float, required_frames: int,
                        tolerance: int, near_m: float = 0.0
                        ) -> tuple[DemoScore, list[TruthState], dict[int, str]]:
    """Everything but shape; `key_points` are the observer's KeyPoint objects. `near_m`: a
    scored relation whose true separation is within this of the margin is also counted in
    `near_correct` / `near_judged`."""
    true_by_name = {v.name: v for v in true_viewers}
    score = DemoScore()
    quiet = true_quiet_frames(truth, dt_s)
    states = true_states(truth, quiet, change_m, required_frames)
    score.required_states = sum(s.required for s in states)
    score.occluded_frames = int(sum(any(v > 0.02 for v in f.occlusion.values()) for f in truth))
    names = identity_map(seen[0].tracks, truth[0].positions_m, colours) if seen else {}
    _score_identity(score, truth, seen, colours)
    _score_states_and_hand(score, truth, seen, names, dt_s)
    for key in key_points:
        frame = key.point.frame
        hit = [j for j, s in enumerate(states)
               if s.first - tolerance <= frame <= s.last + tolerance]
        if not hit:
            score.false_positives += 1
            continue
        j = hit[0]
        if not states[j].required:
            continue
        if j in score.matched.values():
            score.false_positives += 1
            continue
        score.true_positives += 1
        score.delays.append(frame - states[j].first)
        score.matched[key.point.index] = j
        true_pos = truth[frame].positions_m
        seen_pos = {names[i]: p for i, p in key.positions_m.items() if i in names}
        for n, p in seen_pos.items():
            score.position_errors_m.append(float(np.linalg.norm(p - true_pos[n])))
        for viewer in seen_viewers:
            true_viewer = true_by_name[viewer.name]
            seen_slots = ordering_slots(seen_pos, viewer, margin_m)
            true_slots = ordering_slots(true_pos, true_viewer, margin_m, band_m)
            if near_m > band_m:
                far = ordering_slots(true_pos, true_viewer, margin_m, near_m)
                near = {k: v for k, v in true_slots.items()
                        if k[0] != "depth" and v is not None and far[k] is None}
                ok, judged = slot_agreement(seen_slots, near)
                score.near_correct += ok
                score.near_judged += judged
            for depth in (False, True):
                ok, judged = slot_agreement(seen_slots, {k: v for k, v in true_slots.items()
                                                         if (k[0] == "depth") == depth})
                if depth:
                    score.depth_correct += ok
                    score.depth_judged += judged
                else:
                    score.relations_correct += ok
                    score.relations_judged += judged
    _score_steps(score, key_points, states, truth, names, true_viewers, margin_m)
    return score, states, names


def _score_steps(score, key_points, states, truth, names, viewers, margin_m) -> None:
    """Each found step between two consecutive found states: relational or absolute right?"""
    by_index = {k.point.index: k for k in key_points}
    for index, j in score.matched.items():
        if index == 0 or (index - 1) not in score.matched or score.matched[index - 1] != j - 1:
            continue
        key, before = by_index[index], by_index[index - 1]
        true_before = truth[before.point.frame].positions_m
        true_after = truth[key.point.frame].positions_m
        same = all(orderings_equal(true_before, true_after, v, margin_m) for v in viewers)
        score.kinds_judged += 1
        score.kinds_correct += int((key.step == "absolute") == same)
        if same and key.step == "absolute":
            for i, where in key.absolute_m.items():
                if i in names:
                    xy = np.asarray(where["robot"])
                    score.absolute_errors_m.append(float(np.linalg.norm(
                        xy - true_after[names[i]][:2])))


def _score_identity(score: DemoScore, truth, seen, colours) -> None:
    """CLEAR-MOT identity switches: a true object matched to a different track than last time."""
    last: dict[str, int] = {}
    for t, s in zip(truth, seen):
        for track_id, name in identity_map(s.tracks, t.positions_m, colours).items():
            if name in last and last[name] != track_id:
                score.id_switches += 1
            last[name] = track_id


def _score_states_and_hand(score: DemoScore, truth, seen, names, dt_s) -> None:
    for k, (t, s) in enumerate(zip(truth, seen)):
        prev = truth[k - 1] if k else t
        for track_id, name in names.items():
            if track_id not in s.tracks or t.occlusion.get(name, 0.0) > 0.02:
                continue
            speed = np.linalg.norm(t.positions_m[name] - prev.positions_m[name]) / dt_s
            want = STATIC if speed < 0.01 else BEING_MOVED if t.holding == name else MOVING
            score.states_judged += 1
            score.states_correct += int(s.tracks[track_id][2] == want)
        if s.hand_m is not None and t.hand_m is not None:
            score.hand_errors_m.append(float(np.linalg.norm(s.hand_m - t.hand_m)))
