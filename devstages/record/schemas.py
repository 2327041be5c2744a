"""JSON Schemas for the log: Foxglove's (vendored from @foxglove/schemas 2.1.0, MIT) and ours,
declared once per topic (a stage declares its topics in its `topics` table, see message_schema)."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

from devstages.topic_schema import (SCALARS, UNDECLARED, message_schema, named,  # noqa: F401
                                    undeclared_schema)

SCHEMA_DIR = Path(__file__).with_name("schemas")


@lru_cache(maxsize=None)
def foxglove_schema(name: str) -> bytes:
    """The JSON Schema text of a Foxglove message type, e.g. 'foxglove.RawImage'."""
    return (SCHEMA_DIR / f"{name}.json").read_bytes()


_NUMBER_OR_NULL = {"type": "number", "description": "absent when not a finite number"}
_NONFINITE = {"type": "string", "description": "nan, inf or -inf when the value is not a finite "
              "number (value is then absent)"}

EVENT_SCHEMA = {
    "title": "devstages.Event",
    "type": "object",
    "properties": {
        "event": {"type": "string", "description": "run_start, stage_start, attempt_start, "
                  "gate, product, stage_end, stage_resumed, run_end"},
        "stage": {"type": "string", "description": "stage label"},
        "stage_name": {"type": "string", "description": "registered stage name"},
        "attempt": {"type": "integer"},
        "passed": {"type": "boolean"},
        "wall_s": {"type": "number"},
        "metrics": {"type": "array", "items": {
            "type": "object", "properties": {"name": {"type": "string"},
                                             "value": _NUMBER_OR_NULL,
                                             "nonfinite": _NONFINITE},
            "required": ["name"], "additionalProperties": False}},
        "gate": {"type": "array", "items": {
            "type": "object", "properties": {
                "metric": {"type": "string"}, "value": _NUMBER_OR_NULL, "nonfinite": _NONFINITE,
                "min": _NUMBER_OR_NULL,
                "max": _NUMBER_OR_NULL, "passed": {"type": "boolean"}},
            "required": ["metric", "passed"], "additionalProperties": False}},
        "detail_json": {"type": "string", "description": "event-specific details as JSON text"},
    },
    "required": ["event"],
    "additionalProperties": False,
}

JOINT_STATE_SCHEMA = {
    "title": "devstages.JointState",
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"},
                                                       "nsec": {"type": "integer"}},
                      "required": ["sec", "nsec"], "additionalProperties": False},
        "groups": {"type": "array", "items": {
            "type": "object", "properties": {
                "name": {"type": "string"},
                "joints": {"type": "array", "items": {"type": "string"}},
                "position": {"type": "array", "items": {"type": "number"},
                             "description": "rad (revolute) or m (prismatic)"}},
            "required": ["name", "joints", "position"], "additionalProperties": False}},
    },
    "required": ["timestamp", "groups"],
    "additionalProperties": False,
}


def schema_bytes(schema: dict) -> bytes:
    return json.dumps(schema, sort_keys=True).encode()


def metrics_schema(title: str, metric_names) -> dict:
    """A stage's /<label>/metrics messages: the attempt and each metric (absent when not a
    finite number; `nonfinite` then names it, e.g. "spread=nan, error_m=inf")."""
    return message_schema(title, {"attempt": "integer",
                                  **{f"{name}?": "number" for name in metric_names},
                                  "nonfinite?": "string"})


def metrics_message(attempt: int, metrics: dict) -> dict:
    """The /<label>/metrics message of metrics in their JSON form (core.gates.json_metric):
    finite ones as fields, the others named in `nonfinite`."""
    message = {"attempt": attempt}
    message.update((k, v) for k, v in metrics.items() if not isinstance(v, str))
    nonfinite = [f"{k}={v}" for k, v in metrics.items() if isinstance(v, str)]
    if nonfinite:
        message["nonfinite"] = ", ".join(nonfinite)
    return message
