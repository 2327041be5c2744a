"""`devstages replay`: read a run's log(s), print the timeline, dump topics, verify, re-watch."""

from __future__ import annotations

import fnmatch
import json
import sys
import tempfile
import time
from pathlib import Path

from devstages.config.errors import InputError
from devstages.core.events import EventShapeError, decode_event
from devstages.record import run_logs
from devstages.record.reader import LogContents


def log_files(path: Path) -> list[Path]:
    """The log and, for a run folder or its run.mcap, the resume logs beside it, in order."""
    try:
        return run_logs.log_files(path)
    except run_logs.RunLogsError as exc:
        raise InputError(exc.source, "", exc.message) from None


def read_logs(path: Path, keep=lambda topic: True) -> list[LogContents]:
    try:
        return run_logs.read_run_logs(path, keep)
    except run_logs.RunLogsError as exc:
        raise InputError(exc.source, "", exc.message) from None


def _json_object_text(text) -> dict | None:
    """Metadata JSON text as a dict ({} when absent); None for text that is not a JSON object."""
    try:
        value = json.loads(text) if text is not None else {}
    except (TypeError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def _events(log: LogContents, warnings: list[str]):
    """(message, decoded event) of each /run/events message of the log's shape; one warning
    line for those of another shape, which are skipped."""
    odd = 0
    for msg in log.on("/run/events"):
        try:
            yield msg, decode_event(msg.data)
        except EventShapeError:
            odd += 1
    if odd:
        warnings.append(f"{log.path}: {odd} event(s) on /run/events of another shape: skipped")


def timeline(logs: list[LogContents]) -> dict:
    """Config, seed, versions, then per stage its attempts, gate decisions and metrics; what was
    skipped as unreadable is listed in `warnings`."""
    first = logs[0]
    meta = first.metadata.get("devstages.run", {})
    warnings = [w for log in logs for w in log.warnings]
    versions = _json_object_text(meta.get("versions"))
    if versions is None:
        warnings.append(f"{first.path}: metadata 'versions' is not a JSON object: skipped")
        versions = {}
    result = {"config": meta.get("config_name"), "seed": _int(meta.get("seed")),
              "versions": versions, "logs": [], "stages": [],
              "complete": all(log.complete for log in logs), "passed": None, "status": None,
              "warnings": warnings}
    stages: dict[str, dict] = {}
    for log in logs:
        result["logs"].append({"file": str(log.path), "complete": log.complete,
                               "problem": log.problem, "messages": sum(log.counts.values()),
                               "topics": log.counts})
        for msg, ev in _events(log, warnings):
            _add_event(result, stages, ev, msg.log_time_ns)
    return result


def _add_event(result: dict, stages: dict, ev: dict, t_ns: int) -> None:
    kind = ev.get("event")
    label = ev.get("stage")
    if kind in ("stage_start", "stage_resumed"):
        earlier = next((s for s in result["stages"] if s["name"] == label), None)
        if kind == "stage_resumed" and earlier is not None:
            stages[label] = earlier  # its own log already told this stage's story
            return
        resumed = kind == "stage_resumed"
        stages[label] = {"name": label, "stage": ev.get("stage_name"), "attempts": [],
                         "passed": True if resumed else None, "resumed": resumed,
                         "metrics": ev.get("metrics", {}) if resumed else {},
                         "start_s": t_ns / 1e9}
        result["stages"] = [s for s in result["stages"] if s["name"] != label]
        result["stages"].append(stages[label])
    elif kind == "gate" and label in stages:
        stages[label]["attempts"].append({
            "attempt": ev.get("attempt"), "passed": ev.get("passed"),
            "metrics": ev.get("metrics", {}), "gate": ev.get("gate", {}),
            "sim_time_s": t_ns / 1e9, "wall_s": ev.get("wall_s")})
        stages[label]["metrics"] = ev.get("metrics", {})
        stages[label]["passed"] = ev.get("passed")
    elif kind == "run_end":
        result["passed"] = ev.get("passed")
        status = ev["detail"].get("status")
        result["status"] = status if isinstance(status, str) else None


def _int(text):
    try:
        return int(text)
    except (TypeError, ValueError):
        return None


def format_timeline(t: dict) -> str:
    v = t["versions"]
    lines = [f"config: {t['config']}  seed: {t['seed']}",
             "versions: " + ", ".join(f"{k} {val}" for k, val in v.items())]
    for log in t["logs"]:
        state = "complete" if log["complete"] else f"INCOMPLETE ({log['problem']}); read up " \
                                                     "to its last complete chunk"
        lines.append(f"log: {log['file']}: {log['messages']} messages, {state}")
    for s in t["stages"]:
        tag = " (passed in an earlier log, resumed)" if s["resumed"] else ""
        lines.append(f"stage {s['name']} [{s['stage']}] at t={s['start_s']:.2f} s{tag}")
        for a in s["attempts"]:
            verdict = "pass" if a["passed"] else "fail"
            gate = ", ".join(f"{m}={_fmt(d.get('value'))}" for m, d in a["gate"].items())
            lines.append(f"  attempt {a['attempt']}: gate {verdict} ({gate}) at "
                         f"t={a['sim_time_s']:.2f} s")
        if s["metrics"]:
            lines.append("  metrics: " + ", ".join(f"{k}={_fmt(val)}"
                                                   for k, val in s["metrics"].items()))
        if s["passed"] is None:
            lines.append("  (no gate decision in the log: the run stopped inside this stage)")
    lines.append(f"run: {_verdict(t)}")
    return "\n".join(lines)


# a run that did not pass, by the status its run_end event gives
_NOT_PASSED = {"interrupted": "INTERRUPTED", "error": "CRASHED", "failed": "FAILED"}


def _verdict(t: dict) -> str:
    if t["passed"]:
        return "PASSED"
    if t["passed"] is None:
        return "unfinished"
    return _NOT_PASSED.get(t.get("status"), "FAILED")


def _fmt(v) -> str:
    return "nan" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))


