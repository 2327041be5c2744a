"""Run a curriculum: stages in order, each gated on its measured metrics before the next starts.

Writes into the run folder: run.mcap (or run-resume-N.mcap), summary.json (rewritten after every
stage, so a crash leaves one), config.yaml (resolved), products/ and plots/.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from pathlib import Path
from typing import Any, Callable

import yaml

from devstages.config.model import RunConfig, StageEntry
from devstages.core.context import RunContext, stage_seed
from devstages.core.events import encode_event
from devstages.core.gates import evaluate_gate, json_metric, metric_value
from devstages.core.progress import Progress
from devstages.core.resume import ResumeState
from devstages.core.signals import defer_stops
from devstages.core.versions import versions
from devstages.record.scene import SceneLogger
from devstages.record.schemas import metrics_message, metrics_schema
from devstages.record.writer import Recorder
from devstages.stages.registry import stage_class


class StageDefect(RuntimeError):
    """A stage broke its contract (missing metric, product not provided): a bug, not bad input."""


class StageExited(StageDefect):
    """A stage raised SystemExit (sys.exit, exit()): the run crashed, whatever the exit code
    asked for, so that neither 0 (passed) nor 1 (gate failed) can come from a stage."""


def write_json_atomic(path: Path, data: Any) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False, default=str) + "\n")
    os.replace(tmp, path)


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
            joint_names = {g: list(world.groups[g].joint_names) for g in world.groups}
            schema = _schema("JOINT_STATE_SCHEMA")

            def log_state(t_ns: int) -> None:
                state = world.joint_state()
                recorder.write("/robot/joint_state", {
                    "timestamp": {"sec": t_ns // 10**9, "nsec": t_ns % 10**9},
                    "groups": [{"name": g, "joints": joint_names[g], "position": q.tolist()}
                               for g, q in state.items()],
                }, t_ns, schema_name="devstages.JointState", schema=schema)
            world.on_state(log_state, every_s=1.0 / log.state_hz)
        scene_log = SceneLogger(recorder, world)
        if log.tf_hz > 0:
            world.on_state(scene_log.tf, every_s=1.0 / log.tf_hz)
        if log.scene_hz > 0:
            world.on_state(scene_log.scene, every_s=1.0 / log.scene_hz)
        if self.resume is not None:
            # the stages to run start at the time they started at in the run being resumed
            ends = [r["world_steps_end"] for r in self.resume.passed if "world_steps_end" in r]
            if ends:
                world.continue_clock(ends[-1])
        return world

    # -- the run ------------------------------------------------------------------------------------
    def run(self) -> dict:
        release_stops = defer_stops()  # a stop while setting up waits for the summary
        try:
            return self._run(release_stops)
        finally:
            release_stops()

    def _run(self, release_stops: Callable[[], None]) -> dict:
        cfg = self.cfg
        self.out_dir.mkdir(parents=True, exist_ok=True)
        (self.out_dir / "products").mkdir(exist_ok=True)
        (self.out_dir / "plots").mkdir(exist_ok=True)
        log_name = self._log_name()
        recorder, vers = self._open_log(log_name)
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
            release_stops()  # a signal held back until now stops the run here, cleanly
            try:
                self._run_stages(ctx, event, save_summary, summary)
            except SystemExit as exc:
                raise StageExited(f"a stage ended the process (SystemExit({exc.code!r}))"
                                  f"{_during(summary)}") from None
        except KeyboardInterrupt:
            summary["status"] = "interrupted"
            raise
        except BaseException as exc:
            summary["status"] = "error"
            summary["error"] = f"{type(exc).__name__}: {exc}"
            recorder.log_line("error", traceback.format_exc(), ctx.time_ns)
            raise
        finally:
            release_after_closing = defer_stops()  # a second Ctrl-C waits for the log to close
            try:
                event("run_end", passed=bool(summary["passed"]),
                      detail={"status": summary["status"], "failed": summary["failed"]})
                save_summary()
                ctx.close()
                recorder.close()
                self._write_layout(recorder.topics)
            finally:
                release_after_closing()
        return summary

    def _write_layout(self, topics: dict[str, str]) -> None:
        """foxglove_layout.json: a Foxglove layout of the topics this run folder's logs have
        (Layouts -> Import from file)."""
        from devstages.record.layout import LAYOUT_FILE, layout_text
        from devstages.record.reader import read_log

        names = list(topics)
        for earlier in (self.resume.logs if self.resume is not None else []):
            try:
                names += [t for t in read_log(self.out_dir / earlier, keep=lambda t: False).topics
                          if t not in topics]
            except Exception:  # noqa: BLE001 - an unreadable earlier log adds no topics
                continue
        (self.out_dir / LAYOUT_FILE).write_text(layout_text(self.cfg, dict.fromkeys(names)))

    def _open_log(self, log_name: str) -> tuple[Recorder, dict]:
        """The resolved config beside the log, the log opened with its metadata and the config
        files attached; (recorder, versions)."""
        cfg = self.cfg
        resolved = cfg.plain()
        self._stage_configs = resolved["stages"]
        resolved_text = yaml.safe_dump(resolved, sort_keys=False)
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
        return recorder, vers

    def _run_stages(self, ctx: RunContext, event, save_summary, summary: dict) -> None:
        """Each stage in order (a resumed run's passed stages kept) until one fails its gate."""
        cfg = self.cfg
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
                return
        summary["passed"] = True
        summary["status"] = "passed"

    def _run_stage(self, index: int, entry: StageEntry, ctx: RunContext, event, save_summary,
                   summary: dict) -> dict:
        cls = stage_class(entry.stage, self.cfg.stage_table)
        record = self._stage_record(index, entry, ctx)
        summary["stages"].append(record)
        stage_started = time.monotonic()
        stage_cpu_started = time.process_time()  # beside wall time: a shared machine inflates it
        ctx.begin(entry.label, entry.stage, index, 1)
        ctx.provided = {}
        ctx.set_gate(entry.gate)
        ctx.set_topics(cls.topics)
        if cls.needs_world:
            ctx.world.reset(stage_seed(self.cfg.seed, index))
        cost_before = _world_cost(ctx)
        event("stage_start", stage=entry.label, stage_name=entry.stage,
              detail={"index": index, "max_attempts": entry.max_attempts})
        stage = cls(entry.params, ctx)
        for attempt in range(1, entry.max_attempts + 1):
            failures = self._run_attempt(stage, cls, index, entry, attempt, ctx, event, record,
                                         stage_started, stage_cpu_started)
            if record["passed"]:
                break
            save_summary()
        if record["passed"]:
            record["products"] = self._save_products(cls, entry, ctx, event)
            record["product_types"] = {
                name: f"{type(ctx.provided[name]).__module__}:{type(ctx.provided[name]).__name__}"
                for name in record["products"]}
        else:
            summary["failed"] = _failure(entry.label, record, failures)
        if ctx.world_is_open:  # where a resume of this run sets the clock (continue_clock)
            record["world_steps_end"] = ctx.world.steps_done
        # what the stage paid the simulator for, over all its attempts (the bench's floor)
        cost_after = _world_cost(ctx)
        record.update({k: cost_after[k] - cost_before[k] for k in cost_after})
        event("stage_end", stage=entry.label, stage_name=entry.stage, passed=record["passed"],
              metrics=record["metrics"], wall_s=record["wall_s"])
        save_summary()
        return record

    def _stage_record(self, index: int, entry: StageEntry, ctx: RunContext) -> dict:
        """The stage's summary entry before its first attempt (a resume's rerun reason said)."""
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
        return record

    def _run_attempt(self, stage, cls, index: int, entry: StageEntry, attempt: int,
                     ctx: RunContext, event, record: dict, stage_started: float,
                     stage_cpu_started: float) -> list[str]:
        """One attempt: run, check its metrics, judge the gate, record and log it; the gate's
        failures (empty when it passed)."""
        ctx.begin(entry.label, entry.stage, index, attempt)
        self.progress.stage_start(index, len(self.cfg.stages), entry.label, attempt,
                                  entry.max_attempts)
        event("attempt_start", stage=entry.label, attempt=attempt)
        ctx.recorder.log_line("info", f"{entry.label}: attempt {attempt} of "
                              f"{entry.max_attempts} starts", ctx.time_ns, name=entry.label)
        attempt_started = time.monotonic()
        metrics = self._checked_metrics(cls, entry, stage.run(ctx, attempt))
        passed, gate_detail, failures = evaluate_gate(entry, metrics)
        record.update(attempts=attempt, metrics={k: json_metric(v) for k, v in metrics.items()},
                      gate=gate_detail, passed=passed,
                      wall_s=round(time.monotonic() - stage_started, 3),
                      cpu_s=round(time.process_time() - stage_cpu_started, 3))
        record["attempt_history"].append({
            "attempt": attempt, "passed": passed, "metrics": record["metrics"],
            "gate": gate_detail, "wall_s": round(time.monotonic() - attempt_started, 3)})
        metrics_topic = f"/{entry.label}/metrics"
        if not ctx.recorder.declared(metrics_topic):
            names = dict.fromkeys([*cls.metric_names(entry.params), *record["metrics"]])
            ctx.recorder.declare(metrics_topic, metrics_schema(
                f"devstages.{entry.stage}.metrics", names))
        ctx.recorder.write(metrics_topic, metrics_message(attempt, record["metrics"]),
                           ctx.time_ns)
        event("gate", stage=entry.label, attempt=attempt, passed=passed,
              metrics=record["metrics"], gate=gate_detail,
              wall_s=round(time.monotonic() - attempt_started, 3))
        verdict = "; ".join(failures) if failures else _gate_text(gate_detail)
        self.progress.stage_end(entry.label, passed, time.monotonic() - attempt_started, verdict)
        ctx.recorder.log_line("info" if passed else "warning",
                              f"{entry.label}: attempt {attempt} "
                              f"{'passed' if passed else 'failed'} its gate: {verdict}",
                              ctx.time_ns, name=entry.label)
        return failures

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


def _world_cost(ctx: RunContext) -> dict[str, int]:
    """Stereo pairs rendered and physics steps simulated so far (none before the world opens)."""
    world = ctx.world if ctx.world_is_open else None
    return {"stereo_pairs": int(getattr(world, "stereo_pairs_rendered", 0)),
            "physics_steps": int(getattr(world, "physics_steps_simulated", 0))}


def _failure(label: str, record: dict, failures: list[str]) -> dict:
    """summary.json's `failed`: the first failing metric of the last attempt's gate."""
    metric, info = next((m, d) for m, d in record["gate"].items() if not d["passed"])
    value = metric_value(info["value"])
    threshold = info["min"] if info["min"] is not None and not value >= info["min"] \
        else info["max"]
    return {"stage": label, "metric": metric, "value": info["value"], "threshold": threshold,
            "attempts": record["attempts"], "reason": "; ".join(failures)}


def _gate_text(detail: dict) -> str:
    return "  ".join(f"{m}={d['value']:.4g}" if isinstance(d["value"], float)
                     else f"{m}={d['value']}" for m, d in detail.items())


def _during(summary: dict) -> str:
    """' in stage X' for the stage that was running, if any."""
    stages = summary.get("stages") or []
    return f" in stage '{stages[-1]['name']}'" if stages else ""


def _schema(name: str) -> dict:
    from devstages.record import schemas

    return getattr(schemas, name)
