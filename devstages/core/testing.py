"""Run one stage through the real loader and scheduler, for per-stage tests."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from devstages.config.loader import load_config
from devstages.core.progress import Progress
from devstages.core.scheduler import Scheduler


@dataclass
class SingleStageResult:
    metrics: dict[str, float]
    products: dict[str, Any]
    passed: bool
    summary: dict
    out_dir: Path


def run_single_stage(stage: str, params: dict | None = None, *, robot: str = "baltazar",
                     scene: dict | None = None, seed: int = 0, out_dir: Path,
                     products: dict | None = None, max_attempts: int = 1,
                     gate: dict | None = None, log: dict | None = None) -> SingleStageResult:
    """Write a one-stage curriculum into `out_dir`, validate it and run it; products given here
    stand in for earlier stages' (a test can hand a stage a synthetic product)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    entry: dict = {"stage": stage, "params": params or {}, "max_attempts": max_attempts}
    if gate is not None:
        entry["gate"] = gate
    config = {"name": f"test-{stage}", "seed": seed, "robot": robot, "scene": scene or {},
              "log": log or {"image_hz": 0.0, "state_hz": 5.0, "tf_hz": 0.0},
              "stages": [entry]}
    config_path = out_dir / "test-config.yaml"
    config_path.write_text(yaml.safe_dump(config, sort_keys=False))
    cfg = load_config(config_path, available_products=(products or {}).keys())
    scheduler = Scheduler(cfg, out_dir / "run", progress=Progress(quiet=True),
                          initial_products=products)
    summary = scheduler.run()
    record = summary["stages"][0]
    metrics = {k: (float("nan") if v is None else v) for k, v in record["metrics"].items()}
    return SingleStageResult(metrics=metrics, products=dict(scheduler.products),
                             passed=bool(record["passed"]), summary=summary,
                             out_dir=out_dir / "run")