def config_from_log(meta: dict, folder: Path):
    """The run's resolved config, loaded against the very robot folder the run used (when it
    still exists), so verify does not depend on where it writes its temporary copy."""
    import yaml

    from devstages.config.loader import load_config

    try:
        data = yaml.safe_load(meta["config_yaml"])
    except yaml.YAMLError:
        data = None
    if not isinstance(data, dict):
        raise InputError(str(meta.get("log", "run.mcap")), "devstages.run.config_yaml",
                         "the log's metadata holds no readable config")
    robot_dir = meta.get("robot_dir")
    if robot_dir and (Path(robot_dir) / "robot.yaml").is_file():
        data["robot"] = robot_dir
    path = folder / f"{meta.get('config_name', 'run')}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_config(path)


def verify(logs: list[LogContents]) -> tuple[bool, list[str]]:
    """Re-run from the logged config and seed; compare metrics and the recorded robot state."""
    from devstages.core.scheduler import Scheduler

    meta = logs[0].metadata.get("devstages.run")
    if not meta or "config_yaml" not in meta:
        raise InputError(str(logs[0].path), "", "the log has no devstages.run metadata to "
                         "re-run from")
    if meta.get("resumed") == "true":
        raise InputError(str(logs[0].path), "", "verify re-runs a whole run: give the first "
                         "log of the run (run.mcap)")
    original = timeline(logs)
    if not original["stages"] and not any(log.on("/robot/joint_state") for log in logs):
        raise InputError(str(logs[0].path), "", "nothing to verify: the log holds no finished "
                         "stage and no robot state (truncated before its first chunk?)")
    problems = []
    with tempfile.TemporaryDirectory(prefix="devstages-verify-") as tmp:
        cfg = config_from_log(meta, Path(tmp))
        if meta.get("robot_sha256") and meta["robot_sha256"] != cfg.robot_sha256:
            problems.append(f"the robot's files ({cfg.robot_dir}) changed since the run")
        Scheduler(cfg, Path(tmp) / "run").run()
        again = read_logs(Path(tmp) / "run" / "run.mcap")
    rerun = timeline(again)
    old = {s["name"]: s["metrics"] for s in original["stages"]}
    new = {s["name"]: s["metrics"] for s in rerun["stages"]}
    for name, metrics in old.items():
        if name not in new:
            problems.append(f"stage {name}: not reached in the re-run")
        elif metrics != new[name]:
            diff = [k for k in metrics if metrics.get(k) != new[name].get(k)]
            problems.append(f"stage {name}: metrics differ: {', '.join(diff)}")
    states_old = [m.data["groups"] for log in logs for m in log.on("/robot/joint_state")]
    states_new = [m.data["groups"] for log in again for m in log.on("/robot/joint_state")]
    n = min(len(states_old), len(states_new))
    if not logs[0].complete:
        states_new = states_new[:len(states_old)]
    if states_old != states_new:
        first = next((i for i in range(n) if states_old[i] != states_new[i]), n)
        problems.append(f"robot state differs from sample {first} on "
                        f"({len(states_old)} recorded, {len(states_new)} re-run)")
    return not problems, problems


