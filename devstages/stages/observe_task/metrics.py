"""`observe_task`'s metrics from the scored demonstrations, and its log's shapes of the
product (plain numpy)."""

from __future__ import annotations

import numpy as np

from devstages.topic_schema import named


def _ratio(a: float, b: float) -> float:
    return float(a / b) if b else float("nan")


def demo_summary(score, shapes) -> dict:
    return {"keyframe_precision": _ratio(score.true_positives,
                                         score.true_positives + score.false_positives),
            "keyframe_recall": _ratio(score.true_positives, score.required_states),
            "relation_accuracy": _ratio(score.relations_correct, score.relations_judged),
            "track_id_switches": score.id_switches, "occluded_frames": score.occluded_frames,
            "shape_accuracy": _ratio(sum(shapes), len(shapes))}


def gate_values(scores) -> dict[str, float]:
    m = observe_metrics(scores, 0)
    return {k: m[k] for k in ("keyframe_precision", "keyframe_recall", "relation_accuracy",
                              "viewpoint_error_deg")}


def observe_metrics(scores, images: int) -> dict[str, float]:
    """The stage's metrics from each demonstration's (DemoScore, shape checks, extras)."""
    demonstrations = len(scores)
    s = [x for x, _, _ in scores]
    shapes = [ok for _, sh, _ in scores for ok in sh]
    extras = [e for _, _, e in scores]
    painted = [x for x, _, e in scores if e["painted"]]
    errors = [e["viewpoint_error_deg"] for e in extras]
    tp = sum(x.true_positives for x in s)
    fp = sum(x.false_positives for x in s)

    def mean_cm(attr: str) -> float:
        values = [v for x in s for v in getattr(x, attr)]
        return 100.0 * float(np.mean(values)) if values else float("nan")

    delays = [d for x in s for d in x.delays]
    frames = images
    return {
        "keyframe_precision": _ratio(tp, tp + fp),
        "keyframe_recall": _ratio(tp, sum(x.required_states for x in s)),
        "relation_accuracy": _ratio(sum(x.relations_correct for x in s),
                                    sum(x.relations_judged for x in s)),
        "track_id_switches": float(sum(x.id_switches for x in s)),
        "occluded_frames": float(sum(x.occluded_frames for x in s)),
        "demonstrations": float(demonstrations),
        "frames": float(frames),
        "frames_per_demonstration": float(frames / max(demonstrations, 1)),
        "task_points_true": float(sum(x.required_states for x in s)),
        "task_points_detected": float(tp + fp),
        "keyframe_delay_frames": float(np.median(delays)) if delays else float("nan"),
        "step_kind_accuracy": _ratio(sum(x.kinds_correct for x in s),
                                     sum(x.kinds_judged for x in s)),
        "depth_relation_accuracy": _ratio(sum(x.depth_correct for x in s),
                                          sum(x.depth_judged for x in s)),
        "absolute_position_error_cm": mean_cm("absolute_errors_m"),
        "position_error_cm": mean_cm("position_errors_m"),
        "shape_accuracy": _ratio(sum(shapes), len(shapes)),
        "motion_state_accuracy": _ratio(sum(x.states_correct for x in s),
                                        sum(x.states_judged for x in s)),
        "hand_error_cm": mean_cm("hand_errors_m"),
        "relations_judged": float(sum(x.relations_judged for x in s)),
        "images_rendered": float(2 * frames),
        "viewpoint_error_deg": float(np.mean(errors)) if errors else float("nan"),
        "viewpoint_error_max_deg": float(np.max(errors)) if errors else float("nan"),
        "viewpoint_frames": float(np.mean([e["viewpoint_frames"] for e in extras]))
        if extras else float("nan"),
        "objects_sharing_colour": float(max((e["objects_sharing_colour"] for e in extras),
                                            default=0)),
        "same_colour_demonstrations": float(len(painted)),
        "same_colour_relation_accuracy": _ratio(sum(x.relations_correct for x in painted),
                                                sum(x.relations_judged for x in painted)),
        "near_margin_relations": float(sum(x.near_judged for x in s)),
        "near_margin_accuracy": _ratio(sum(x.near_correct for x in s),
                                       sum(x.near_judged for x in s)),
    }


def loggable_relations(relations: dict) -> list[dict]:
    """Relations as objects for the log ([{name: viewer, relations: [{subject, relation,
    objects}]}]): Foxglove's schema parser cannot describe the product's lists of lists, and
    viewer names are data, not fields."""
    out = []
    for viewer, items in relations.items():
        rows = []
        for subject, relation, *rest in items:
            objects = [o for r in rest for o in (r if isinstance(r, (list, tuple)) else [r])]
            rows.append({"subject": subject, "relation": relation, "objects": objects})
        out.append({"name": viewer, "relations": rows})
    return out


def loggable_description(description: dict) -> dict:
    """The product's description with its name-keyed objects as lists of {name, ...}."""
    points = [{**point, "relations": loggable_relations(point["relations"]),
               "positions_m": named(point.get("positions_m", {}), "position_m"),
               "absolute_m": [{"name": obj, "viewers": named(where, "xy_m")}
                              for obj, where in point.get("absolute_m", {}).items()]}
              for point in description.get("task_points", [])]
    return {**description, "viewers": named(description.get("viewers", {}), "yaw_rad"),
            "task_points": points}
