"""The run's event messages on /run/events (stage started, attempt, gate, product, ...), as
written by the scheduler and read by replay and the HTML report."""

from __future__ import annotations

import json

from devstages.core.gates import is_metric, metric_value


def encode_event(name: str, *, metrics: dict | None = None, gate: dict | None = None,
                 detail: dict | None = None, **fields) -> dict:
    """An event message whose every object has fixed properties (Foxglove's JSON-schema parser
    rejects free-form objects): metrics and gate as lists, details as JSON text."""
    message = {"event": name, **fields}
    if metrics is not None:
        message["metrics"] = [{"name": k, **_value_fields(v)} for k, v in metrics.items()]
    if gate is not None:
        message["gate"] = [{"metric": k, **d, **_value_fields(d.get("value"))}
                           for k, d in gate.items()]
    if detail is not None:
        message["detail_json"] = json.dumps(detail, sort_keys=True, default=str)
    return message


def _value_fields(value) -> dict:
    """A metric's JSON form (core.gates.json_metric) as the schema's fixed fields: a number as
    `value`, "nan"/"inf"/"-inf" as `nonfinite` (the number fields hold numbers only)."""
    if isinstance(value, str):
        return {"value": None, "nonfinite": value}
    return {"value": value}


# the scalar fields of EVENT_SCHEMA (record/schemas.py) and their Python types
_FIELD_TYPES = {"stage": str, "stage_name": str, "attempt": int, "passed": bool,
                "wall_s": (int, float)}


class EventShapeError(ValueError):
    """A /run/events message that is not of the shape encode_event writes."""


def _stored(item: dict):
    """An item's metric in its JSON form: the number, its nonfinite text, or "nan"."""
    value = item.get("value")
    if value is None and item.get("nonfinite") is not None:
        value = item["nonfinite"]
    if not is_metric(value):
        raise EventShapeError(f"metric value {value!r} is not a number")
    return "nan" if value is None else (value if isinstance(value, str)
                                        else metric_value(value))


def decode_event(message: dict) -> dict:
    """The inverse of encode_event, for readers: metric values in their JSON form (a number,
    or "nan", "inf", "-inf"). EventShapeError for a message of another shape."""
    if not isinstance(message, dict) or not isinstance(message.get("event"), str):
        raise EventShapeError("not an event (no 'event' name)")
    for key, kind in _FIELD_TYPES.items():
        if key in message and not isinstance(message[key], kind):
            raise EventShapeError(f"'{key}' is a {type(message[key]).__name__}")
    metrics, gate = message.get("metrics", []), message.get("gate", [])
    if not (isinstance(metrics, list) and all(isinstance(m, dict) and isinstance(
            m.get("name"), str) for m in metrics)):
        raise EventShapeError("'metrics' is not a list of {name, value}")
    if not (isinstance(gate, list) and all(isinstance(g, dict) and isinstance(
            g.get("metric"), str) for g in gate)):
        raise EventShapeError("'gate' is not a list of {metric, value, min, max, passed}")
    out = dict(message)
    out["metrics"] = {m["name"]: _stored(m) for m in metrics}
    out["gate"] = {g["metric"]: {**{k: v for k, v in g.items()
                                    if k not in ("metric", "nonfinite")}, "value": _stored(g)}
                   for g in gate}
    try:
        detail = json.loads(message.get("detail_json", "{}"))
    except (TypeError, ValueError):
        raise EventShapeError("'detail_json' is not JSON text") from None
    if not isinstance(detail, dict):
        raise EventShapeError("'detail_json' is not a JSON object")
    out["detail"] = detail
    return out
