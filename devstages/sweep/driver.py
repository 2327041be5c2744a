"""Run a sweep plan on a backend: skip what an earlier invocation finished, keep K runs going,
record every outcome (a crash, a failed gate, a kill) without stopping, report progress with
an estimate of the time left, and leave a resumable folder on Ctrl-C.

<out>/sweep.json   plan, status, timing (the speed-up), one record per run, the table per point
<out>/sweep.csv    one row per run
<out>/table.txt    the table per grid point, every metric (the terminal shows the gated ones)
<out>/plots/       each gate metric against the grid values and across seeds
<out>/report.html  the tables and plots in one page, linking each run's own report.html
<out>/runs/<id>/   each run's folder (run.mcap, summary.json, ...) + output.log, sweep-run.yaml,
                   result.json (written last: a folder without it is unfinished)
"""

from __future__ import annotations

import datetime as dt
import shutil
import sys
import time
from pathlib import Path
from typing import Callable, TextIO

from devstages.config.errors import InputError
from devstages.sweep import report, results, task
from devstages.sweep.plan import SweepPlan


class SweepProgress:
    """One line per finished run: done, running and failed counts and the time left."""

    def __init__(self, total: int, stream: TextIO | None = None, quiet: bool = False,
                 heartbeat_s: float = 30.0) -> None:
        self.total, self.quiet = total, quiet
        self.stream = stream or sys.stderr
        self.heartbeat_s = heartbeat_s
        self.started = time.monotonic()
        self._last = self.started
        self.finished_here = 0

    def line(self, text: str) -> None:
        if not self.quiet:
            self.stream.write(text + "\n")
            self.stream.flush()
        self._last = time.monotonic()

    def eta_s(self, remaining: int) -> float | None:
        if self.finished_here == 0:
            return None
        rate = self.finished_here / (time.monotonic() - self.started)
        return remaining / rate

    def status(self, done: int, running: int, failed: int) -> str:
        eta = self.eta_s(self.total - done)
        left = "time left unknown" if eta is None else f"about {_duration(eta)} left"
        return f"done {done}/{self.total}, running {running}, failed {failed}; {left}"

    def due(self) -> bool:
        return time.monotonic() - self._last >= self.heartbeat_s


def _outcome_text(result: dict) -> str:
    if result["status"] == "passed":
        return "passed"
    if result["status"] == "failed":
        failed = result.get("failed")
        return "gate failed" + (f" ({failed['stage']}: {failed['reason']})" if failed else "")
    error = result.get("error") or ""
    return error if error.startswith(result["status"]) else \
        result["status"] + (f": {error}" if error else "")


def _ratio(numerator: float, denominator: float) -> float | None:
    return round(numerator / denominator, 3) if denominator > 0 and numerator > 0 else None


def _drain(queue: list | None) -> list:
    if not queue:
        return []
    items = list(queue)
    queue.clear()
    return items


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds < 90:
        return f"{seconds} s"
    if seconds < 5400:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"


