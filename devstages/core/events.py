"""The run's event messages on /run/events (stage started, attempt, gate, product, ...), as
written by the scheduler and read by replay and the HTML report."""

from __future__ import annotations

import json


def encode_event(name: str, *, metrics: dict | None = None, gate: dict | None = None,
                 detail: dict | None = None, **fields) -> dict:
    """An event message whose every object has fixed properties (Foxglove's JSON-schema parser
    rejects free-form objects): metrics and gate as lists, details as JSON text."""
    message = {"event": name, **fields}
    if metrics is not None:
        message["metrics"] = [{"name": k, "value": v} for k, v in metrics.items()]
    if gate is not None:
        message["gate"] = [{"metric": k, **d} for k, d in gate.items()]
    if detail is not None:
        message["detail_json"] = json.dumps(detail, sort_keys=True, default=str)
    return message


def decode_event(message: dict) -> dict:
    """The inverse of encode_event, for readers."""
    out = dict(message)
    out["metrics"] = {m["name"]: m["value"] for m in message.get("metrics", [])}
    out["gate"] = {g["metric"]: {k: v for k, v in g.items() if k != "metric"}
                   for g in message.get("gate", [])}
    out["detail"] = json.loads(message.get("detail_json", "{}"))
    return out
