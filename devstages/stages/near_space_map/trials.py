"""Trial set-up and scoring of the near-space map stage: the experimenter's side (ground truth is
read here only, in `_setup_trial*` and `_score*` functions).

Set-up: 3 to 6 objects from the scene's pool, painted random palette colours, placed at random
on the table with some behind others as the robot's eyes see them (partly hidden) and, by the
table's extent, some beyond the arm-head map's coverage.

Scoring: mapped and true objects are matched one to one (Hungarian) when they have the same
colour and lie within `match_radius_m`; recall and precision count matches, localisation is the
matched objects' 3-D error. Reachability truth: the same coverage rule the robot uses
(`perception.reachability.Coverage`), applied to the TRUE positions of the babbled hand marker
(true forward kinematics of the babbled arm postures) and the TRUE object centre: "inside the
true babbled region".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from devstages.perception.reachability import Coverage, babbled_palm_coverage


@dataclass
class PlacedObject:
    name: str
    colour: str
    shape: str
    size_m: float
    position_m: np.ndarray
    behind: str | None  # placed behind this object (from the eyes)
    hidden_fraction: float = 0.0
    reachable: bool = False
    reach_margin_m: float = math.nan  # how far inside (> 0) or outside the true babbled region


def _radius_m(spec) -> float:
    """Horizontal footprint radius (a box may be turned: half its diagonal)."""
    return spec.size_m / 2.0 * (math.sqrt(2.0) if spec.shape == "box" else 1.0)


def _setup_trial_scene(world, rng, pool, params, eye_origin_m, true_coverage=None
                       ) -> list[PlacedObject]:
    """Hide everything, then paint and place a random subset of the pool on the table."""
    exp = world.experimenter
    for name in exp.object_names():
        exp.hide(name)
    for group, q in world.home().items():  # the head looks from rest between trials
        if group in ("head", "eyes"):
            world.set_joints(group, q)
    n = int(rng.integers(params.objects_per_scene[0], params.objects_per_scene[1] + 1))
    names = [pool[i] for i in rng.choice(len(pool), size=n, replace=False)]
    colours = list(params.colours)
    if params.distinct_colours:
        chosen = [colours[i] for i in rng.choice(len(colours), size=n, replace=False)]
    else:
        chosen = [colours[i] for i in rng.integers(len(colours), size=n)]
    placed: list[PlacedObject] = []
    for name, colour in zip(names, chosen):
        spec = exp.object_spec(name)
        r = _radius_m(spec)
        xy, behind = None, None
        want_reachable = true_coverage is not None and rng.random() < params.reachable_fraction
        for attempt in range(300):
            if want_reachable and attempt < 200:
                xy = np.array([rng.uniform(*params.table_x_m), rng.uniform(*params.table_y_m)])
                centre = exp.resting_position_m(name, float(xy[0]), float(xy[1]))
                behind = None
                if not _score_reachable(true_coverage, centre, params.reach_lift_m):
                    continue
            elif placed and attempt < 250 and rng.random() < params.behind_probability:
                front = placed[int(rng.integers(len(placed)))]
                xy = _behind_xy(rng, front, r, exp.object_spec(front.name), eye_origin_m)
                behind = front.name
            else:
                xy = np.array([rng.uniform(*params.table_x_m), rng.uniform(*params.table_y_m)])
                behind = None
            if _fits(xy, r, placed, exp, params):
                break
        else:
            continue
        exp.recolour(name, colour)
        pos = exp.resting_position_m(name, float(xy[0]), float(xy[1]))
        exp.place(name, pos, yaw_rad=float(rng.uniform(-math.pi, math.pi)))
        placed.append(PlacedObject(name, colour, spec.shape, spec.size_m, pos, behind))
    world.step(int(round(0.2 / world.dt_s)))  # settle
    for obj in placed:
        obj.position_m = np.asarray(world.truth.object_position(obj.name), float)
    return placed


def _behind_xy(rng, front: PlacedObject, r: float, front_spec, eye_origin_m) -> np.ndarray:
    """A position behind `front` along the eyes' line of sight, shifted sideways so it is only
    partly hidden."""
    sight = front.position_m[:2] - np.asarray(eye_origin_m)[:2]
    sight /= np.linalg.norm(sight)
    side = np.array([-sight[1], sight[0]])
    rf = _radius_m(front_spec)
    depth = rf + r + rng.uniform(0.01, 0.03)
    lateral = rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 0.7) * (rf + r)
    return front.position_m[:2] + depth * sight + lateral * side


def _fits(xy, r, placed, exp, params) -> bool:
    if not (params.table_x_m[0] <= xy[0] <= params.table_x_m[1] + 0.1
            and params.table_y_m[0] - 0.05 <= xy[1] <= params.table_y_m[1] + 0.05):
        return False
    for other in placed:
        ro = _radius_m(exp.object_spec(other.name))
        if np.linalg.norm(other.position_m[:2] - xy) < r + ro + params.min_gap_m:
            return False
    return True


def _setup_trial_hidden_fractions(world, placed: list[PlacedObject], samples: int = 200) -> None:
    """Approximate hidden fraction of each object in the left eye at the head's home posture:
    the share of its projected disc covered by the disc of a nearer object (for the report)."""
    rng = np.random.default_rng(0)
    pose = world.truth.eye_pose("left")
    cam = np.linalg.inv(pose)
    discs = []
    for obj in placed:
        pc = cam[:3, :3] @ obj.position_m + cam[:3, 3]
        uv = world.truth.project("left", obj.position_m, inside_only=False)
        discs.append((pc[2], None if uv is None else np.asarray(uv, float),
                      obj.size_m / 2.0 / max(pc[2], 1e-3)))
    intr = world.camera_intrinsics("left")
    for i, obj in enumerate(placed):
        zi, ci, ri = discs[i]
        if ci is None:
            continue
        pts = ci + ri * intr.fx_px * np.sqrt(rng.random(samples))[:, None] * np.stack(
            [np.cos(a := rng.uniform(0, 2 * np.pi, samples)), np.sin(a)], axis=1)
        covered = np.zeros(samples, dtype=bool)
        for j, (zj, cj, rj) in enumerate(discs):
            if j != i and cj is not None and zj < zi:
                covered |= np.linalg.norm(pts - cj, axis=1) < rj * intr.fx_px
        obj.hidden_fraction = float(covered.mean())


def _score_true_coverage(world, arm_head_map, params) -> Coverage:
    """Where the palm really was while babbling: true forward kinematics of the babbled
    postures (the same rule as the robot's, on the true body)."""
    return babbled_palm_coverage(arm_head_map, world.truth.chain("hand"), k=params.coverage_k,
                                 slack_m=params.coverage_slack_m)


def _score_scene(placed: list[PlacedObject], mapped, match_radius_m: float) -> dict:
    """Match mapped objects to the true ones (same colour, within the radius)."""
    n_t, n_m = len(placed), len(mapped.objects)
    big = 1e6
    cost = np.full((n_t, n_m), big)
    for i, t in enumerate(placed):
        for j, m in enumerate(mapped.objects):
            d = float(np.linalg.norm(np.asarray(m.position_m) - t.position_m))
            if m.colour == t.colour and d <= match_radius_m:
                cost[i, j] = d
    pairs = []
    if n_t and n_m:
        rows, cols = linear_sum_assignment(cost)
        pairs = [(i, j) for i, j in zip(rows, cols) if cost[i, j] < big]
    matches = []
    for i, j in pairs:
        t, m = placed[i], mapped.objects[j]
        matches.append({"true": t.name, "mapped_id": int(m.id), "colour": t.colour,
                        "error_cm": 100.0 * cost[i, j],
                        "reach_true": t.reachable, "reach_mapped": m.reachable,
                        "reach_margin_cm": 100.0 * t.reach_margin_m,
                        "shape_true": t.shape, "shape_mapped": m.shape,
                        "size_true_m": t.size_m, "size_mapped_m": m.size_m,
                        "hidden_fraction": t.hidden_fraction,
                        "shape_features": m.extra.get("shape_scores", {})})
    matched_true = {placed[i].name for i, _ in pairs}
    return {"true": n_t, "mapped": n_m, "tp": len(pairs), "matches": matches,
            "missed": [{"name": t.name, "colour": t.colour,
                        "position_m": t.position_m.round(4).tolist(),
                        "hidden_fraction": t.hidden_fraction}
                       for t in placed if t.name not in matched_true],
            "false": [{"colour": m.colour, "position_m": list(m.position_m)}
                      for j, m in enumerate(mapped.objects) if j not in {b for _, b in pairs}]}


def _score_configured_scene(world, smap, names, match_radius_m, true_coverage, lift_m) -> dict:
    """The configured scene (world.reset state) scored like a trial."""
    placed = []
    for name in names:
        spec = world.experimenter.object_spec(name)
        pos = np.asarray(world.truth.object_position(name), float)
        margin = _score_reach_margin(true_coverage, pos, lift_m)
        placed.append(PlacedObject(name, spec.colour, spec.shape, spec.size_m, pos, None,
                                   reachable=margin > 0.0, reach_margin_m=margin))
    return _score_scene(placed, smap, match_radius_m)


def _score_reachable(true_coverage: Coverage, centre_m, lift_m: float) -> bool:
    """Truly reachable: the palm's babbled region covers the object's centre raised by lift_m."""
    return _score_reach_margin(true_coverage, centre_m, lift_m) > 0.0


def _score_reach_margin(true_coverage: Coverage, centre_m, lift_m: float) -> float:
    """How far (m) the object's centre raised by lift_m lies inside (> 0) the true babbled
    region, or outside it (< 0)."""
    return float(true_coverage.margin_m(np.asarray(centre_m, float) + [0.0, 0.0, lift_m]))


def _reach_borderline(match: dict, borderline_m: float) -> bool:
    """The object lies within borderline_m of the true babbled region's edge (reported: there a
    small localisation error flips the in/out answer; it still counts)."""
    return abs(match.get("reach_margin_cm", math.inf)) < 100.0 * borderline_m


def pooled_metrics(scores: list[dict], borderline_m: float = 0.0) -> dict[str, float]:
    true = sum(s["true"] for s in scores)
    mapped = sum(s["mapped"] for s in scores)
    tp = sum(s["tp"] for s in scores)
    matches = [m for s in scores for m in s["matches"]]
    errors = np.array([m["error_cm"] for m in matches])
    nan = float("nan")
    return {
        "detection_recall": tp / true if true else nan,
        "detection_precision": tp / mapped if mapped else (1.0 if true == 0 else 0.0),
        "localization_error_cm": float(errors.mean()) if len(errors) else nan,
        "localization_error_p90_cm": float(np.percentile(errors, 90)) if len(errors) else nan,
        "reachable_accuracy": float(np.mean([m["reach_true"] == m["reach_mapped"]
                                             for m in matches])) if matches else nan,
        "reachable_borderline_objects": float(sum(_reach_borderline(m, borderline_m)
                                                  for m in matches)),
        "shape_accuracy": float(np.mean([m["shape_true"] == m["shape_mapped"]
                                         for m in matches])) if matches else nan,
        "size_error_cm": float(np.mean([abs(m["size_true_m"] - m["size_mapped_m"]) * 100
                                        for m in matches])) if matches else nan,
        "objects_total": float(true),
        "hidden_objects": float(sum(1 for s in scores for m in s["matches"] + s["missed"]
                                    if m["hidden_fraction"] >= 0.1)),
        "hidden_found": float(sum(1 for s in scores for m in s["matches"]
                                  if m["hidden_fraction"] >= 0.1)),
        "reachable_objects": float(sum(m["reach_true"] for m in matches)),
    }
