"""Run one stage through the real loader and scheduler, for per-stage tests.

Kept for the tests that import it; the public helper (also for stages outside this repo) is
`devstages.testing` (run_stage, check_stage)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any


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
    stand in for earlier stages' (a test can hand a stage a synthetic product). `products` of
    the result holds those too, beside what the stage provided."""
    from devstages.testing import run_stage

    run = run_stage(stage, out_dir, params, robot=robot, scene=scene, seed=seed,
                    products=products, max_attempts=max_attempts, gate=gate, log=log)
    return SingleStageResult(metrics=run.metrics, products={**(products or {}), **run.products},
                             passed=run.passed, summary=run.summary, out_dir=run.out_dir)
