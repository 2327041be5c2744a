"""Test a stage as devstages tests its own: through the real config loader and scheduler.

    from devstages.testing import check_stage, run_stage

    def test_my_stage_keeps_the_contract(tmp_path):
        check_stage(MyStage, tmp_path, params={"trials": 3},
                    scene={"image": {"width_px": 64, "height_px": 48}},
                    gate={"trials": {"min": 0}})

`run_stage` writes a one-stage curriculum, validates it with `load_config` (everything
`devstages validate` checks) and runs it with the `Scheduler` (the run folder has its run.mcap,
summary.json, products/ and plots/). `check_stage` runs it twice with one seed and raises an
AssertionError listing every broken rule of the stage contract (docs/writing-a-stage.md):

- the class: a `Stage` subclass with a `name`, `Params` whose every field has a default and
  help (`param(default, help=...)`), plain-data defaults, `metric_names`, a default gate only on
  its own metrics, `requires` / `provides` tuples;
- the run: every metric of `metric_names(params)` returned as a finite float, the gate given
  (or the default one) passed, exactly the declared products provided, each of the registered
  type for its name (docs/products.md) and reloadable (`load(save(p))` saves the same bytes);
- determinism: the same seed gives the same metrics and byte-identical product files;
- the log (where the `jsonschema` package is installed): each topic on one channel and every
  message valid under the schema its topic declares (`Stage.topics`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from devstages.core.gates import metric_value

__all__ = ["StageRun", "StageCheck", "run_stage", "run_single_stage", "check_stage",
           "contract_problems"]


@dataclass
class StageRun:
    """One run of one stage: its last attempt's metrics, its products, the run summary."""

    metrics: dict[str, float]
    products: dict[str, Any]
    passed: bool
    summary: dict
    out_dir: Path   # the run folder (summary.json, run.mcap, products/, plots/)

    @property
    def record(self) -> dict:
        """The stage's entry in summary.json (metrics, gate, attempts, products, ...)."""
        return self.summary["stages"][0]

    def product_file(self, name: str) -> Path:
        return self.out_dir / self.record["products"][name]


@dataclass
class StageCheck:
    runs: list[StageRun]
    problems: list[str] = field(default_factory=list)


def _stage_reference(stage: Any) -> tuple[str, dict | None]:
    """The `stage:` text for the config and the table that resolves it."""
    if isinstance(stage, str):
        return stage, None
    from devstages.stages.registry import stage_table

    name = f"{stage.__module__}:{stage.__qualname__}"
    return name, {**stage_table(), name: stage}


def run_stage(stage: Any, out_dir: Path, params: dict | None = None, *,
              robot: str = "baltazar", scene: dict | None = None, seed: int = 0,
              products: dict | None = None, max_attempts: int = 1, gate: dict | None = None,
              log: dict | None = None, name: str | None = None) -> StageRun:
    """Run one stage (a class, a registered name or 'package.module:Class') as a one-stage
    curriculum in `out_dir`. `products` stand in for earlier stages' (a test can hand a stage
    a synthetic product); `robot` is a robot folder name or path; `scene`, `log`, `gate` and
    `params` are what a config would say (YAML-like plain data)."""
    from devstages.config.loader import load_config
    from devstages.core.progress import Progress
    from devstages.core.scheduler import Scheduler

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    reference, table = _stage_reference(stage)
    entry: dict = {"stage": reference, "params": params or {}, "max_attempts": max_attempts}
    if name is not None:
        entry["name"] = name
    if gate is not None:
        entry["gate"] = gate
    label = name or getattr(stage, "name", None) or str(reference).rpartition(":")[2]
    config = {"name": f"test-{label}", "seed": seed, "robot": str(robot), "scene": scene or {},
              "log": log or {"image_hz": 0.0, "state_hz": 5.0, "tf_hz": 0.0},
              "stages": [entry]}
    config_path = out_dir / "test-config.yaml"
    config_path.write_text(yaml.safe_dump(config, sort_keys=False))
    cfg = load_config(config_path, stage_table=table,
                      available_products=(products or {}).keys())
    scheduler = Scheduler(cfg, out_dir / "run", progress=Progress(quiet=True),
                          initial_products=products)
    summary = scheduler.run()
    record = summary["stages"][0]
    metrics = {k: metric_value(v) for k, v in record["metrics"].items()}
    provided = {k: v for k, v in scheduler.products.items() if k not in (products or {})}
    return StageRun(metrics=metrics, products=provided, passed=bool(record["passed"]),
                    summary=summary, out_dir=out_dir / "run")


def run_single_stage(stage: Any, params: dict | None = None, *, out_dir: Path,
                     products: dict | None = None, **options: Any) -> StageRun:
    """`run_stage` with the stage's params second; the result's `products` also holds the
    products given (a test reads a synthetic product back beside what the stage provided)."""
    run = run_stage(stage, out_dir, params, products=products, **options)
    run.products = {**(products or {}), **run.products}
    return run


# the older name of the result
SingleStageResult = StageRun


def contract_problems(stage_cls: type) -> list[str]:
    """What the class itself breaks (no run): see devstages.core.contract, plus plain-data
    parameter defaults (they are written into config.yaml)."""
    from devstages.config.dataclass_io import to_plain
    from devstages.core.contract import stage_contract_problems

    problems = stage_contract_problems(stage_cls)
    if not problems:
        try:
            json.dumps(to_plain(stage_cls.Params()), allow_nan=False)
        except (TypeError, ValueError) as exc:
            problems.append(f"Params() defaults are not plain data (config.yaml): {exc}")
    return problems


