"""What a report shows, read from a run folder or a sweep folder (plain dicts, checked)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from devstages.config.errors import InputError

EVENT_TOPIC, LOG_TOPIC = "/run/events", "/run/log"
LOG_LEVELS = {1: "debug", 2: "info", 3: "warning", 4: "error", 5: "fatal"}


@dataclass
class RunData:
    folder: Path
    summary: dict
    config_text: str
    plots: list[tuple[str, bytes]]  # (file name, PNG bytes) from plots/
    events: list[dict] = field(default_factory=list)  # {t_s, kind, stage, attempt, text}
    log_problems: list[str] = field(default_factory=list)


@dataclass
class SweepData:
    folder: Path
    sweep: dict
    table_text: str
    plots: list[tuple[str, bytes]]


def _read_json(path: Path, what: str) -> dict:
    try:
        data = json.loads(path.read_text())
    except OSError as exc:
        raise InputError(str(path), "", f"cannot read the {what}: {exc.strerror or exc}") \
            from None
    except ValueError as exc:
        raise InputError(str(path), "", f"not a complete {what} (truncated or damaged JSON: "
                         f"{exc})") from None
    if not isinstance(data, dict):
        raise InputError(str(path), "", f"not a devstages {what}")
    return data


def is_sweep_folder(folder: Path) -> bool:
    return (folder / "sweep.json").is_file() and not (folder / "summary.json").is_file()


def _check_folder(folder: Path) -> None:
    if not folder.exists():
        raise InputError(str(folder), "", "no such folder")
    if not folder.is_dir():
        raise InputError(str(folder), "", "not a folder: give a run folder (with summary.json) "
                         "or a sweep folder (with sweep.json)")
    if not (folder / "summary.json").is_file() and not (folder / "sweep.json").is_file():
        raise InputError(str(folder), "", "not a run folder (no summary.json) nor a sweep "
                         "folder (no sweep.json)")


def _plots(folder: Path) -> list[tuple[str, bytes]]:
    out = []
    for path in sorted((folder / "plots").glob("*.png")) if (folder / "plots").is_dir() else []:
        data = path.read_bytes()
        if data.startswith(b"\x89PNG\r\n\x1a\n"):  # a plot being written is skipped
            out.append((path.name, data))
    return out


def load_run(folder: Path) -> RunData:
    folder = Path(folder)
    _check_folder(folder)
    path = folder / "summary.json"
    summary = _read_json(path, "run summary")
    stages = summary.get("stages")
    if not isinstance(stages, list) or not all(isinstance(s, dict) and "name" in s
                                               for s in stages):
        raise InputError(str(path), "stages", "missing or not a list of stage records: not a "
                         "devstages run summary")
    config = folder / "config.yaml"
    config_text = config.read_text() if config.is_file() else ""
    run = RunData(folder, summary, config_text, _plots(folder))
    _read_events(run)
    return run


def _read_events(run: RunData) -> None:
    """The timeline from the run's logs (events and log lines); a damaged log is noted, the
    report is still written from the summary."""
    from devstages.core.events import EventShapeError, decode_event
    from devstages.record.run_logs import RunLogsError, read_run_logs

    try:
        logs = read_run_logs(run.folder, keep=lambda t: t in (EVENT_TOPIC, LOG_TOPIC))
    except RunLogsError as exc:
        run.log_problems.append(str(exc))
        return
    odd = 0
    for log in logs:
        if log.problem and not log.complete:
            run.log_problems.append(f"{log.path.name}: {log.problem} (read up to its last "
                                    "complete chunk)")
        run.log_problems += log.warnings
        for msg in log.messages:
            t_s = msg.log_time_ns / 1e9
            if msg.topic == EVENT_TOPIC:
                try:
                    ev = decode_event(msg.data)
                except EventShapeError:
                    odd += 1
                    continue
                run.events.append({"t_s": t_s, "log": log.path.name, "kind": ev.get("event"),
                                   "stage": str(ev.get("stage", "")),
                                   "attempt": ev.get("attempt"), "text": _event_text(ev)})
            else:
                level = LOG_LEVELS.get(msg.data.get("level"), "info")
                run.events.append({"t_s": t_s, "log": log.path.name, "kind": f"log {level}",
                                   "stage": str(msg.data.get("name", "")), "attempt": None,
                                   "text": str(msg.data.get("message", ""))})
    if odd:
        run.log_problems.append(f"{odd} event(s) on {EVENT_TOPIC} of another shape: skipped")


def _event_text(ev: dict) -> str:
    kind = ev.get("event")
    if kind == "gate":
        verdict = "passed" if ev.get("passed") else "failed"
        values = ", ".join(f"{m}={_short(d.get('value'))}" for m, d in ev["gate"].items())
        return f"gate {verdict}: {values}"
    if kind in ("stage_end", "run_end"):
        extra = ev["detail"].get("status", "")
        return ("passed" if ev.get("passed") else "not passed") + (f" ({extra})" if extra else "")
    detail = ev.get("detail") or {}
    return ", ".join(f"{k}={v}" for k, v in detail.items())


def _short(v) -> str:
    return "nan" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))


def load_sweep(folder: Path) -> SweepData:
    folder = Path(folder)
    _check_folder(folder)
    path = folder / "sweep.json"
    sweep = _read_json(path, "sweep result")
    if not isinstance(sweep.get("runs"), list) or not isinstance(sweep.get("points"), list):
        raise InputError(str(path), "runs", "missing: not a devstages sweep result")
    table = folder / "table.txt"
    return SweepData(folder, sweep, table.read_text() if table.is_file() else "",
                     _plots(folder))
