"""JSON Schemas for the log: Foxglove's (vendored from @foxglove/schemas 2.1.0, MIT) and ours."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

SCHEMA_DIR = Path(__file__).with_name("schemas")


@lru_cache(maxsize=None)
def foxglove_schema(name: str) -> bytes:
    """The JSON Schema text of a Foxglove message type, e.g. 'foxglove.RawImage'."""
    return (SCHEMA_DIR / f"{name}.json").read_bytes()


def infer_schema(title: str, message: Any) -> dict:
    """A JSON Schema describing `message` (the first one on a channel) so viewers know its fields.

    Numbers are typed "number" (an int today may be a float tomorrow); nulls allow anything.
    """
    schema = _infer(message)
    schema["title"] = title
    return schema


def _infer(value: Any) -> dict:
    schema = _infer_open(value)
    return schema if schema is not None else {"type": "number"}


def _infer_open(value: Any) -> dict | None:
    """None where nothing can be known yet (an empty list's items)."""
    if isinstance(value, bool):
        return {"type": "boolean"}
    if isinstance(value, (int, float)):
        return {"type": "number"}
    if isinstance(value, str):
        return {"type": "string"}
    if isinstance(value, dict):
        return {"type": "object",
                "properties": {str(k): _infer(v) for k, v in value.items() if v is not None}}
    if isinstance(value, (list, tuple)):
        # Foxglove's parser needs a scalar or object item type: the items' schemas are merged
        # (objects: every field seen; lists: the first non-empty); an empty list is typed as
        # numbers, vacuously. A list of lists cannot be described (log objects instead).
        items = None
        for v in value:
            if v is not None:
                items = _merge(items, _infer_open(v))
        return {"type": "array", "items": items if items is not None else {"type": "number"}}
    return {}


def _merge(a: dict | None, b: dict | None) -> dict | None:
    if a is None:
        return b
    if b is None:
        return a
    if a.get("type") == b.get("type") == "object":
        props = dict(a["properties"])
        for k, v in b["properties"].items():
            props[k] = _merge(props.get(k), v)
        return {"type": "object", "properties": props}
    if a.get("type") == b.get("type") == "array":
        vacuous = {"type": "number"}
        items = b["items"] if a["items"] == vacuous else a["items"]
        if a["items"] != vacuous and b["items"] != vacuous:
            items = _merge(a["items"], b["items"])
        return {"type": "array", "items": items}
    return a


_NUMBER_OR_NULL = {"type": "number", "description": "absent when not a finite number"}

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
                                             "value": _NUMBER_OR_NULL}}},
        "gate": {"type": "array", "items": {
            "type": "object", "properties": {
                "metric": {"type": "string"}, "value": _NUMBER_OR_NULL, "min": _NUMBER_OR_NULL,
                "max": _NUMBER_OR_NULL, "passed": {"type": "boolean"}}}},
        "detail_json": {"type": "string", "description": "event-specific details as JSON text"},
    },
    "required": ["event"],
}

JOINT_STATE_SCHEMA = {
    "title": "devstages.JointState",
    "type": "object",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"},
                                                       "nsec": {"type": "integer"}}},
        "groups": {"type": "array", "items": {
            "type": "object", "properties": {
                "name": {"type": "string"},
                "joints": {"type": "array", "items": {"type": "string"}},
                "position": {"type": "array", "items": {"type": "number"},
                             "description": "rad (revolute) or m (prismatic)"}}}},
    },
    "required": ["timestamp", "groups"],
}


def schema_bytes(schema: dict) -> bytes:
    return json.dumps(schema, sort_keys=True).encode()
