"""Build frozen parameter dataclasses from YAML mappings, with complete checking, and back.

Supported field types: bool, int, float, str, tuple[T, ...] of those, nested frozen dataclasses,
tuple[Dataclass, ...] and `X | None`. Field metadata (from `devstages.core.stage.param`) gives
min, max and choices.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Any, Callable, Mapping

from devstages.config.errors import InputError, did_you_mean, format_path

# Where a key path came from: path tuple -> file name (the loader fills it; "--set" for overrides).
Provenance = Callable[[tuple], str]


def _optional_inner(tp):
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(tp)) == 2:
            return args[0], True
    return tp, False


def type_name(tp) -> str:
    """A short, user-facing name of a field type (for messages and `devstages stages`)."""
    inner, optional = _optional_inner(tp)
    if optional:
        return f"{type_name(inner)} or null"
    if typing.get_origin(inner) is tuple:
        args = typing.get_args(inner)
        return f"list of {type_name(args[0])}"
    if dataclasses.is_dataclass(inner):
        return "mapping"
    return {bool: "bool", int: "int", float: "number", str: "string"}.get(inner, str(inner))


def field_types(cls) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def build(cls, data: Any, path: tuple, source: Provenance) -> Any:
    """An instance of dataclass `cls` from `data` (a mapping or None for all defaults)."""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise InputError(source(path), format_path(path),
                         f"expected a mapping, got {_describe(data)}")
    hints = field_types(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in data:
        if key not in fields:
            raise InputError(source(path + (key,)), format_path(path + (key,)),
                             "unknown key" + did_you_mean(str(key), fields))
    values = {}
    for name, field in fields.items():
        if name in data:
            values[name] = convert(hints[name], data[name], path + (name,), source,
                                   field.metadata)
        elif field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING:
            raise InputError(source(path), format_path(path + (name,)), "required key is missing")
    return cls(**values)


def convert(tp, value: Any, path: tuple, source: Provenance, meta: Mapping | None = None) -> Any:
    """Check `value` against type `tp` and the field metadata; return the typed value."""
    meta = meta or {}
    inner, optional = _optional_inner(tp)
    where = (source(path), format_path(path))
    if value is None:
        if optional:
            return None
        raise InputError(*where, f"expected {type_name(tp)}, got null")
    if dataclasses.is_dataclass(inner):
        return build(inner, value, path, source)
    if typing.get_origin(inner) is tuple:
        if not isinstance(value, (list, tuple)):
            raise InputError(*where, f"expected {type_name(inner)}, got {_describe(value)}")
        item_type = typing.get_args(inner)[0]
        return tuple(convert(item_type, item, path + (i,), source, meta)
                     for i, item in enumerate(value))
    if inner is bool:
        if not isinstance(value, bool):
            raise InputError(*where, f"expected bool (true/false), got {_describe(value)}")
        return value
    if inner is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(*where, f"expected int, got {_describe(value)}")
        _check_range(value, meta, where)
        return value
    if inner is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(*where, f"expected number, got {_describe(value)}")
        if not math.isfinite(value):
            raise InputError(*where, f"expected a finite number, got {value}")
        _check_range(value, meta, where)
        return float(value)
    if inner is str:
        if not isinstance(value, str):
            raise InputError(*where, f"expected string, got {_describe(value)}")
        choices = meta.get("choices")
        if choices and value not in choices:
            raise InputError(*where, f"'{value}' is not one of: "
                             f"{', '.join(map(str, choices))}")
        return value
    raise TypeError(f"unsupported parameter type {tp!r} at {format_path(path)}")


def _check_range(value, meta, where) -> None:
    lo, hi = meta.get("min"), meta.get("max")
    if lo is not None and value < lo:
        raise InputError(*where, f"{value} is below the minimum {lo}")
    if hi is not None and value > hi:
        raise InputError(*where, f"{value} is above the maximum {hi}")
    choices = meta.get("choices")
    if choices and value not in choices:
        raise InputError(*where, f"{value} is not one of: {', '.join(map(str, choices))}")


def _describe(value: Any) -> str:
    if isinstance(value, bool):
        return f"bool {str(value).lower()}"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, str):
        return f"string '{value}'"
    return f"{type(value).__name__} {value!r}"


def to_plain(obj: Any) -> Any:
    """Dataclasses and tuples -> dicts and lists that YAML and JSON can hold."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_plain(x) for x in obj]
    if isinstance(obj, Mapping):
        return {str(k): to_plain(v) for k, v in obj.items()}
    return obj


def describe_fields(cls) -> list[dict]:
    """Rows for `devstages stages`: name, type, default, unit, range, help."""
    hints = field_types(cls)
    rows = []
    for f in dataclasses.fields(cls):
        default = f.default
        if default is dataclasses.MISSING and f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        rows.append({
            "name": f.name, "type": type_name(hints[f.name]), "default": to_plain(default),
            "unit": f.metadata.get("unit", ""), "min": f.metadata.get("min"),
            "max": f.metadata.get("max"), "choices": f.metadata.get("choices"),
            "help": f.metadata.get("help", ""),
        })
    return rows
