"""What the Jacobian memory learned, measured on placements it never trained on (D5.2 section 4.2:
visually controlled grasping "which improves over time").

The memory is copied after 0 (no memory), 5, 10, ... training grasps (`learning_checkpoints`);
after training, every copy, frozen (it recalls, it never stores), grasps each of the same fixed
held-out placements once. The exploratory probes an empty neighbourhood costs are counted apart
from the servo's own alignment steps, so what is compared is how well the recalled Jacobian
steers, not only whether something was recalled.
"""

from __future__ import annotations

import copy

import numpy as np

from devstages.grasping.servo import VisualServo


class FrozenMemory:
    """A snapshot of the `image_jacobian` memory that recalls and never stores."""

    def __init__(self, memory) -> None:
        self._memory = copy.deepcopy(memory)

    def recall(self, key):
        return self._memory.recall(key)

    def store(self, key, jacobian) -> None:  # frozen: what a held-out grasp refines is dropped
        return None

    def __len__(self) -> int:
        return len(self._memory)


def heldout_placements(bench, rng: np.random.Generator, count: int) -> list:
    """Placements drawn like the training ones (objects in turn, uniform in the region)."""
    p = bench.p
    return [(bench.object_names[k % len(bench.object_names)],
             float(rng.uniform(*p.region_x_m)), float(rng.uniform(*p.region_y_m)))
            for k in range(count)]


def evaluate_heldout(ctx, params, bench, snapshots: dict, placements, first_trial: int) -> list:
    """Each held-out placement perceived once, then grasped once (no restart) by every frozen
    snapshot from the same start: one record per (placement, checkpoint), also logged on
    `/<label>/heldout`."""
    world, records = ctx.world, []
    for j, (name, x, y) in enumerate(placements):
        bench._setup_trial(world, name, x, y)
        seen = bench.perceive(ctx, world.experimenter.object_spec(name).colour)
        for mark, memory in snapshots.items():
            rec = {"placement": j, "checkpoint": int(mark), "object": name,
                   "found": seen is not None, "lifted": False}
            if seen is not None:
                start = bench._setup_trial(world, name, x, y)
                bench.move_head(world, seen.neck_rad, seen.eyes_rad)
                servo = VisualServo(params, bench, FrozenMemory(memory))
                grasp = servo.grasp(ctx, first_trial + j, seen, 1)
                rec.update({k: grasp[k] for k in ("aligned", "probes", "explored")},
                           servo_steps=int(grasp["servo_steps"] - grasp["probes"]),
                           memory_size=len(memory))
                if "final_alignment_px" in grasp:
                    rec["final_alignment_px"] = float(grasp["final_alignment_px"])
                if grasp["grasp_touched"]:
                    rec["lifted"] = bool(bench._score_hold(world, name, start)["lifted"])
            ctx.log("heldout", rec)
            records.append(rec)
    return records


def learning_metric_names(marks) -> tuple[str, ...]:
    """None without checkpoints (no held-out evaluation)."""
    if not marks:
        return ()
    return ("learning_gain",) + tuple(
        f"heldout_{what}_after_{m}" for m in marks
        for what in ("servo_steps", "probes", "final_alignment_px", "first_attempt_success"))


def learning_metrics(records, marks) -> dict[str, float]:
    """Per checkpoint: mean servo steps to align (probes excluded; a servo that never aligned
    counts its cap), mean probes, median final alignment error, first-attempt success; and
    `learning_gain`, the relative reduction of the mean servo steps from the first checkpoint
    to the last."""
    nan, out = float("nan"), {}
    if not marks:
        return out
    for m in marks:
        found = [r for r in records if r["checkpoint"] == m and r["found"]]
        done = [r for r in found if "servo_steps" in r]
        final = [r["final_alignment_px"] for r in done if "final_alignment_px" in r]
        out[f"heldout_servo_steps_after_{m}"] = (float(np.mean([r["servo_steps"] for r in done]))
                                                 if done else nan)
        out[f"heldout_probes_after_{m}"] = (float(np.mean([r["probes"] for r in done]))
                                            if done else nan)
        out[f"heldout_final_alignment_px_after_{m}"] = float(np.median(final)) if final else nan
        n = sum(r["checkpoint"] == m for r in records)
        out[f"heldout_first_attempt_success_after_{m}"] = (
            float(sum(r["lifted"] for r in found) / n) if n else nan)
    first = out[f"heldout_servo_steps_after_{marks[0]}"]
    last = out[f"heldout_servo_steps_after_{marks[-1]}"]
    # nothing left to save with no memory (aligned at once) is no gain; no grasp at all, unknown
    out["learning_gain"] = (float(1.0 - last / first) if first > 0
                            else 0.0 if first == 0 and last == 0 else nan)
    return out
