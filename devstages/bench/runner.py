"""`devstages bench`: figures that matter, measured, printed as a table (never asserted in tests).

It times whole runs of configs/quick.yaml, configs/pathway.yaml, configs/pathway_realistic.yaml
(the same pathway under encoder and pixel noise and an erred self-model) and
configs/pathway_noisiest.yaml (the top of the noise range: noise should cost at most 2x the clean
time, so both ratios are reported), each of their stages (wall and CPU time,
stereo pairs rendered), their log sizes, and asks each
area's module (devstages/bench/<area>.py: figures() -> {name_with_unit: value}) for its own.
"""

from __future__ import annotations

import importlib
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

AREAS = ("devstages.bench.world", "devstages.bench.reaching", "devstages.bench.self_awareness",
         "devstages.bench.near_space", "devstages.bench.world_awareness",
         "devstages.bench.imitation", "devstages.bench.task_observation",
         "devstages.bench.task_imitation")
REPO_ROOT = Path(__file__).resolve().parents[2]


def curriculum_figures(config: Path) -> dict[str, float]:
    from devstages.config.loader import load_config
    from devstages.core.progress import Progress
    from devstages.core.scheduler import Scheduler

    cfg = load_config(config)
    with tempfile.TemporaryDirectory(prefix="devstages-bench-") as tmp:
        out = Path(tmp) / "run"
        started, cpu_started = time.perf_counter(), time.process_time()
        summary = Scheduler(cfg, out, progress=Progress(quiet=False)).run()
        wall = time.perf_counter() - started
        cpu = time.process_time() - cpu_started
        log_bytes = sum((out / name).stat().st_size for name in summary["logs"])
        sim_s = _sim_seconds(out / "run.mcap")
    # CPU time beside wall time: on a shared machine the wall clock also counts other jobs
    figures = {f"{cfg.name}_run_wall_s": wall, f"{cfg.name}_run_cpu_s": cpu,
               f"{cfg.name}_passed": float(summary["passed"]),
               f"{cfg.name}_log_MB": log_bytes / 1e6}
    if sim_s > 0:
        figures[f"{cfg.name}_simulated_s"] = sim_s
        figures[f"{cfg.name}_log_MB_per_sim_min"] = log_bytes / 1e6 / (sim_s / 60.0)
    for s in summary["stages"]:
        figures[f"{cfg.name}_stage_{s['name']}_wall_s"] = s["wall_s"]
        if "cpu_s" in s:
            figures[f"{cfg.name}_stage_{s['name']}_cpu_s"] = s["cpu_s"]
        images = (s.get("metrics") or {}).get("images_rendered")
        if images is not None:
            figures[f"{cfg.name}_stage_{s['name']}_stereo_pairs"] = float(images)
    return figures


# (noisy curriculum, its clean counterpart): the noisy one's cost is reported as a ratio
NOISE_PAIRS = (("pathway_realistic", "pathway"), ("pathway_noisiest", "pathway"))


def noise_ratios(figures: dict[str, float]) -> dict[str, float]:
    out = {}
    for noisy, clean in NOISE_PAIRS:
        for kind in ("wall", "cpu"):
            a, b = figures.get(f"{noisy}_run_{kind}_s"), figures.get(f"{clean}_run_{kind}_s")
            if a is not None and b:
                out[f"{noisy}_over_{clean}_{kind}_ratio"] = a / b
    return out


def _sim_seconds(log: Path) -> float:
    from devstages.record.reader import read_log

    contents = read_log(log, keep=lambda topic: topic == "/run/events")
    events = contents.on("/run/events")
    return events[-1].log_time_ns / 1e9 if events else 0.0


DEFAULT_CURRICULA = ("quick.yaml", "pathway.yaml", "pathway_realistic.yaml",
                     "pathway_noisiest.yaml")


def area_name(module_name: str) -> str:
    return module_name.rsplit(".", 1)[1]


def _shown(path: Path) -> str:
    """The config path as a user would type it: relative to the working directory when inside it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def area_command(module_name: str) -> str:
    # the reaching area times the short study when DEVSTAGES_BENCH_QUICK is set
    env = "DEVSTAGES_BENCH_QUICK=1 " if os.environ.get("DEVSTAGES_BENCH_QUICK") else ""
    return f"{env}devstages bench --area {area_name(module_name)}"


def collect_groups(config: Path | None, areas: bool = True,
                   only_areas: tuple[str, ...] = ()) -> list[tuple[str, dict[str, float]]]:
    """Each measured figure under the `devstages` command line that measures it again alone."""
    groups: list[tuple[str, dict[str, float]]] = []
    configs = [config] if config else [REPO_ROOT / "configs" / name for name in DEFAULT_CURRICULA]
    curricula: dict[str, float] = {}
    for path in configs if not only_areas else ():
        figures = curriculum_figures(path)
        groups.append((f"devstages bench --config {_shown(path)} --curricula-only", figures))
        curricula.update(figures)
    ratios = noise_ratios(curricula)
    if ratios:
        groups.append(("devstages bench --curricula-only", ratios))
    for module_name in AREAS if areas else ():
        if only_areas and area_name(module_name) not in only_areas:
            continue
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError:
            continue
        started = time.perf_counter()
        figures = dict(module.figures())
        figures[f"bench_{area_name(module_name)}_wall_s"] = time.perf_counter() - started
        groups.append((area_command(module_name), figures))
    return groups


def collect(config: Path | None, areas: bool = True) -> dict[str, float]:
    figures: dict[str, float] = {}
    for _, group in collect_groups(config, areas):
        figures.update(group)
    return figures


def _invocation(args) -> str:
    parts = ["devstages bench"]
    if args.config:
        parts.append(f"--config {_shown(args.config)}")
    if getattr(args, "curricula_only", False):
        parts.append("--curricula-only")
    parts += [f"--area {name}" for name in getattr(args, "area", None) or ()]
    parts.append(f"--results {_shown(args.results)}")
    return " ".join(parts)


def main(args) -> int:
    from devstages.bench.results_page import machine_info, write_results

    groups = collect_groups(args.config, areas=not getattr(args, "curricula_only", False),
                            only_areas=tuple(getattr(args, "area", None) or ()))
    figures = {name: value for _, group in groups for name, value in group.items()}
    machine = {"python": platform.python_version(), "cpus": os.cpu_count(),
               "machine": platform.machine()}
    width = max((len(k) for k in figures), default=0)
    print(f"devstages bench on {machine['cpus']} CPU(s), Python {machine['python']}")
    for name, value in figures.items():
        print(f"  {name.ljust(width)}  {value:.4g}")
    if args.out:
        Path(args.out).write_text(json.dumps({"machine": machine, "figures": figures},
                                             indent=2) + "\n")
    if getattr(args, "results", None):
        write_results(Path(args.results), groups, machine_info(), invocation=_invocation(args))
        print(f"results page: {args.results}")
    sys.stdout.flush()
    return 0
