"""JSON Schemas for the log: Foxglove's (vendored from @foxglove/schemas 2.1.0, MIT) and ours,
declared once per topic (a stage declares its topics in its `topics` table, see message_schema)."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

SCHEMA_DIR = Path(__file__).with_name("schemas")


@lru_cache(maxsize=None)
def foxglove_schema(name: str) -> bytes:
    """The JSON Schema text of a Foxglove message type, e.g. 'foxglove.RawImage'."""
    return (SCHEMA_DIR / f"{name}.json").read_bytes()


SCALARS = ("number", "integer", "string", "boolean")


def message_schema(title: str, fields: Mapping[str, Any]) -> dict:
    """The JSON Schema of a topic's messages from its declaration: a mapping of field name to
    "number" | "integer" | "string" | "boolean", a nested mapping (an object) or a one-item list
    (an array of that item). A name ending in "?" is optional: the value may be absent (not
    computed, or not a finite number). Every object is closed (no other fields), so a message
    that carries a field its declaration lacks fails validation."""
    schema = _object(fields, title)
    schema["title"] = title
    return schema


def _object(fields: Mapping[str, Any], where: str) -> dict:
    if not isinstance(fields, Mapping):
        raise TypeError(f"{where}: an object is declared as a mapping of fields, got "
                        f"{fields!r}")
    properties, required = {}, []
    for key, spec in fields.items():
        name = key[:-1] if key.endswith("?") else key
        if not name or name in properties:
            raise ValueError(f"{where}: field {key!r} is empty or declared twice")
        properties[name] = _field(spec, f"{where}.{name}")
        if not key.endswith("?"):
            required.append(name)
    schema = {"type": "object", "properties": properties, "additionalProperties": False}
    if required:
        schema["required"] = required
    return schema


def _field(spec: Any, where: str) -> dict:
    if isinstance(spec, str):
        if spec not in SCALARS:
            raise ValueError(f"{where}: type {spec!r} is not one of {', '.join(SCALARS)}")
        return {"type": spec}
    if isinstance(spec, Mapping):
        return _object(spec, where)
    if isinstance(spec, list) and len(spec) == 1 and not isinstance(spec[0], list):
        return {"type": "array", "items": _field(spec[0], where + "[]")}
    raise TypeError(f"{where}: declare a type name, a mapping or a one-item list of a type name "
                    f"or mapping (viewers cannot show a list of lists), got {spec!r}")


def named(mapping: Mapping[str, Any], value_field: str | None = None) -> list[dict]:
    """Objects keyed by a name as a list of {name, ...}: a declared schema has fixed fields, and
    object or link names are data. A dict value is spread into its item, any other value goes
    under `value_field`."""
    if value_field is None:
        return [{"name": str(k), **v} for k, v in mapping.items()]
    return [{"name": str(k), value_field: v} for k, v in mapping.items()]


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
                                             "value": _NUMBER_OR_NULL},
            "required": ["name"], "additionalProperties": False}},
        "gate": {"type": "array", "items": {
            "type": "object", "properties": {
                "metric": {"type": "string"}, "value": _NUMBER_OR_NULL, "min": _NUMBER_OR_NULL,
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
    finite number)."""
    return message_schema(title, {"attempt": "integer",
                                  **{f"{name}?": "number" for name in metric_names}})