def watch_in_gui(logs: list[LogContents], speed: float = 1.0) -> None:
    """Re-drive the robot in pybullet's GUI from the recorded joint states."""
    from devstages.sim.world import World

    meta = logs[0].metadata.get("devstages.run", {})
    if "config_yaml" not in meta:
        raise InputError(str(logs[0].path), "", "the log has no devstages.run metadata")
    with tempfile.TemporaryDirectory() as tmp:
        cfg = config_from_log(meta, Path(tmp))
    world = World.open(cfg.scene, cfg.robot_dir, seed=cfg.seed, gui=True)
    try:
        previous = None
        for log in logs:
            for msg in log.on("/robot/joint_state"):
                if previous is not None:
                    time.sleep(max(0.0, (msg.log_time_ns - previous) / 1e9 / speed))
                previous = msg.log_time_ns
                for group in msg.data["groups"]:
                    world.set_joints(group["name"], group["position"])
    finally:
        world.close()


def validate(path: Path) -> int:
    """Every log of a run against its declared schemas; 0 when all messages are valid."""
    try:
        from devstages.record.validate import validate_log
        import jsonschema  # noqa: F401
    except ImportError:
        raise InputError("--validate", "", "needs the jsonschema package "
                         "(pip install devstages[test])") from None
    bad = 0
    for file in log_files(path):
        check = validate_log(file)
        for problem in check.problems:
            print(f"validate: {file.name}: {problem}")
        print(f"validate: {file.name}: {check.summary()}"
              + (f" (the log ends early: {check.ended_early})" if check.ended_early else ""))
        bad += not check.ok
    print("validate: OK" if not bad else "validate: INVALID")
    return 1 if bad else 0


def main(args) -> int:
    pattern = args.topic
    keep = (lambda topic: topic == "/run/events" or topic == "/robot/joint_state"
            or (pattern is not None and fnmatch.fnmatch(topic, pattern)))
    logs = read_logs(args.log, keep)
    t = timeline(logs)
    for line in t["warnings"]:
        print(f"devstages: warning: {line}", file=sys.stderr)
    if pattern is not None:
        for log in logs:
            for msg in log.messages:
                if fnmatch.fnmatch(msg.topic, pattern):
                    print(json.dumps({"topic": msg.topic, "log_time_ns": msg.log_time_ns,
                                      "data": msg.data}))
        if not any(fnmatch.fnmatch(topic, pattern) for log in logs for topic in log.topics):
            print(f"devstages: no topic matches '{pattern}'", file=sys.stderr)
    elif args.json:
        print(json.dumps(t, indent=2))
    else:
        print(format_timeline(t))
    if args.gui:
        if not args.speed > 0:
            raise InputError("--speed", "", f"expected a positive number, got {args.speed}")
        watch_in_gui(logs, speed=args.speed)
    if getattr(args, "validate", False):
        code = validate(args.log)
        if code or not args.verify:
            return code
    if args.verify:
        ok, problems = verify(logs)
        for p in problems:
            print(f"verify: {p}")
        print("verify: MATCH" if ok else "verify: MISMATCH")
        return 0 if ok else 1
    return 0