def check_stage(stage: Any, out_dir: Path, params: dict | None = None, *,
                robot: str = "baltazar", scene: dict | None = None, seed: int = 0,
                products: dict | None = None, gate: dict | None = None,
                max_attempts: int = 1, log: dict | None = None) -> StageCheck:
    """Check `stage` against the contract: statically, then by running it twice with `seed`
    (the keyword arguments are run_stage's). Raises AssertionError listing every problem;
    returns the two runs for further assertions. Give a `gate` that tiny test sizes pass
    (the check is about the contract, a stage's own tests about its performance)."""
    from devstages.config.dataclass_io import build
    from devstages.stages.registry import stage_class

    cls = stage_class(stage) if isinstance(stage, str) else stage
    problems = contract_problems(cls)
    if problems:
        raise AssertionError(_problem_text(cls, problems))
    from devstages.core.scheduler import StageDefect

    runs = []
    for i in (1, 2):
        try:
            runs.append(run_stage(stage, Path(out_dir) / f"same-seed-{i}", params, robot=robot,
                                  scene=scene, seed=seed, products=products, gate=gate,
                                  max_attempts=max_attempts, log=log))
        except StageDefect as exc:  # the scheduler's own contract checks (a crash in a run)
            raise AssertionError(_problem_text(cls, [str(exc)])) from None
    first, second = runs
    resolved = build(cls.Params, params, ("params",), lambda path: "params")
    declared = tuple(cls.metric_names(resolved))
    for metric in declared:
        value = first.metrics.get(metric)
        if value is None:
            problems.append(f"metric '{metric}' was not returned")
        elif not (isinstance(value, float) and math.isfinite(value)):
            problems.append(f"metric '{metric}' = {value!r} is not a finite number")
    extra = sorted(set(first.metrics) - set(declared))
    if extra:
        problems.append(f"run() returned metrics metric_names does not declare: {extra}")
    if not first.passed:
        problems.append("the stage did not pass its gate ("
                        + "; ".join(f"{m} = {d['value']}" for m, d in first.record["gate"].items()
                                    if not d["passed"])
                        + "), so its products were not saved: give check_stage a gate these "
                        "test sizes pass")
    else:
        problems += _product_problems(cls, first)
    problems += _log_problems(cls, first)
    if first.metrics != second.metrics:
        differ = sorted(m for m in first.metrics if first.metrics[m] != second.metrics.get(m))
        problems.append(f"the same seed gave different metrics: {differ}")
    elif first.passed and second.passed:
        for name in cls.provides:
            if first.product_file(name).read_bytes() != second.product_file(name).read_bytes():
                problems.append(f"the same seed gave different product files for '{name}'")
    if problems:
        raise AssertionError(_problem_text(cls, problems))
    return StageCheck(runs=runs, problems=problems)


def _log_problems(cls: type, run: StageRun) -> list[str]:
    """Every message of the run's log valid under the schema its topic declares, one channel a
    topic, and every signal declared once a stage has a `topics` table (a stage without one,
    written before stages declared their topics, is warned, not failed). Checked where the
    `jsonschema` package is installed (the `test` extra)."""
    try:
        import jsonschema  # noqa: F401
    except ImportError:
        return []
    from devstages.record.validate import validate_log

    check = validate_log(run.out_dir / "run.mcap")
    problems = [f"the log does not keep its declared schemas: {p}" for p in check.problems]
    if check.undeclared and getattr(cls, "topics", None):
        problems.append(f"signals logged but not declared in `topics`: {check.undeclared}")
    elif check.undeclared:
        import warnings

        warnings.warn(f"{cls.__name__} declares no `topics`: {check.undeclared} were logged "
                      "with an open schema (docs/writing-a-stage.md, section 5)", stacklevel=3)
    return problems


def _product_problems(cls: type, run: StageRun) -> list[str]:
    from devstages.core.plugins import PluginError
    from devstages.core.products import resolve_product

    problems = []
    if set(run.products) != set(cls.provides):
        problems.append(f"provided products {sorted(run.products)}, declared {list(cls.provides)}")
    for name, product in run.products.items():
        try:
            registered, _ = resolve_product(name)
        except KeyError:
            registered = None
        except PluginError as exc:
            problems.append(str(exc))
            registered = None
        if registered is not None and not isinstance(product, registered):
            problems.append(f"product '{name}' is a {type(product).__qualname__}, not the "
                            f"registered {registered.__module__}:{registered.__qualname__}: "
                            "later stages expect that interface (docs/products.md)")
        if name not in run.record.get("products", {}):
            continue
        path = run.product_file(name)
        try:
            again = type(product).load(path)
            copy = Path(again.save(path.parent / f"reloaded-{path.stem}"))
        except Exception as exc:  # noqa: BLE001 - reported as a broken rule
            problems.append(f"product '{name}' does not reload: {type(exc).__name__}: {exc}")
            continue
        if copy.read_bytes() != path.read_bytes():
            problems.append(f"product '{name}': load(save(p)) saves different bytes (something is "
                            "not saved, or not loaded back)")
        copy.unlink()
    return problems


def _problem_text(cls: type, problems: list[str]) -> str:
    return (f"stage {cls.__module__}:{cls.__qualname__} breaks the stage contract:\n"
            + "\n".join(f"  - {p}" for p in problems))
