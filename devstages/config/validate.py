"""Validate a merged, overridden tree completely (keys, types, ranges, stages, gates, products)
into a RunConfig; every problem an InputError naming the file and the key path."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Iterable, Mapping

from devstages.config import dataclass_io
from devstages.config.errors import InputError, did_you_mean, format_path
from devstages.config.model import GateBound, LogConfig, RunConfig, StageEntry
from devstages.config.robot_check import (check_robot_folder, resolve_robot,
                                          robot_fingerprint, robot_needs_problems)
from devstages.config.tree import TOP_LEVEL_KEYS, Tree

STAGE_KEYS = ("stage", "name", "params", "gate", "max_attempts")
GATE_KEYS = ("min", "max")
# a run's name names its folder (runs/<name>-<UTC time>): no path separators, no '..'
MAX_NAME_CHARS = 64
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._-]{0,%d}" % (MAX_NAME_CHARS - 1))
MAX_SEED = 2**32 - 1  # numpy's and pybullet's seeds are 32-bit
MAX_ATTEMPTS = 100


def validate_tree(tree: Tree, path: Path, stage_table: Mapping[str, Any] | None = None,
                  available_products: Iterable[str] = ()) -> RunConfig:
    """The RunConfig of a merged and overridden tree read from `path`, or the first problem."""
    from devstages.sim.scene_config import SceneConfig, scene_problems
    from devstages.stages.registry import stage_table as registered_stages

    data = tree.data
    src = tree.source
    # registered names (built-in, entry points); a 'module:Class' a config names is added as
    # it resolves, so the scheduler (and a sweep's worker) find the same class
    table = dict(stage_table if stage_table is not None else registered_stages())
    name, seed, robot_name = _top_level(data, path, src)
    robot_dir = resolve_robot(robot_name, path, (src(("robot",)), "robot"))
    robot_spec = check_robot_folder(robot_dir)
    scene = dataclass_io.build(SceneConfig, data.get("scene"), ("scene",), src)
    for key, message in scene_problems(scene):
        raise InputError(src(("scene",) + key), format_path(("scene",) + key), message)
    log = dataclass_io.build(LogConfig, data.get("log"), ("log",), src)
    entries, warnings = _stage_entries(data.get("stages"), src, table, scene, robot_spec,
                                       registered=stage_table is None,
                                       available_products=available_products)
    return RunConfig(name=name, seed=seed, robot=robot_name, robot_dir=robot_dir, scene=scene,
                     log=log, stages=tuple(entries), source=path,
                     robot_sha256=robot_fingerprint(robot_dir), stage_table=table,
                     warnings=tuple(warnings))


def _top_level(data: Mapping, path: Path, src) -> tuple[str, int, Any]:
    """The known top-level keys only; name, seed and robot name checked."""
    for key in data:
        if key not in TOP_LEVEL_KEYS:
            raise InputError(src((key,)), str(key), "unknown key" + did_you_mean(str(key),
                                                                                 TOP_LEVEL_KEYS))
    name = data["name"] if "name" in data else safe_name(path.stem)
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise InputError(src(("name",)), "name", f"expected a folder name: 1 to "
                         f"{MAX_NAME_CHARS} letters, digits, '.', '_' or '-', not starting "
                         f"with '.' or '-'; got {_shown(name)}")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise InputError(src(("seed",)), "seed", f"expected an int from 0 to {MAX_SEED}, "
                         f"got {_shown(seed)}")
    return name, seed, data.get("robot", "baltazar")


def safe_name(text: str) -> str:
    """A config file's name made a run name (what NAME_PATTERN allows), for a config that
    gives no `name`."""
    name = re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip(".-")[:MAX_NAME_CHARS]
    return name or "run"


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _stage_entries(raw_stages: Any, src, table: dict, scene, robot_spec, *, registered: bool,
                   available_products: Iterable[str]) -> tuple[list[StageEntry], list[str]]:
    """Each stage entry checked, with its products' order (every required product provided by
    an earlier stage, none provided twice); warnings for retries that only re-measure."""
    if not isinstance(raw_stages, list) or not raw_stages:
        raise InputError(src(("stages",)), "stages", "expected a non-empty list of stages")
    entries: list[StageEntry] = []
    provided = set(available_products)
    provider: dict[str, str] = {}
    warnings: list[str] = []
    for i, item in enumerate(raw_stages):
        entry = _stage_entry(item, i, src, table, scene, robot_spec, registered=registered)
        if entry.label in {e.label for e in entries}:
            raise InputError(src(("stages", i, "name")), format_path(("stages", i, "name")),
                             f"label '{entry.label}' is used twice; give each stage a unique "
                             "'name'")
        cls = _stage_cls(table, entry.stage)
        _check_products(cls, entry, i, src, provided, provider)
        entries.append(entry)
        if entry.max_attempts > 1 and not cls.retry_keeps_learning:
            where = ("stages", i, "max_attempts")
            warnings.append(InputError(src(where), format_path(where), (
                f"stage '{entry.stage}' learns nothing between attempts, so its "
                f"{entry.max_attempts} attempts only re-measure: a second draw at the gate, "
                "not more learning (devstages stages shows which stages keep learning)")).line())
    return entries, warnings


def _check_robot_needs(cls, label: str, base: tuple, src, robot_spec) -> None:
    """The groups, tips, cameras and touch sensors the stage uses are in robot.yaml (before
    its check_params, which may look them up)."""
    for key, message in robot_needs_problems(getattr(cls, "robot_needs", {}), robot_spec):
        raise InputError(str(robot_spec.directory / "robot.yaml"), key,
                         f"{message}; stage '{label}' ({src(base)}: "
                         f"{format_path(base + ('stage',))}) needs it")


def _check_products(cls, entry: StageEntry, i: int, src, provided: set,
                    provider: dict[str, str]) -> None:
    """Stage i's required products are provided earlier; its own are new (both updated)."""
    for need in cls.requires:
        if need not in provided:
            raise InputError(src(("stages", i)), format_path(("stages", i, "stage")),
                             f"stage '{entry.stage}' requires product '{need}', which no "
                             "earlier stage (or --resume folder) provides")
    for product in cls.provides:
        if product in provider:
            raise InputError(src(("stages", i)), format_path(("stages", i, "stage")),
                             f"product '{product}' is already provided by stage "
                             f"'{provider[product]}'")
        provider[product] = entry.label
        provided.add(product)


