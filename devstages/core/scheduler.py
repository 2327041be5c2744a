"""Run a curriculum: stages in order, each gated on its measured metrics before the next starts.

Writes into the run folder: run.mcap (or run-resume-N.mcap), summary.json (rewritten after every
stage, so a crash leaves one), config.yaml (resolved), products/ and plots/.
"""

from __future__ import annotations

import json
import math
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import yaml

from devstages.config.errors import InputError
from devstages.config.model import RunConfig, StageEntry
from devstages.core.context import RunContext, stage_seed
from devstages.core.products import product_class
from devstages.core.progress import Progress
from devstages.core.versions import versions
from devstages.record.scene import SceneLogger
from devstages.record.writer import Recorder
from devstages.stages.registry import stage_class


class StageDefect(RuntimeError):
    """A stage broke its contract (missing metric, product not provided): a bug, not bad input."""


@dataclass
class ResumeState:
    summary: dict
    passed: list[dict]  # summary entries of the stages kept from the earlier run, in order
    products: dict[str, Any] = field(default_factory=dict)
    logs: list[str] = field(default_factory=list)
    # why the first stage that is not kept runs again although it passed earlier (its stored
    # metrics fail the gate of the resumed config), by stage index
    rerun: dict[int, str] = field(default_factory=dict)


def write_json_atomic(path: Path, data: Any) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False, default=str) + "\n")
    os.replace(tmp, path)


def _json_number(value: float) -> float | None:
    return value if isinstance(value, (int, float)) and math.isfinite(value) else None


def evaluate_gate(entry: StageEntry, metrics: dict[str, float]) -> tuple[bool, dict, list[str]]:
    """(passed, per-metric detail, failure texts)."""
    detail, failures = {}, []
    for metric, bound in entry.gate.items():
        value = metrics.get(metric, float("nan"))
        ok = bound.holds(value)
        detail[metric] = {"value": _json_number(value), "min": bound.min, "max": bound.max,
                          "passed": ok}
        if not ok:
            failures.append(f"{metric} = {value:.4g}, needs {bound.describe()}")
    return not failures, detail, failures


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
    return {k: float("nan") if v is None else v for k, v in metrics.items()
            if v is None or isinstance(v, (int, float))}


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
        products.update(_load_products(run_dir, old))
        kept = dict(old, config=new_cfg["stages"][i], gate=detail)
        if old.get("gate") != detail:
            kept["gate_passed_earlier"] = old.get("gate")
        passed.append(kept)
    return ResumeState(summary=summary, passed=passed, products=products,
                       logs=list(summary.get("logs", [])), rerun=rerun)


def _load_products(run_dir: Path, record: dict) -> dict[str, Any]:
    loaded = {}
    types = record.get("product_types", {})
    for name, rel in record.get("products", {}).items():
        path = run_dir / rel
        try:
            cls = product_class(name, {name: types[name]} if name in types else None)
        except (ImportError, AttributeError, KeyError, ValueError):
            raise InputError(str(run_dir / "summary.json"), f"product_types.{name}",
                             f"unknown product type {types.get(name)!r}") from None
        try:
            loaded[name] = cls.load(path)
        except Exception as exc:  # noqa: BLE001 - a damaged product file is bad input
            raise InputError(str(path), "", f"cannot load product '{name}': "
                             f"{type(exc).__name__}: {exc}") from None
    return loaded


