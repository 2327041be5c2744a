"""What a stage class and a product class must offer, checked without running anything.

The config loader checks every stage it resolves (a broken plugin is bad input, before a
simulator opens); `devstages.testing` adds the checks that need a run (metrics finite, products
provided and reloadable, the same seed twice)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

from devstages.core.stage import Stage

_GATE_KEYS = ("min", "max")


ROBOT_NEED_SECTIONS = ("groups", "tips", "cameras", "touch")


def _robot_needs_problems(needs: Any) -> list[str]:
    ok = isinstance(needs, Mapping) and all(
        section in ROBOT_NEED_SECTIONS and isinstance(names, (tuple, list))
        and all(isinstance(n, str) and n for n in names) for section, names in needs.items())
    return [] if ok else [f"'robot_needs' must map {', '.join(ROBOT_NEED_SECTIONS)} to tuples "
                          f"of robot.yaml names, got {needs!r}"]


def stage_contract_problems(cls: Any) -> list[str]:
    """Problems with a stage class, one short text each (empty when it keeps the contract)."""
    if not isinstance(cls, type) or not issubclass(cls, Stage):
        return [f"{_what(cls)} is not a subclass of devstages.core.stage.Stage"]
    problems = []
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name or "/" in name or " " in name:
        problems.append("class attribute 'name' must be a non-empty string without spaces or "
                        f"'/' (it is the default label), got {name!r}")
    if cls.run is Stage.run:
        problems.append("it does not implement run(self, ctx, attempt)")
    for attr in ("requires", "provides"):
        value = getattr(cls, attr, ())
        if not isinstance(value, (tuple, list)) or not all(isinstance(v, str) for v in value):
            problems.append(f"'{attr}' must be a tuple of product names, got {value!r}")
    for attr in ("needs_world", "retry_keeps_learning"):
        if not isinstance(getattr(cls, attr, None), bool):
            problems.append(f"'{attr}' must be True or False")
    problems += _robot_needs_problems(getattr(cls, "robot_needs", {}))
    params_cls = getattr(cls, "Params", None)
    params = None
    if not (isinstance(params_cls, type) and dataclasses.is_dataclass(params_cls)):
        problems.append("'Params' must be a dataclass (fields made with devstages.core.stage."
                        "param)")
    else:
        problems += _params_problems(params_cls)
        if not any("no default" in p for p in problems):
            try:
                params = params_cls()
            except Exception as exc:  # noqa: BLE001 - a plugin's bug, reported in one line
                problems.append(f"Params() raised {type(exc).__name__}: {exc}")
    problems += _gate_problems(getattr(cls, "default_gate", None))
    problems += _topics_problems(getattr(cls, "topics", None))
    if params is not None:
        try:
            metrics = tuple(cls.metric_names(params))
        except NotImplementedError:
            metrics = None
            problems.append("it does not implement the classmethod metric_names(params)")
        except Exception as exc:  # noqa: BLE001
            metrics = None
            problems.append(f"metric_names(Params()) raised {type(exc).__name__}: {exc}")
        if metrics is not None:
            if not metrics or not all(isinstance(m, str) and m for m in metrics):
                problems.append(f"metric_names(Params()) must be metric names, got {metrics!r}")
            elif len(set(metrics)) != len(metrics):
                problems.append("metric_names(Params()) names a metric twice")
            gate = getattr(cls, "default_gate", None) or {}
            if isinstance(gate, Mapping):
                unknown = [m for m in gate if m not in metrics]
                if unknown:
                    problems.append(f"default_gate is on {', '.join(map(str, unknown))}, which "
                                    "metric_names(Params()) does not name")
    return problems


def _topics_problems(topics: Any) -> list[str]:
    """The `topics` table: signal -> fields, each one a schema message_schema can build."""
    from devstages.topic_schema import message_schema

    if not isinstance(topics, Mapping):
        return [f"'topics' must map each logged signal to its fields, got {topics!r}"]
    problems = []
    for signal, fields in topics.items():
        if not isinstance(signal, str) or not signal or signal.startswith("/"):
            problems.append(f"'topics' has signal {signal!r}: a name without a leading '/'")
            continue
        try:
            message_schema(signal, fields)
        except (TypeError, ValueError) as exc:
            problems.append(f"'topics' declares '{signal}' wrongly: {exc}")
    return problems


def _what(obj: Any) -> str:
    return f"class {obj.__qualname__}" if isinstance(obj, type) else \
        f"{type(obj).__name__} {obj!r:.60}"


def _params_problems(params_cls: type) -> list[str]:
    problems = []
    for f in dataclasses.fields(params_cls):
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            problems.append(f"Params field '{f.name}' has no default (every parameter needs "
                            "one: a config may leave it out)")
        if not str(f.metadata.get("help", "")).strip():
            problems.append(f"Params field '{f.name}' has no help (use param(default, "
                            "help=...): devstages stages shows it)")
    return problems


def _gate_problems(gate: Any) -> list[str]:
    if not isinstance(gate, Mapping):
        return [f"default_gate must be a mapping metric -> {{min: x}} / {{max: x}}, got "
                f"{gate!r:.60}"]
    problems = []
    for metric, bound in gate.items():
        if not isinstance(bound, Mapping) or not bound or set(bound) - set(_GATE_KEYS):
            problems.append(f"default_gate['{metric}'] must be {{min: x}}, {{max: x}} or both, "
                            f"got {bound!r:.60}")
            continue
        for key, value in bound.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                problems.append(f"default_gate['{metric}'].{key} must be a finite number, got "
                                f"{value!r}")
    return problems


def product_contract_problems(cls: Any) -> list[str]:
    """A product class: `kind` (str), `save(self, path) -> Path`, classmethod `load(path)`."""
    if not isinstance(cls, type):
        return [f"{_what(cls)} is not a class"]
    problems = []
    if not isinstance(getattr(cls, "kind", None), str) or not cls.kind:
        problems.append("class attribute 'kind' must be a non-empty string")
    if not callable(getattr(cls, "save", None)):
        problems.append("it has no method save(self, path) -> Path")
    load = getattr(cls, "load", None)
    if not callable(load) or getattr(load, "__self__", None) is not cls:
        problems.append("it has no classmethod load(path)")
    return problems