class Sweep:
    def __init__(self, plan: SweepPlan, out_dir: Path, backend_factory: Callable[[], object],
                 *, stage_table: dict[str, str], backend_name: str,
                 progress: SweepProgress | None = None, rerun_crashed: bool = False,
                 poll_s: float = 1.0) -> None:
        self.plan, self.out_dir = plan, Path(out_dir)
        self.runs_dir = self.out_dir / "runs"
        self.backend_factory = backend_factory
        self.stage_table = stage_table
        self.backend_name = backend_name
        self.progress = progress or SweepProgress(len(plan.runs))
        self.rerun_crashed = rerun_crashed
        self.poll_s = poll_s
        self.results: dict[str, dict] = {}
        self.status = "running"
        self.backend_description = backend_name
        self._wall_here = 0.0
        self.earlier_invocations: list[dict] = []  # from sweep.json: wall times of earlier runs

    # -- the folder -------------------------------------------------------------------------------
    def _check_folder(self) -> None:
        out = self.out_dir
        if out.exists() and not out.is_dir():
            raise InputError(str(out), "--out", "is a file, not a folder")
        if out.is_dir() and any(out.iterdir()) and not (out / "sweep.json").is_file():
            raise InputError(str(out), "--out", "folder exists, is not empty and holds no "
                             "sweep.json; choose another --out")

    def _earlier_results(self) -> None:
        """Keep what an earlier invocation finished; clear what it left unfinished."""
        earlier = results.read_json(self.out_dir / "sweep.json")
        if isinstance(earlier, dict) and isinstance(earlier.get("invocations"), list):
            self.earlier_invocations = earlier["invocations"]
        if not self.runs_dir.is_dir():
            return
        for partial in self.runs_dir.glob("*.partial"):
            shutil.rmtree(partial, ignore_errors=True)
        for spec in self.plan.runs:
            try:
                kept = results.kept_result(self.runs_dir, spec, self.rerun_crashed)
            except ValueError:
                raise InputError(str(self.runs_dir / spec.run_id), "", "was run from a "
                                 "different config (the resolved config differs); use another "
                                 "--out for a changed curriculum") from None
            if kept is not None:
                self.results[spec.run_id] = kept
            elif (self.runs_dir / spec.run_id).exists():
                shutil.rmtree(self.runs_dir / spec.run_id)

    # -- the run ----------------------------------------------------------------------------------
    def _lock(self) -> None:
        """One invocation per sweep folder: a second one (the same command in another terminal)
        would clear the first one's unfinished runs as left over."""
        import fcntl

        self._lock_file = open(self.out_dir / "sweep.lock", "a+")
        try:
            fcntl.flock(self._lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock_file.close()
            self._lock_file = None
            raise InputError(str(self.out_dir), "--out", "another devstages sweep is running in "
                             "this folder; wait for it or stop it (Ctrl-C) first") from None

    def run(self) -> dict:
        self._check_folder()
        self._lock_file = None
        try:
            if (self.out_dir / "sweep.json").is_file():
                self._lock()
            return self._run()
        finally:
            if self._lock_file is not None:
                self._lock_file.close()  # releases the lock

    def _run(self) -> dict:
        self._earlier_results()
        self.started = time.monotonic()
        self.started_utc = dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")
        pending = [s for s in self.plan.runs if s.run_id not in self.results]
        kept = len(self.results)
        self.progress.total = len(self.plan.runs)
        if not pending:
            self.progress.line(f"sweep: all {kept} run(s) finished earlier")
            self.status = "done"
            return self.write_reports()
        backend = self.backend_factory()  # before anything is written: it may be bad input
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        self.write_reports(plots=False)
        if self._lock_file is None:  # a new sweep folder
            self._lock()
        self.backend_description = getattr(backend, "describe", lambda: self.backend_name)()
        self.progress.started = time.monotonic()  # the rate of runs, not of Ray's start-up
        self.progress.line(f"sweep: {len(self.plan.runs)} run(s) ({len(self.plan.points)} grid "
                           f"point(s) x {len(self.plan.seeds)} seed(s)), {kept} finished "
                           f"earlier, {len(pending)} to run on {self.backend_description}")
        try:
            while pending or backend.running:
                while pending and len(backend.running) < backend.slots:
                    spec = pending.pop(0)
                    staging = self.runs_dir / f"{spec.run_id}.partial"
                    staging.mkdir(parents=True, exist_ok=True)
                    backend.submit(spec, task.task_payload(spec, self.stage_table), staging)
                for finished in backend.wait(self.poll_s):
                    self._record(finished, len(backend.running))
                for notice in _drain(getattr(backend, "notices", None)):
                    self.progress.line(f"sweep: {notice}")
                if self.progress.due():
                    self.progress.line("sweep: " + self._status_line(len(backend.running)))
        except KeyboardInterrupt:
            self.status = "interrupted"
            self.progress.line("sweep: interrupted; stopping the running runs (each closes "
                               "its log; Ctrl-C again kills them now) ...")
            try:
                backend.stop()
            except KeyboardInterrupt:
                backend.kill()
            self.write_reports()
            raise
        except BaseException:
            self.status = "error"
            backend.stop()
            self.write_reports(plots=False)
            raise
        finally:
            backend.close()
        self.status = "done"
        return self.write_reports()

    def _record(self, finished, running: int) -> None:
        result = results.finish(self.runs_dir, finished)
        self.results[result["run_id"]] = result
        self.progress.finished_here += 1
        self._wall_here += result["wall_s"] or 0.0
        detail = _outcome_text(result)
        self.progress.line(f"[{len(self.results)}/{len(self.plan.runs)}] {result['run_id']}: "
                           f"{detail} in {result['wall_s']:.1f} s   "
                           f"{self._status_line(running)}")
        self.write_reports(plots=False)

    def _status_line(self, running: int) -> str:
        failed = sum(r["status"] != "passed" for r in self.results.values())
        return self.progress.status(len(self.results), running, failed)

    # -- the report -------------------------------------------------------------------------------
    def write_reports(self, plots: bool = True) -> dict:
        ordered = [self.results[s.run_id] for s in self.plan.runs if s.run_id in self.results]
        keys = [a.key for a in self.plan.axes]
        points = report.point_table(ordered, self.plan.points)
        wall = time.monotonic() - self.started if hasattr(self, "started") else 0.0
        run_sum = sum(r["wall_s"] or 0.0 for r in ordered)
        here = {"started_utc": getattr(self, "started_utc", None), "status": self.status,
                "backend": self.backend_description, "wall_s": round(wall, 3),
                "runs": self.progress.finished_here,
                "sum_run_wall_s": round(self._wall_here, 3),
                "speedup": _ratio(self._wall_here, wall)}
        invocations = self.earlier_invocations + ([here] if here["runs"] else [])
        sweep_wall = sum(i.get("wall_s") or 0.0 for i in invocations)
        ran_sum = sum(i.get("sum_run_wall_s") or 0.0 for i in invocations)
        data = {
            "config": self.plan.config_name, "config_file": str(self.plan.config_file),
            "grid": [{"key": a.key, "values": list(a.values)} for a in self.plan.axes],
            "seeds": list(self.plan.seeds), "backend": self.backend_description,
            "status": self.status, "started_utc": getattr(self, "started_utc", None),
            "runs_total": len(self.plan.runs),
            "runs_finished": len(ordered),
            "runs_passed": sum(r["passed"] for r in ordered),
            "sum_run_wall_s": round(run_sum, 3),
            # the speed-up: the sweep's wall time (every invocation that ran runs) against the
            # sum of the times of the runs they ran, i.e. the time the runs take one by one
            "wall_s": round(sweep_wall, 3), "speedup": _ratio(ran_sum, sweep_wall),
            "invocations": invocations,
            "this_invocation": here,
            "warnings": self.plan.warnings,
            "runs": ordered, "points": points,
        }
        self.out_dir.mkdir(parents=True, exist_ok=True)
        (self.out_dir / "sweep.json.tmp").write_text(results.dumps(data) + "\n")
        (self.out_dir / "sweep.json.tmp").replace(self.out_dir / "sweep.json")
        report.write_csv(self.out_dir / "sweep.csv", ordered, keys)
        (self.out_dir / "table.txt").write_text(report.format_table(points) + "\n")
        if plots and ordered:
            report.plot_gate_metrics(ordered, keys, self.out_dir / "plots")
            self._write_html()
        data["table"] = report.format_table(points, gated_only=True)
        return data

    def _write_html(self) -> None:
        """report.html of the sweep (its tables and plots, a link to each run's own report)."""
        from devstages.html_report import write_report_after

        write_report_after(self.out_dir, lambda text: self.progress.line(f"sweep: {text}"))
