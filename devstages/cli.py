"""The command line: parse, call the library, print. `main(argv) -> exit code` for tests."""

from __future__ import annotations

import datetime as dt
import sys
from pathlib import Path
from typing import Sequence

from devstages.cli_parser import UsageError, build_parser
from devstages.config.errors import InputError

EXIT_OK, EXIT_GATE_FAILED, EXIT_BAD_INPUT, EXIT_CRASH = 0, 1, 2, 3


def _default_run_dir(name: str) -> Path:
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    folder = Path("runs") / f"{name}-{stamp}"
    n = 2
    while folder.exists():  # two runs started in the same second
        folder = Path("runs") / f"{name}-{stamp}-{n}"
        n += 1
    return folder


def cmd_run(args) -> int:
    from devstages.config.loader import load_config
    from devstages.core.progress import Progress
    from devstages.core.resume import load_resume
    from devstages.core.scheduler import Scheduler
    from devstages.report import final_table

    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"seed={args.seed}")
    cfg = load_config(args.config, overrides)
    _print_warnings(cfg)
    out_dir, resume, lock = _hold_run_folder(args, cfg, load_resume)
    progress = Progress(quiet=args.quiet)
    try:
        summary = _run_and_report(Scheduler(cfg, out_dir, gui=args.gui, progress=progress,
                                            resume=resume), out_dir, progress)
    except InputError:
        raise
    except KeyboardInterrupt:
        if not (out_dir / "summary.json").is_file():
            raise  # stopped before the run folder was begun
        print(f"devstages: interrupted; {out_dir} keeps its log and summary (continue with "
              "--resume)", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - a bug in a stage: show it, keep exit codes distinct
        import traceback

        traceback.print_exc()
        kept = (f"{out_dir} keeps its log and summary (continue with --resume once fixed)"
                if (out_dir / "summary.json").is_file() else f"nothing was written to {out_dir}")
        print(f"devstages: the run crashed ({type(exc).__name__}: {exc}); {kept}",
              file=sys.stderr)
        return EXIT_CRASH
    finally:
        lock.release()
    print(final_table(summary))
    print(f"run folder: {out_dir}")
    if summary["passed"]:
        return EXIT_OK
    failed = summary["failed"] or {}
    print(f"stopped: stage '{failed.get('stage')}' failed its gate after "
          f"{failed.get('attempts')} attempt(s): {failed.get('reason')}", file=sys.stderr)
    return EXIT_GATE_FAILED


def _hold_run_folder(args, cfg, load_resume):
    """The run folder, the resumed state and the folder's lock, every check done before
    anything is written: the folder is usable, empty (a new run) and no other run writes it."""
    from devstages.core.run_folder import FolderBusy, RunFolderLock, create_folder, \
        folder_problem, holds_only_lock

    resume = None
    if args.resume is not None:
        if args.out is not None and args.out.resolve() != args.resume.resolve():
            raise InputError("--out", "", "--resume continues in its own folder; drop --out")
        out_dir, key = args.resume, "--resume"
        _refuse_if_held(out_dir, key)
        resume = load_resume(out_dir, cfg)
    else:
        out_dir, key = args.out or _default_run_dir(cfg.name), "--out"
        problem = folder_problem(out_dir)
        if problem:
            raise InputError(str(out_dir), key, problem)
        _refuse_if_held(out_dir, key)
        if out_dir.exists() and not holds_only_lock(out_dir):
            raise InputError(str(out_dir), key, "folder exists and is not empty; choose "
                             "another --out or continue it with --resume")
        problem = create_folder(out_dir)
        if problem:
            raise InputError(str(out_dir), key, problem)
    lock = RunFolderLock(out_dir)
    try:
        lock.acquire("devstages resume" if resume is not None else "devstages run")
    except FolderBusy as busy:
        raise InputError(str(out_dir), key, _busy_text(str(busy))) from None
    return out_dir, resume, lock


def _refuse_if_held(out_dir: Path, key: str) -> None:
    from devstages.core.run_folder import RunFolderLock

    holder = RunFolderLock.holder(out_dir)
    if holder is not None:
        raise InputError(str(out_dir), key, _busy_text(holder))


def _busy_text(holder: str) -> str:
    return (f"another run is writing this folder: {holder}; wait for it or stop it (Ctrl-C) "
            "first")


def _run_and_report(scheduler, out_dir: Path, progress) -> dict:
    """The run, then report.html beside its summary, also when the run was interrupted or
    crashed (the summary says so); a report that cannot be drawn is a warning line (shown
    with --quiet too)."""
    from devstages.html_report import write_report_after

    try:
        return scheduler.run()
    finally:
        if (out_dir / "summary.json").is_file():
            write_report_after(out_dir, _warn)


def _warn(line: str) -> None:
    print(f"devstages: warning: {line}", file=sys.stderr)


def cmd_validate(args) -> int:
    from devstages.config.loader import load_config

    cfg = load_config(args.config, args.overrides)
    _print_warnings(cfg)
    if args.print_config:
        import yaml

        print(yaml.safe_dump(cfg.plain(), sort_keys=False), end="")
        return EXIT_OK
    labels = ", ".join(f"{s.label} ({s.stage})" for s in cfg.stages)
    print(f"{args.config}: ok: {cfg.name}, seed {cfg.seed}, robot {cfg.robot}, "
          f"{len(cfg.stages)} stage(s): {labels}")
    return EXIT_OK


def _print_warnings(cfg) -> None:
    for line in cfg.warnings:
        print(f"devstages: warning: {line}", file=sys.stderr)


def cmd_stages(args) -> int:
    """The listing; a stage or product type that cannot be used is printed as such, and each
    problem is one line on stderr with exit 2 (bad input: a broken plugin is installed)."""
    import json

    from devstages.report import product_rows, products_text, stages_listing

    if args.products:
        if args.names:
            raise InputError("--products", "", "lists every product type; drop the names")
        rows, errors, warnings = product_rows()
        print(json.dumps(rows, indent=2) if args.json else products_text(rows))
    else:
        text, errors, warnings = stages_listing(as_json=args.json, names=tuple(args.names))
        print(text)
    for line in warnings:
        print(f"devstages: warning: {line}", file=sys.stderr)
    for line in errors:
        print(f"devstages: {line}", file=sys.stderr)
    return EXIT_BAD_INPUT if errors else EXIT_OK


def cmd_replay(args) -> int:
    from devstages import replay

    return replay.main(args)


def cmd_report(args) -> int:
    from devstages.html_report import write_report

    print(f"report: {write_report(args.folder, args.out, warn=_warn)}")
    return EXIT_OK


def cmd_look(args) -> int:
    from devstages.config.loader import load_config
    from devstages.sim.look import look

    cfg = load_config(args.config)
    figures = look(cfg.scene, cfg.robot_dir, cfg.seed, args.out)
    for key, value in figures.items():
        print(f"{key}: {value}")
    return EXIT_OK


def cmd_sweep(args) -> int:
    from devstages.stages.registry import STAGES
    from devstages.sweep.driver import Sweep, SweepProgress
    from devstages.sweep.plan import build_plan
    from devstages.sweep.task import stage_table_strings

    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise InputError("--workers", "", f"expected 1 to 1024, got {args.workers}")
    if args.address and args.backend != "ray":
        raise InputError("--address", "", "only with --backend ray")
    if args.backend == "ray":
        from devstages.sweep.ray_backend import RayBackend, import_ray

        import_ray()  # a missing extra is bad input, before anything runs

        def backend():
            return RayBackend(args.workers, args.address)
    else:
        from devstages.sweep.local import LocalBackend

        def backend():
            return LocalBackend(args.workers)
    plan = build_plan(args.config, args.seeds, args.grid, args.overrides)
    for line in plan.warnings:
        print(f"devstages: warning: {line}", file=sys.stderr)
    out_dir = args.out or _default_run_dir(f"sweep-{plan.config_name}")
    from devstages.core.run_folder import folder_problem
    from devstages.core.signals import install_stop_handlers

    problem = folder_problem(out_dir)
    if problem:
        raise InputError(str(out_dir), "--out", problem)
    install_stop_handlers(hold_after_first=False)  # Ctrl-C again kills the runs at once
    sweep = Sweep(plan, out_dir, backend, stage_table=stage_table_strings(STAGES),
                  backend_name=args.backend, rerun_crashed=args.rerun_crashed,
                  progress=SweepProgress(len(plan.runs), quiet=args.quiet))
    try:
        data = sweep.run()
    except KeyboardInterrupt:
        print(f"devstages: sweep interrupted; {out_dir} keeps every finished run: the same "
              "command finishes it", file=sys.stderr)
        return 130
    print(data["table"])
    print(f"sweep folder: {out_dir}  ({data['runs_passed']}/{data['runs_total']} runs passed)")
    print(_sweep_timing_line(data))
    return EXIT_OK if data["runs_passed"] == data["runs_total"] else EXIT_GATE_FAILED


def _sweep_timing_line(data: dict) -> str:
    """The sweep's wall time against the sum of its runs' times (the speed-up)."""
    runs = sum(i.get("runs") or 0 for i in data["invocations"])
    if not runs:
        return "sweep time: no run ran in this folder's invocations"
    sum_s = sum(i.get("sum_run_wall_s") or 0.0 for i in data["invocations"])
    speed = f", speed-up {data['speedup']:.2f}x" if data["speedup"] else ""
    over = f" over {len(data['invocations'])} invocations" if len(data["invocations"]) > 1 \
        else ""
    return (f"sweep time: {data['wall_s']:.1f} s wall{over} for {runs} run(s) whose times sum "
            f"to {sum_s:.1f} s{speed}")


def cmd_bench(args) -> int:
    from devstages.bench.command import main as bench_main

    return bench_main(args)


COMMANDS = {"run": cmd_run, "validate": cmd_validate, "stages": cmd_stages,
            "replay": cmd_replay, "report": cmd_report, "look": cmd_look, "bench": cmd_bench,
            "sweep": cmd_sweep}


def main(argv: Sequence[str] | None = None) -> int:
    from devstages.core.signals import install_stop_handlers

    # before anything is read or written: a SIGTERM during start-up stops like Ctrl-C (exit 130)
    restore_signals = install_stop_handlers()
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except UsageError as exc:
        print(f"{exc.usage}devstages: {exc.message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except InputError as exc:
        print(f"devstages: {exc.line()}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:  # before a run folder was begun (a run's own says where it is)
        print("devstages: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `devstages replay --topic ... | head`: the reader has had enough
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    finally:
        restore_signals()


def entry_point() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry_point()
