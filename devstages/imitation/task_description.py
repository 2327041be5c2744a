"""The product of `observe_task`: each demonstrated task as objects and key points.

D5.2 section 4.3: the task "is codified by having objects with their physical properties (shape and
color) and their spatial relations"; "in case the demonstrator has made a movement and there is
no difference in the ordering of objects, the robot will mimic the absolute spatial positions".
So every key point after the first is a step of kind `relational` (some relation changed) or
`absolute` (only distances changed: its `absolute_m` gives where the moved objects went). The
relations are written from both points of view; positions are in the robot's world frame
(metres, +x ahead of the robot, +y its left), from its own eyes and kinematics.

File format (JSON, `task_description.json`):
{"kind": "task_description", "version": 1, "demonstrations": [
  {"viewers": {"robot": yaw_rad, "demonstrator": yaw_rad}, "margin_m": ..., "frames": N,
   "objects": [{"name": "red sphere", "colour": "red", "shape": "sphere", "track": 0}, ...],
   "task_points": [{"index": 0, "frame": 12, "time_s": 1.2, "step": "initial",
                    "moved": [], "positions_m": {"red sphere": [x, y, z]},
                    "relations": {"demonstrator": [["red sphere", "left of", "green box"], ...],
                                  "robot": [...]},
                    "absolute_m": {"red sphere": {"robot": [x, y],
                                                  "demonstrator": [lateral, depth]}}}]}],
 "truth": [one record per demonstration, `demo_truth.demonstration_truth`]}

`truth` is GROUND TRUTH, recorded beside the description by the stage that watched: what the
demonstrator truly did, for scoring an imitation only (never an input to the robot; the
truth-access test holds every read of an attribute named `truth` to scoring and trial set-up
functions). A description without it cannot be scored against the demonstration.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

FORMAT_VERSION = 1
INITIAL, RELATIONAL, ABSOLUTE = "initial", "relational", "absolute"


@dataclass
class TaskDescription:
    kind = "task_description"
    demonstrations: list[dict] = field(default_factory=list)
    truth: list[dict] = field(default_factory=list)  # GROUND TRUTH, scoring only

    def save(self, path: Path) -> Path:
        path = Path(path)
        if path.suffix != ".json":
            path = path.with_suffix(".json")
        # (the fields as a dict: what is saved is not read here, the truth neither)
        fields = {k: v for k, v in asdict(self).items() if v or k == "demonstrations"}
        data = {"kind": self.kind, "version": FORMAT_VERSION, **fields}
        path.write_text(json.dumps(data, indent=1, sort_keys=True))
        return path

    @classmethod
    def load(cls, path: Path) -> "TaskDescription":
        data = json.loads(Path(path).read_text())
        if data.get("kind") != cls.kind:
            raise ValueError(f"{path}: not a task description (kind {data.get('kind')!r})")
        return cls(list(data["demonstrations"]), list(data.get("truth", [])))

    def lines(self, demonstration: int = 0, viewer: str = "demonstrator") -> list[str]:
        """One line per key point: its step kind and relations from `viewer`."""
        demo = self.demonstrations[demonstration]
        out = []
        for point in demo["task_points"]:
            rel = "; ".join(relation_text(r) for r in point["relations"][viewer]
                            if r[1] in ("left of", "between"))
            out.append(f"{point['index']} ({point['step']}, frame {point['frame']}): {rel}")
        return out


def relation_text(relation: list) -> str:
    subject, name, *objects = relation
    if name == "between":
        return f"{subject} between {objects[0]} and {objects[1]}"
    return f"{subject} {name} {objects[0]}"
