"""What a stage's `topics` table means: the JSON Schema of each declared signal, and `named()`
to log things keyed by a name (objects, eyes, touch pads) as the lists of `{name, ...}` a
declared schema can describe. A leaf (no devstages imports), so the stages and skills that log
use it without depending on the recording layer."""

from __future__ import annotations

from typing import Any, Mapping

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


UNDECLARED = "not declared in the stage's topics table: any JSON object"


def undeclared_schema(title: str) -> dict:
    """The open schema of a signal a stage logs without declaring it (a stage written before
    stages declared their topics keeps working; its topic still has one channel)."""
    return {"title": title, "type": "object", "description": UNDECLARED}


def named(mapping: Mapping[str, Any], value_field: str | None = None) -> list[dict]:
    """Objects keyed by a name as a list of {name, ...}: a declared schema has fixed fields, and
    object or link names are data. A dict value is spread into its item, any other value goes
    under `value_field`."""
    if value_field is None:
        return [{"name": str(k), **v} for k, v in mapping.items()]
    return [{"name": str(k), value_field: v} for k, v in mapping.items()]
