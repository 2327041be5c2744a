"""The runs of a sweep: every combination of grid values and seeds, each validated (by the same
loader as `run --set`) before anything runs, each a self-contained resolved config."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import yaml

from devstages.config.errors import InputError
from devstages.config.loader import load_config, parse_override
from devstages.config.validate import MAX_SEED

MAX_SEEDS = 1000  # --seeds
MAX_POINTS = 1000  # grid points (each is validated before anything runs)
MAX_RUNS = 10000  # grid points x seeds


@dataclass(frozen=True)
class GridAxis:
    key: str  # a --set path, e.g. stages.vergence.params.trials
    values: tuple[Any, ...]


@dataclass(frozen=True)
class RunSpec:
    run_id: str  # the run's folder name under runs/
    point_index: int
    point: dict  # grid key -> value, in --grid order
    seed: int
    config_yaml: str  # the resolved config, every default filled in
    robot_name: str  # the robot folder's name the config refers to
    robot_dir: Path
    overrides: tuple[str, ...] = field(default=())

    @property
    def config_sha256(self) -> str:
        return hashlib.sha256(self.config_yaml.encode()).hexdigest()


@dataclass
class SweepPlan:
    config_file: Path
    config_name: str
    axes: tuple[GridAxis, ...]
    seeds: tuple[int, ...]
    runs: list[RunSpec]
    warnings: list[str]

    @property
    def points(self) -> list[dict]:
        seen, out = set(), []
        for run in self.runs:
            if run.point_index not in seen:
                seen.add(run.point_index)
                out.append(run.point)
        return out


def parse_grid(text: str) -> GridAxis:
    """'stages.vergence.params.trials=5,10' -> GridAxis(key, (5, 10)); values are YAML (a
    flow list, so '[1, 2],[3, 4]' gives two lists)."""
    if "=" not in text:
        raise InputError("--grid", text, "expected KEY.PATH=v1,v2,...")
    key, _, raw = text.partition("=")
    parse_override(f"{key}=0")  # the same key checks as --set
    if key.strip() == "seed":
        raise InputError("--grid", "seed", "seeds are swept by --seeds N (the config's seed and "
                         "the N-1 after it)")
    try:
        values = yaml.safe_load(f"[{raw}]")
    except yaml.YAMLError:
        raise InputError("--grid", key, f"cannot parse values {raw!r} as YAML") from None
    if not raw.strip() or not values:
        raise InputError("--grid", key, "expected at least one value: KEY.PATH=v1,v2,...")
    if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
        raise InputError("--grid", key, "a value is listed twice")
    return GridAxis(key=key.strip(), values=tuple(values))


def _value_text(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"))


def _run_ids(axes: Sequence[GridAxis], points: list[tuple], seeds: Sequence[int]) -> list[str]:
    short = [a.key.rsplit(".", 1)[-1] for a in axes]
    names = short if len(set(short)) == len(short) else [a.key for a in axes]
    ids = []
    for point in points:
        label = "_".join(f"{n}={_value_text(v)}" for n, v in zip(names, point))
        label = re.sub(r"[^A-Za-z0-9._=+-]", "", label)
        if len(label) > 80:
            label = label[:60] + "-" + hashlib.sha1(label.encode()).hexdigest()[:8]
        ids.append(label)
    return ids


def build_plan(config: Path, seeds: int, grid: Sequence[str] = (),
               overrides: Sequence[str] = ()) -> SweepPlan:
    """Validate every grid point (as `run --set` would) and list the runs."""
    if not 1 <= seeds <= MAX_SEEDS:
        raise InputError("--seeds", "", f"expected 1 to {MAX_SEEDS}, got {seeds}")
    axes = tuple(parse_grid(g) for g in grid)
    points_n = math.prod(len(a.values) for a in axes)
    if points_n > MAX_POINTS or points_n * seeds > MAX_RUNS:
        raise InputError("--grid", "", f"{points_n} grid point(s) x {seeds} seed(s) = "
                         f"{points_n * seeds} runs; a sweep has at most {MAX_POINTS} points "
                         f"and {MAX_RUNS} runs")
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise InputError("--grid", next(k for k in keys if keys.count(k) > 1),
                         "the same key is given twice")
    set_keys = {o.partition("=")[0].strip() for o in overrides}
    for key in keys:
        if key in set_keys:
            raise InputError("--grid", key, "is also given by --set; the grid's values would "
                             "replace it: drop one")
    base = load_config(config, overrides)
    if base.seed + seeds - 1 > MAX_SEED:
        raise InputError("--seeds", "", f"seeds {base.seed} to {base.seed + seeds - 1} go past "
                         f"the largest seed {MAX_SEED}")
    seed_list = tuple(base.seed + k for k in range(seeds))
    points = list(itertools.product(*(a.values for a in axes)))
    ids = _run_ids(axes, points, seed_list)
    runs, warnings = [], list(base.warnings)
    for index, (point, point_id) in enumerate(zip(points, ids)):
        grid_over = [f"{a.key}={_value_text(v)}" for a, v in zip(axes, point)]
        over = tuple(overrides) + tuple(grid_over)
        try:  # once per point: nothing the loader checks depends on the seed
            cfg = load_config(config, over + (f"seed={seed_list[0]}",))
        except InputError as exc:
            if grid_over and exc.source == "--set":  # the base config loaded: a grid value
                shown = ", ".join(f"{a.key}={_value_text(v)}" for a, v in zip(axes, point))
                raise InputError("--grid", exc.key_path, f"{exc.message} (at {shown})") \
                    from None
            raise
        warnings += [w for w in cfg.warnings if w not in warnings]
        plain = cfg.plain()
        plain["robot"] = cfg.robot_dir.name  # the task ships the robot folder by this name
        for seed in seed_list:
            plain["seed"] = seed
            run_id = f"{point_id}-seed{seed}" if point_id else f"seed{seed}"
            runs.append(RunSpec(run_id=run_id, point_index=index,
                                point={a.key: v for a, v in zip(axes, point)}, seed=seed,
                                config_yaml=yaml.safe_dump(plain, sort_keys=False),
                                robot_name=cfg.robot_dir.name, robot_dir=cfg.robot_dir,
                                overrides=over + (f"seed={seed}",)))
    return SweepPlan(config_file=Path(config), config_name=base.name, axes=axes,
                     seeds=seed_list, runs=runs, warnings=warnings)
