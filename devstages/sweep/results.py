"""What one finished task leaves: its folder moved into the sweep, and its result.json (the row
of sweep.csv, written last, so a folder without it is unfinished)."""

from __future__ import annotations

import json
import math
import shutil
import signal
from pathlib import Path

from devstages.core.scheduler import write_json_atomic
from devstages.sweep.task import read_json

# outcomes a re-run of the sweep keeps; the others (interrupted, killed, lost, bad input on the
# worker) are run again
FINISHED = ("passed", "failed", "crashed")


def classify(exit_code: int | None, error: str | None) -> str:
    if exit_code is None:
        return "lost" if (error or "").startswith("lost") else "error"
    if exit_code < 0:
        return "killed"
    return {0: "passed", 1: "failed", 2: "bad_input", 3: "crashed",
            130: "interrupted"}.get(exit_code, "crashed")


def _last_line(path: Path, marker: str) -> str | None:
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return None
    found = [line for line in lines if marker in line]
    lines = [line for line in lines if line.strip()]
    return found[-1].strip() if found else (lines[-1].strip() if lines else None)


def _stage_rows(summary: dict | None) -> list[dict]:
    if not isinstance(summary, dict):
        return []
    rows = []
    for s in summary.get("stages", []):
        rows.append({"name": s.get("name"), "stage": s.get("stage"),
                     "passed": bool(s.get("passed")), "attempts": s.get("attempts"),
                     "metrics": s.get("metrics", {}),
                     "gate": {m: {k: d.get(k) for k in ("min", "max")}
                              for m, d in s.get("gate", {}).items()}})
    return rows


def finish(runs_dir: Path, finished) -> dict:
    """Move the task's folder to runs/<id>/ and write its result.json."""
    spec, staging = finished.spec, Path(finished.staging)
    final = runs_dir / spec.run_id
    if final.exists():
        shutil.rmtree(final)
    if (staging / "run").is_dir():
        (staging / "run").rename(final)
    else:
        final.mkdir(parents=True)
    for name, target in (("output.log", "output.log"), ("configs/run.yaml", "sweep-run.yaml")):
        if (staging / name).is_file():
            (staging / name).rename(final / target)
    if not (final / "sweep-run.yaml").is_file():
        (final / "sweep-run.yaml").write_text(spec.config_yaml)
    shutil.rmtree(staging, ignore_errors=True)
    status = classify(finished.exit_code, finished.error)
    summary = read_json(final / "summary.json")
    if status == "failed" and not (isinstance(summary, dict)
                                   and summary.get("status") == "failed"):
        status = "crashed"  # exit 1 without a failed gate: Python died before the run began
    error = finished.error
    if status == "crashed":
        error = _last_line(final / "output.log", "the run crashed")
    elif status == "killed":
        error = f"killed by {signal.Signals(-finished.exit_code).name}"
    elif status == "bad_input":
        error = _last_line(final / "output.log", "devstages:")
    result = {
        "run_id": spec.run_id, "point": spec.point, "point_index": spec.point_index,
        "seed": spec.seed, "status": status, "passed": status == "passed",
        "exit_code": finished.exit_code, "started_unix_s": finished.started_unix_s,
        "wall_s": finished.wall_s,
        "run_wall_s": summary.get("wall_s") if isinstance(summary, dict) else None,
        "host": finished.host, "task_dir": finished.task_dir,
        "task_attempts": finished.task_attempts,
        "lost_workers": list(finished.lost_workers), "error": error,
        "failed": summary.get("failed") if isinstance(summary, dict) else None,
        "stages": _stage_rows(summary), "config_sha256": spec.config_sha256,
    }
    write_json_atomic(final / "result.json", _finite(result))
    return result


def _finite(data):
    if isinstance(data, float) and not math.isfinite(data):
        return None
    if isinstance(data, dict):
        return {k: _finite(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_finite(v) for v in data]
    return data


def kept_result(runs_dir: Path, spec, rerun_crashed: bool) -> dict | None:
    """The result of an earlier invocation to keep, or None (the run is (re-)run): a folder
    without result.json is unfinished; one run from another config is an error for the caller."""
    final = runs_dir / spec.run_id
    result = read_json(final / "result.json")
    if not isinstance(result, dict):
        return None
    if result.get("config_sha256") != spec.config_sha256:
        raise ValueError(final)
    if result.get("status") not in FINISHED or (rerun_crashed and
                                                 result["status"] == "crashed"):
        return None
    return result


def dumps(data) -> str:
    return json.dumps(_finite(data), indent=2, allow_nan=False, default=str)
