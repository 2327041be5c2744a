"""Resuming a run: what an earlier run folder already passed, checked against the config now
(same seed, robot, scene; each kept stage configured as when it passed; its stored metrics
passing today's gate), and the products it left."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from devstages.config.errors import InputError
from devstages.config.model import RunConfig
from devstages.core.gates import evaluate_gate, is_metric, metric_value
from devstages.core.products import product_sources


@dataclass
class ResumeState:
    summary: dict
    passed: list[dict]  # summary entries of the stages kept from the earlier run, in order
    products: dict[str, Any] = field(default_factory=dict)
    logs: list[str] = field(default_factory=list)
    # why the first stage that is not kept runs again although it passed earlier (its stored
    # metrics fail the gate of the resumed config), by stage index
    rerun: dict[int, str] = field(default_factory=dict)


def _read_earlier_run(run_dir: Path) -> tuple[dict, dict]:
    summary_path, config_path = run_dir / "summary.json", run_dir / "config.yaml"
    if not summary_path.is_file():
        raise InputError(str(run_dir), "--resume", "no summary.json in that folder: nothing to "
                         "resume")
    try:
        summary = json.loads(summary_path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(str(summary_path), "", f"cannot read the earlier run: {exc}") from None
    try:
        old_cfg = yaml.safe_load(config_path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise InputError(str(config_path), "", f"cannot read the earlier run: {exc}") from None
    if not isinstance(summary, dict) or not isinstance(summary.get("stages"), list):
        raise InputError(str(summary_path), "stages", "not a devstages run summary")
    if not isinstance(old_cfg, dict) or not isinstance(old_cfg.get("stages"), list):
        raise InputError(str(config_path), "", "not a resolved devstages config")
    return summary, old_cfg


# what a passed stage's result depends on; its gate and max_attempts may change on resume (its
# stored metrics are judged against the new gate)
_RESULT_KEYS = ("stage", "name", "params")


def _same_result_config(old: Any, new: dict) -> bool:
    return isinstance(old, dict) and all(old.get(k) == new.get(k) for k in _RESULT_KEYS)


def _stored_metrics(record: dict) -> dict[str, float]:
    metrics = record.get("metrics")
    if not isinstance(metrics, dict):
        return {}
    return {k: metric_value(v) for k, v in metrics.items() if is_metric(v)}


def load_resume(run_dir: Path, cfg: RunConfig) -> ResumeState:
    """What an earlier run in `run_dir` already passed, checked against the config to resume:
    the same seed, robot (by content) and scene, every passed stage configured as it was when it
    passed (stage, label, params), and its stored metrics passing the gate of `cfg` now. The
    stored `passed` flag is not trusted: the first passed stage whose metrics fail the gate
    now is run again, with every stage after it."""
    summary, old_cfg = _read_earlier_run(run_dir)
    new_cfg = cfg.plain()
    for key in ("seed", "robot", "scene"):
        if old_cfg.get(key) != new_cfg.get(key):
            raise InputError(str(cfg.source), key, f"differs from the run being resumed "
                             f"({run_dir / 'config.yaml'}); resume needs the same {key}")
    old_sha = summary.get("robot_sha256")
    if old_sha and old_sha != cfg.robot_sha256:
        raise InputError(str(cfg.robot_dir / "robot.yaml"), "", "the robot's files changed "
                         "since the run being resumed; start a new run instead")
    passed = []
    products: dict[str, Any] = {}
    rerun: dict[int, str] = {}
    for i, old in enumerate(summary["stages"]):
        if not isinstance(old, dict) or not old.get("passed"):
            break
        passed_under = old.get("config")
        if passed_under is None and i < len(old_cfg["stages"]):
            passed_under = old_cfg["stages"][i]
        if i >= len(new_cfg["stages"]) or not _same_result_config(passed_under,
                                                                  new_cfg["stages"][i]):
            raise InputError(str(cfg.source), f"stages[{i}]", f"stage '{old.get('name')}' "
                             "passed in the run being resumed but is configured differently "
                             "now; start a new run instead")
        ok, detail, failures = evaluate_gate(cfg.stages[i], _stored_metrics(old))
        if not ok:
            rerun[i] = (f"passed in the earlier run, but its stored metrics fail the gate now "
                        f"({'; '.join(failures)}): run again")
            break
        products.update(_load_products(run_dir, old, cfg, f"stages[{i}].product_types"))
        kept = dict(old, config=new_cfg["stages"][i], gate=detail)
        if old.get("gate") != detail:
            kept["gate_passed_earlier"] = old.get("gate")
        passed.append(kept)
    return ResumeState(summary=summary, passed=passed, products=products,
                       logs=list(summary.get("logs", [])), rerun=rerun)


def _allowed_product_types(name: str, cfg: RunConfig) -> dict[str, Any]:
    """The classes a stored product `name` may be loaded as, by "module:Class": the product types
    registered under that name, and product classes of the modules whose stages the config runs
    (a plugin's own product); a summary cannot make resume import anything else."""
    import sys

    allowed: dict[str, Any] = {}
    for source in product_sources().get(name, []):
        allowed[source.target_text] = source.target
    for stage_cls in cfg.stage_table.values():
        module = sys.modules.get(getattr(stage_cls, "__module__", ""))
        for attr, value in vars(module).items() if module is not None else ():
            if isinstance(value, type) and hasattr(value, "load") and hasattr(value, "save"):
                allowed.setdefault(f"{module.__name__}:{attr}", value)
    return allowed


def _product_type(run_dir: Path, name: str, types: Any, cfg: RunConfig, key: str):
    """The class to load product `name` with; InputError for one that is not registered."""
    from devstages.core.plugins import load_target

    allowed = _allowed_product_types(name, cfg)
    wanted = types.get(name) if isinstance(types, dict) else None
    registered = product_sources().get(name, [])
    if wanted is None and registered:  # an older summary without product_types
        wanted = registered[0].target_text
    if not isinstance(wanted, str) or wanted not in allowed:
        raise InputError(str(run_dir / "summary.json"), f"{key}.{name}",
                         f"{wanted!r} is not a registered product type of '{name}' (see "
                         "devstages stages --products)")
    try:
        return load_target(allowed[wanted])
    except Exception as exc:  # noqa: BLE001 - a registered type that does not import
        raise InputError(str(run_dir / "summary.json"), f"{key}.{name}",
                         f"cannot import {wanted!r}: {type(exc).__name__}: {exc}") from None


def _load_products(run_dir: Path, record: dict, cfg: RunConfig, key: str) -> dict[str, Any]:
    loaded = {}
    types = record.get("product_types", {})
    for name, rel in record.get("products", {}).items():
        path = run_dir / rel
        cls = _product_type(run_dir, name, types, cfg, key)
        try:
            loaded[name] = cls.load(path)
        except Exception as exc:  # noqa: BLE001 - a damaged product file is bad input
            raise InputError(str(path), "", f"cannot load product '{name}': "
                             f"{type(exc).__name__}: {exc}") from None
    return loaded
