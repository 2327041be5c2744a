"""A curriculum over seeds for the bench: the config's own seed runs here, alone, so that its
timing figures are the ones `devstages bench` always reported; the seeds after it run first,
each in its own process, K at a time (the sweep's local backend and worker)."""

from __future__ import annotations

import json
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class SeedRun:
    """One run's outcome as the bench reads it from its run folder."""

    seed: int
    summary: dict | None  # None: the run wrote no summary (it crashed before its first stage)
    claims: dict[str, dict] = field(default_factory=dict)  # stage label -> claims table JSON
    error: str | None = None


@dataclass
class CurriculumRuns:
    name: str
    cfg: object
    runs: list[SeedRun]  # the config's seed first
    timing: dict[str, float]  # of the config's seed's run
    costs: dict[str, float] | None  # floor.measure_costs, None when no stage used the world

    @property
    def seeds(self) -> list[int]:
        return [r.seed for r in self.runs]


def read_run(folder: Path, seed: int, error: str | None = None) -> SeedRun:
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return SeedRun(seed, None, error=error or "no summary.json")
    claims = {}
    for path in sorted(folder.glob("*_claims.json")):
        try:
            claims[path.name[:-len("_claims.json")]] = json.loads(path.read_text())
        except ValueError:
            continue
    return SeedRun(seed, summary, claims, error)


def _seed_overrides(first_seed: int | None) -> list[str]:
    return [] if first_seed is None else [f"seed={first_seed}"]


def run_here(config: Path, first_seed: int | None, tmp: Path) -> tuple[object, SeedRun, dict]:
    """The config's seed in this process: (cfg, its run, its timing figures)."""
    from devstages.bench.timing import run_timing
    from devstages.config.loader import load_config
    from devstages.core.progress import Progress
    from devstages.core.scheduler import Scheduler

    cfg = load_config(config, _seed_overrides(first_seed))
    out = tmp / "run"
    started, cpu_started = time.perf_counter(), time.process_time()
    try:
        Scheduler(cfg, out, progress=Progress(quiet=False)).run()
        error = None
    except Exception as exc:  # noqa: BLE001 - a crashed stage is a figure (missing), not the end
        error = f"{type(exc).__name__}: {exc}"
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    run = read_run(out, cfg.seed, error)
    return cfg, run, run_timing(cfg.name, out, run.summary or {}, wall, cpu)


def run_elsewhere(config: Path, seeds: int, first_seed: int | None, workers: int,
                  tmp: Path) -> list[SeedRun]:
    """The seeds after the config's, each a `devstages run` in a child process."""
    from devstages.stages.registry import STAGES
    from devstages.sweep import task
    from devstages.sweep.local import LocalBackend
    from devstages.sweep.plan import build_plan

    specs = build_plan(config, seeds, overrides=_seed_overrides(first_seed)).runs[1:]
    if not specs:
        return []
    table = task.stage_table_strings(STAGES)
    backend, pending, done = LocalBackend(workers), list(specs), {}
    try:
        while pending or backend.running:
            while pending and len(backend.running) < backend.slots:
                spec = pending.pop(0)
                staging = tmp / spec.run_id
                staging.mkdir(parents=True)
                backend.submit(spec, task.task_payload(spec, table), staging)
            for finished in backend.wait(1.0):
                code = finished.exit_code
                error = None if code in (0, 1) else f"exit code {code}"
                done[finished.spec.seed] = read_run(finished.staging / "run",
                                                    finished.spec.seed, error)
    finally:
        backend.close()
    return [done[s.seed] for s in specs]


def run_curriculum(config: Path, seeds: int = 1, workers: int = 1,
                   first_seed: int | None = None) -> CurriculumRuns:
    """config over `seeds` seeds from its own (or first_seed): the others first, K at a time,
    then the config's seed alone in this process, then the floor's costs."""
    from devstages.bench.floor import measure_costs, uses_simulator

    with tempfile.TemporaryDirectory(prefix="devstages-bench-") as tmp:
        others = run_elsewhere(config, seeds, first_seed, workers, Path(tmp) / "seeds")
        cfg, own, timing = run_here(config, first_seed, Path(tmp))
    for run in (own, *others):
        if run.error:  # its figures after the crash are missing (a compare fails on them)
            print(f"devstages: warning: {cfg.name} seed {run.seed}: the run did not finish "
                  f"({run.error})", file=sys.stderr)
    costs = measure_costs(cfg) if own.summary and uses_simulator(own.summary) else None
    return CurriculumRuns(cfg.name, cfg, [own, *others], timing, costs)