class Scheduler:
    def __init__(self, cfg: RunConfig, out_dir: Path, *, gui: bool = False,
                 progress: Progress | None = None, resume: ResumeState | None = None,
                 world_opener: Callable[[], Any] | None = None,
                 initial_products: dict[str, Any] | None = None) -> None:
        self.cfg = cfg
        self.products: dict[str, Any] = dict(initial_products or {})
        self.out_dir = Path(out_dir)
        self.gui = gui
        self.progress = progress or Progress(quiet=True)
        self.resume = resume
        self._world_opener = world_opener

    # -- set-up -----------------------------------------------------------------------------------
    def _log_name(self) -> str:
        if self.resume is None:
            return "run.mcap"
        n = 1
        while (self.out_dir / f"run-resume-{n}.mcap").exists():
            n += 1
        return f"run-resume-{n}.mcap"

    def _open_world(self, recorder: Recorder):
        from devstages.sim.world import World

        if self._world_opener is not None:
            world = self._world_opener()
        else:
            world = World.open(self.cfg.scene, self.cfg.robot_dir, seed=self.cfg.seed,
                               gui=self.gui)
        log = self.cfg.log
        if log.state_hz > 0:
            def log_state(t_ns: int) -> None:
                state = world.joint_state()
                recorder.write("/robot/joint_state", {
                    "timestamp": {"sec": t_ns // 10**9, "nsec": t_ns % 10**9},
                    "groups": [{"name": g, "joints": list(world.groups[g].joint_names),
                                "position": [float(x) for x in q]} for g, q in state.items()],
                }, t_ns, schema_name="devstages.JointState",
                    schema=_schema("JOINT_STATE_SCHEMA"))
            world.on_state(log_state, every_s=1.0 / log.state_hz)
        scene_log = SceneLogger(recorder, world)
        if log.tf_hz > 0:
            world.on_state(scene_log.tf, every_s=1.0 / log.tf_hz)
        if log.scene_hz > 0:
            world.on_state(scene_log.scene, every_s=1.0 / log.scene_hz)
        return world

    # -- the run ------------------------------------------------------------------------------------
    def run(self) -> dict:
        cfg = self.cfg
        self.out_dir.mkdir(parents=True, exist_ok=True)
        (self.out_dir / "products").mkdir(exist_ok=True)
        (self.out_dir / "plots").mkdir(exist_ok=True)
        resolved = cfg.plain()
        self._stage_configs = resolved["stages"]
        resolved_text = yaml.safe_dump(resolved, sort_keys=False)
        log_name = self._log_name()
        # config.yaml is the config of run.mcap; a resumed part keeps its own beside its log
        config_name = ("config.yaml" if self.resume is None
                       else log_name.replace("run-", "config-").replace(".mcap", ".yaml"))
        (self.out_dir / config_name).write_text(resolved_text)
        recorder = Recorder(self.out_dir / log_name, compression=cfg.log.compression,
                            chunk_kib=cfg.log.chunk_kib, flush_s=cfg.log.flush_s,
                            image_format=cfg.log.image_format)
        vers = versions()
        recorder.metadata("devstages.run", {
            "config_name": cfg.name, "seed": str(cfg.seed), "config_yaml": resolved_text,
            "versions": json.dumps(vers), "resumed": str(self.resume is not None).lower(),
            "log": log_name, "robot_dir": str(cfg.robot_dir),
            "robot_sha256": cfg.robot_sha256})
        try:
            recorder.attach(cfg.source.name, cfg.source.read_bytes(), "application/yaml", 0)
        except OSError:
            pass
        recorder.attach("config.resolved.yaml", resolved_text.encode(), "application/yaml", 0)

        started = time.monotonic()
        previous_wall = float(self.resume.summary.get("wall_s", 0.0)) if self.resume else 0.0
        summary: dict = {
            "config": cfg.name, "config_file": str(cfg.source), "seed": cfg.seed,
            "robot": cfg.robot, "robot_sha256": cfg.robot_sha256, "passed": False,
            "status": "running", "wall_s": previous_wall,
            "failed": None, "stages": [], "logs": (self.resume.logs if self.resume else [])
            + [log_name], "versions": vers, "warnings": list(cfg.warnings)}
        if self.resume:
            self.products.update(self.resume.products)
        ctx = RunContext(world_opener=lambda: self._open_world(recorder), recorder=recorder,
                         log_config=cfg.log, products=self.products, out_dir=self.out_dir,
                         progress=self.progress, run_seed=cfg.seed)

        def save_summary() -> None:
            summary["wall_s"] = round(previous_wall + time.monotonic() - started, 3)
            write_json_atomic(self.out_dir / "summary.json", summary)

        def event(name: str, **fields) -> None:
            recorder.write("/run/events", encode_event(name, **fields), ctx.time_ns,
                           schema_name="devstages.Event", schema=_schema("EVENT_SCHEMA"))

        event("run_start", detail={"config": cfg.name, "seed": cfg.seed, "log": log_name,
                                   "resumed": self.resume is not None})
        save_summary()
        try:
            for index, entry in enumerate(cfg.stages):
                if self.resume is not None and index < len(self.resume.passed):
                    old = dict(self.resume.passed[index], resumed=True)
                    summary["stages"].append(old)
                    event("stage_resumed", stage=entry.label, stage_name=entry.stage,
                          passed=True, metrics=old.get("metrics", {}),
                          detail={"products": old.get("products", {})})
                    self.progress.message(f"[{index + 1}/{len(cfg.stages)}] {entry.label}: "
                                          "passed earlier, products loaded")
                    continue
                record = self._run_stage(index, entry, ctx, event, save_summary, summary)
                if not record["passed"]:
                    summary["status"] = "failed"
                    break
            else:
                summary["passed"] = True
                summary["status"] = "passed"
        except KeyboardInterrupt:
            summary["status"] = "interrupted"
            raise
        except BaseException as exc:
            summary["status"] = "error"
            summary["error"] = f"{type(exc).__name__}: {exc}"
            recorder.log_line("error", traceback.format_exc(), ctx.time_ns)
            raise
        finally:
            event("run_end", passed=bool(summary["passed"]),
                  detail={"status": summary["status"], "failed": summary["failed"]})
            save_summary()
            ctx.close()
            recorder.close()
            self._write_report()
        return summary

    def _write_report(self) -> None:
        """report.html beside summary.json."""
        from devstages.html_report import write_report_after

        write_report_after(self.out_dir, self.progress.message)

    def _run_stage(self, index: int, entry: StageEntry, ctx: RunContext, event, save_summary,
                   summary: dict) -> dict:
        cls = stage_class(entry.stage, self.cfg.stage_table)
        # metrics, gate and passed are the last attempt's; attempt_history has every attempt
        record = {"name": entry.label, "stage": entry.stage, "passed": False, "attempts": 0,
                  "wall_s": 0.0, "metrics": {}, "gate": {}, "products": {},
                  "config": self._stage_configs[index], "attempt_history": []}
        rerun_reason = self.resume.rerun.get(index) if self.resume is not None else None
        if rerun_reason:
            record["rerun_reason"] = rerun_reason
            self.progress.message(f"[{index + 1}/{len(self.cfg.stages)}] {entry.label}: "
                                  f"{rerun_reason}")
            ctx.recorder.log_line("warning", f"{entry.label}: {rerun_reason}", ctx.time_ns,
                                  name=entry.label)
        summary["stages"].append(record)
        stage_started = time.monotonic()
        stage_cpu_started = time.process_time()  # beside wall time: a shared machine inflates it
        ctx.begin(entry.label, entry.stage, index, 1)
        ctx.provided = {}
        ctx.set_gate(entry.gate)
        if cls.needs_world:
            ctx.world.reset(stage_seed(self.cfg.seed, index))
        event("stage_start", stage=entry.label, stage_name=entry.stage,
              detail={"index": index, "max_attempts": entry.max_attempts})
        stage = cls(entry.params, ctx)
        for attempt in range(1, entry.max_attempts + 1):
            ctx.begin(entry.label, entry.stage, index, attempt)
            self.progress.stage_start(index, len(self.cfg.stages), entry.label, attempt,
                                      entry.max_attempts)
            event("attempt_start", stage=entry.label, attempt=attempt)
            ctx.recorder.log_line("info", f"{entry.label}: attempt {attempt} of "
                                  f"{entry.max_attempts} starts", ctx.time_ns, name=entry.label)
            attempt_started = time.monotonic()
            metrics = self._checked_metrics(cls, entry, stage.run(ctx, attempt))
            passed, gate_detail, failures = evaluate_gate(entry, metrics)
            record.update(attempts=attempt, metrics={k: _json_number(v)
                                                     for k, v in metrics.items()},
                          gate=gate_detail, passed=passed,
                          wall_s=round(time.monotonic() - stage_started, 3),
                          cpu_s=round(time.process_time() - stage_cpu_started, 3))
            record["attempt_history"].append({
                "attempt": attempt, "passed": passed, "metrics": record["metrics"],
                "gate": gate_detail, "wall_s": round(time.monotonic() - attempt_started, 3)})
            ctx.recorder.write(f"/{entry.label}/metrics",
                               {"attempt": attempt, **record["metrics"]}, ctx.time_ns)
            event("gate", stage=entry.label, attempt=attempt, passed=passed,
                  metrics=record["metrics"], gate=gate_detail,
                  wall_s=round(time.monotonic() - attempt_started, 3))
            verdict = "; ".join(failures) if failures else _gate_text(gate_detail)
            self.progress.stage_end(entry.label, passed, time.monotonic() - attempt_started,
                                    verdict)
            ctx.recorder.log_line("info" if passed else "warning",
                                  f"{entry.label}: attempt {attempt} "
                                  f"{'passed' if passed else 'failed'} its gate: {verdict}",
                                  ctx.time_ns, name=entry.label)
            if passed:
                break
            save_summary()
        if record["passed"]:
            record["products"] = self._save_products(cls, entry, ctx, event)
            record["product_types"] = {
                name: f"{type(ctx.provided[name]).__module__}:{type(ctx.provided[name]).__name__}"
                for name in record["products"]}
        else:
            metric, info = next((m, d) for m, d in gate_detail.items() if not d["passed"])
            threshold = info["min"] if info["min"] is not None and (
                info["value"] is None or info["value"] < info["min"]) else info["max"]
            summary["failed"] = {"stage": entry.label, "metric": metric, "value": info["value"],
                                 "threshold": threshold, "attempts": record["attempts"],
                                 "reason": "; ".join(failures)}
        event("stage_end", stage=entry.label, stage_name=entry.stage, passed=record["passed"],
              metrics=record["metrics"], wall_s=record["wall_s"])
        save_summary()
        return record

    def _checked_metrics(self, cls, entry: StageEntry, metrics: Any) -> dict[str, float]:
        if not isinstance(metrics, dict):
            raise StageDefect(f"stage '{entry.stage}' returned {type(metrics).__name__}, "
                              "not a dict of metrics")
        missing = [m for m in cls.metric_names(entry.params) if m not in metrics]
        if missing:
            raise StageDefect(f"stage '{entry.stage}' did not return metrics: "
                              f"{', '.join(missing)}")
        out = {}
        for name, value in metrics.items():
            try:
                out[name] = float(value)
            except (TypeError, ValueError):
                raise StageDefect(f"stage '{entry.stage}' metric '{name}' is not a number: "
                                  f"{value!r}") from None
        return out

    def _save_products(self, cls, entry: StageEntry, ctx: RunContext, event) -> dict[str, str]:
        saved = {}
        for name in cls.provides:
            if name not in ctx.provided:
                raise StageDefect(f"stage '{entry.stage}' passed but did not provide '{name}'")
            product = ctx.provided[name]
            path = Path(product.save(self.out_dir / "products" / name))
            rel = str(path.relative_to(self.out_dir))
            saved[name] = rel
            ctx.products[name] = product
            ctx.recorder.attach(f"products/{path.name}", path.read_bytes(),
                                "application/octet-stream", ctx.time_ns)
            event("product", stage=entry.label, detail={"name": name, "file": rel})
        return saved


def encode_event(name: str, *, metrics: dict | None = None, gate: dict | None = None,
                 detail: dict | None = None, **fields) -> dict:
    """An event message whose every object has fixed properties (Foxglove's JSON-schema parser
    rejects free-form objects): metrics and gate as lists, details as JSON text."""
    message = {"event": name, **fields}
    if metrics is not None:
        message["metrics"] = [{"name": k, "value": v} for k, v in metrics.items()]
    if gate is not None:
        message["gate"] = [{"metric": k, **d} for k, d in gate.items()]
    if detail is not None:
        message["detail_json"] = json.dumps(detail, sort_keys=True, default=str)
    return message


def decode_event(message: dict) -> dict:
    """The inverse of encode_event, for readers."""
    out = dict(message)
    out["metrics"] = {m["name"]: m["value"] for m in message.get("metrics", [])}
    out["gate"] = {g["metric"]: {k: v for k, v in g.items() if k != "metric"}
                   for g in message.get("gate", [])}
    out["detail"] = json.loads(message.get("detail_json", "{}"))
    return out


def _gate_text(detail: dict) -> str:
    return "  ".join(f"{m}={d['value']:.4g}" if d["value"] is not None else f"{m}=nan"
                     for m, d in detail.items())


def _schema(name: str) -> dict:
    from devstages.record import schemas

    return getattr(schemas, name)