def _stage_cls(table, name):
    from devstages.stages.registry import stage_class

    return stage_class(name, table)


def _resolve_stage(stage: str, table: dict, src, base: tuple, registered: bool):
    """The class `stage` names (registered or 'package.module:Class'), checked against the
    stage contract; bad input (file: stages[i].stage: why) if it is unknown, does not import or
    breaks the contract. The resolved class goes into `table`. `registered`: `table` is the
    registry's (so a name two packages register is refused), not one a caller gave."""
    from devstages.core.plugins import PluginError, is_class_path
    from devstages.stages.registry import resolve_stage

    where = base + ("stage",)
    try:
        cls, _ = resolve_stage(stage, None if registered else table)
    except KeyError:
        hint = did_you_mean(stage, table)
        raise InputError(src(where), format_path(where), f"unknown stage '{stage}'" + hint
                         + ("" if "did you mean" in hint else
                            " (or name a class as 'package.module:Class')")) from None
    except PluginError as exc:
        raise InputError(src(where), format_path(where), str(exc)) from None
    if is_class_path(stage):
        table[stage] = cls
    return cls


def _stage_entry(item: Any, i: int, src, table: dict, scene, robot, *,
                 registered: bool = True) -> StageEntry:
    base = ("stages", i)
    if not isinstance(item, Mapping):
        raise InputError(src(base), format_path(base),
                         "expected a mapping with 'stage' (and optional name, params, gate, "
                         "max_attempts)")
    for key in item:
        if key not in STAGE_KEYS:
            raise InputError(src(base + (key,)), format_path(base + (key,)),
                             "unknown key" + did_you_mean(str(key), STAGE_KEYS))
    stage = item.get("stage")
    if not isinstance(stage, str):
        raise InputError(src(base), format_path(base + ("stage",)),
                         "required: a registered stage name (devstages stages) or "
                         "'package.module:Class'")
    cls = _resolve_stage(stage, table, src, base, registered)
    # a stage named by its class path is labelled by the class's name unless given one
    label = item.get("name", cls.name if ":" in stage else stage)
    # a label names topics (/<label>/...), plots and products: the run name's rule
    if not isinstance(label, str) or not NAME_PATTERN.fullmatch(label):
        raise InputError(src(base + ("name",)), format_path(base + ("name",)),
                         f"expected a label: 1 to {MAX_NAME_CHARS} letters, digits, '.', '_' "
                         f"or '-', not starting with '.' or '-'; got {_shown(label)}")
    params = dataclass_io.build(cls.Params, item.get("params"), base + ("params",), src)
    _check_robot_needs(cls, label, base, src, robot)
    for key, message in cls.check_params(params, scene, robot):
        where = base + ("params", key)
        raise InputError(src(where), format_path(where), message)
    metrics = set(cls.metric_names(params))
    raw_gate = item.get("gate")
    if raw_gate is None:
        raw_gate = {m: dict(b) for m, b in cls.default_gate.items()}
    if not isinstance(raw_gate, Mapping):
        raise InputError(src(base + ("gate",)), format_path(base + ("gate",)),
                         "expected a mapping of metric: {min: x} or {max: x}")
    if not raw_gate:
        raise InputError(src(base + ("gate",)), format_path(base + ("gate",)),
                         f"stage '{stage}' needs a gate: at least one metric with min or max "
                         f"(metrics: {', '.join(sorted(metrics))})")
    gate = {}
    for metric, bound in raw_gate.items():
        gpath = base + ("gate", metric)
        if metric not in metrics:
            raise InputError(src(gpath), format_path(gpath),
                             f"stage '{stage}' produces no metric '{metric}'"
                             + did_you_mean(str(metric), metrics))
        built = dataclass_io.build(GateBound, bound, gpath, src)
        if built.min is None and built.max is None:
            raise InputError(src(gpath), format_path(gpath), "give min, max or both")
        if built.min is not None and built.max is not None and built.min > built.max:
            raise InputError(src(gpath), format_path(gpath), f"min {built.min:g} is above max "
                             f"{built.max:g}: no value can pass this gate")
        gate[metric] = built
    attempts = item.get("max_attempts", 1)
    if isinstance(attempts, bool) or not isinstance(attempts, int) \
            or not 1 <= attempts <= MAX_ATTEMPTS:
        raise InputError(src(base + ("max_attempts",)), format_path(base + ("max_attempts",)),
                         f"expected an int from 1 to {MAX_ATTEMPTS}, got {_shown(attempts)}")
    return StageEntry(stage=stage, label=label, params=params, gate=gate, max_attempts=attempts)
