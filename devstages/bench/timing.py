"""A curriculum run's timing figures (reported, never judged: machines differ): wall and CPU time
of the run and of each stage, stereo pairs and physics steps per stage, log size and simulated
time; and the floor's two costs (the floor itself is a table of its own, floor.floor_rows)."""

from __future__ import annotations

from pathlib import Path


def run_timing(name: str, out: Path, summary: dict, wall_s: float, cpu_s: float
               ) -> dict[str, float]:
    # CPU time beside wall time: on a shared machine the wall clock also counts other jobs
    figures = {f"{name}_run_wall_s": wall_s, f"{name}_run_cpu_s": cpu_s}
    logs = [out / log for log in summary.get("logs", []) if (out / log).is_file()]
    log_bytes = sum(p.stat().st_size for p in logs)
    figures[f"{name}_log_MB"] = log_bytes / 1e6
    sim_s = _sim_seconds(out / "run.mcap") if (out / "run.mcap").is_file() else 0.0
    if sim_s > 0:
        figures[f"{name}_simulated_s"] = sim_s
        figures[f"{name}_log_MB_per_sim_min"] = log_bytes / 1e6 / (sim_s / 60.0)
    for s in summary.get("stages", []):
        prefix = f"{name}_stage_{s['name']}"
        figures[f"{prefix}_wall_s"] = s["wall_s"]
        if "cpu_s" in s:
            figures[f"{prefix}_cpu_s"] = s["cpu_s"]
        pairs = s.get("stereo_pairs", (s.get("metrics") or {}).get("images_rendered"))
        if pairs is not None:
            figures[f"{prefix}_stereo_pairs"] = float(pairs)
        if "physics_steps" in s:
            figures[f"{prefix}_physics_steps"] = float(s["physics_steps"])
    return figures


def floor_figures(name: str, costs: dict[str, float] | None) -> dict[str, float]:
    return {f"{name}_{key}": value for key, value in (costs or {}).items()}


def _sim_seconds(log: Path) -> float:
    from devstages.record.reader import read_log

    contents = read_log(log, keep=lambda topic: topic == "/run/events")
    events = contents.on("/run/events")
    return events[-1].log_time_ns / 1e9 if events else 0.0
