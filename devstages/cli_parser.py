"""The command line's grammar: every command, its arguments and their help (`build_parser`).
`devstages.cli` parses with it and runs the command."""

from __future__ import annotations

import argparse
from pathlib import Path

from devstages.config.errors import InputError

DESCRIPTION = ("Run, check, replay, report, sweep and time gated curricula of the D5.2 developmental "
               "pathway in pybullet, logged to MCAP.")


BENCH_HELP = """Measure the curricula and each layer on this machine, print the figures, and
optionally keep them as a results file that a later `--compare` judges.

The curricula (configs/quick.yaml, pathway.yaml, pathway_realistic.yaml and
pathway_noisiest.yaml, or --config), each over --seeds N seeds (the config's seed and the N-1
after it): every stage's gate metrics with their spread over the seeds (the value at the config's
seed, median, min, max); the timing of the config's seed's run, which runs alone after the
others: wall and CPU time per run and per stage, stereo pairs rendered, physics steps, each
stage's floor (pairs x the CPU cost of a stereo pair + steps x the CPU cost of a physics step,
both measured on the curriculum's robot and scene) and its CPU over that floor, simulated time
and log size; the noisy pathways' cost as a ratio to the clean one. Each layer's own figures
(devstages/bench/<area>.py): rendering and physics steps, the reaching controller and the
reaching study (its gate metrics and D5.2's claims over the same seeds), the self-awareness
stages, near_space_map, reach and visual_grasp per trial, the reaching-imitation game per
round, watching a demonstration per frame, imitate_task per task.

The default of 3 seeds costs three times the CPU of one pass over the curricula and the
reaching study; with the default 2 workers the two other seeds run side by side and the
config's seed then alone, so the wall time is about twice one pass. --seeds 1 is one pass.

--out FILE.json writes the results file: every figure with its spread, its gate (and so which
direction is worse) and the command that measures it again; --results FILE.md writes it beside
the page generated from it (docs/results.md and docs/results.json for the full bench).
--compare FILE measures again what FILE holds (or the part --config, --curricula-only or --area
selects), on the seeds it holds, and exits 1 naming every gate metric that fell beyond its
stored spread (worse than the stored min of a `min` gate, above the stored max of a `max` gate;
a tolerance of 1e-6 relative, for float noise only), every claim that no longer holds and every
figure that is missing; timing figures are printed beside the stored ones and never fail. A
file that is not a results file: one line, exit 2."""


class UsageError(InputError):
    """A command line argparse refuses: the usage line is printed with it."""

    def __init__(self, usage: str, message: str) -> None:
        self.usage = usage
        super().__init__("", "", message)

    def line(self) -> str:
        return self.message


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage problem as the usage line and one line, exit code 2."""

    def error(self, message: str):  # noqa: D401 - argparse's API
        raise UsageError(self.format_usage(), message)


def build_parser() -> argparse.ArgumentParser:
    from devstages import __version__

    parser = _Parser(prog="devstages", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"devstages {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in (_add_run, _add_validate, _add_stages, _add_replay, _add_report, _add_look,
                _add_sweep, _add_bench):
        add(sub)
    return parser


def _add_run(sub) -> None:
    run = sub.add_parser("run", help="run a curriculum")
    run.add_argument("config", type=Path)
    run.add_argument("--out", type=Path, help="run folder (default runs/<name>-<UTC time>)")
    run.add_argument("--seed", type=int, help="override the config's seed")
    run.add_argument("--set", dest="overrides", action="append", default=[],
                     metavar="KEY.PATH=VALUE", help="override one config value (YAML typed)")
    run.add_argument("--resume", type=Path, metavar="DIR",
                     help="continue the run in DIR; stages that passed are not re-run")
    run.add_argument("--gui", action="store_true", help="open pybullet's GUI")
    run.add_argument("--quiet", action="store_true", help="print only the final table")


def _add_validate(sub) -> None:
    validate = sub.add_parser("validate", help="check a curriculum without simulating")
    validate.add_argument("config", type=Path)
    validate.add_argument("--set", dest="overrides", action="append", default=[],
                          metavar="KEY.PATH=VALUE")
    validate.add_argument("--print", dest="print_config", action="store_true",
                          help="print the resolved config (after extends and --set) as YAML")


def _add_stages(sub) -> None:
    stages = sub.add_parser("stages", help="list the registered stages and product types")
    stages.add_argument("names", nargs="*", metavar="NAME",
                        help="only these stages (registered names or package.module:Class)")
    stages.add_argument("--json", action="store_true")
    stages.add_argument("--products", action="store_true",
                        help="list the product types instead (name, class, where from)")


def _add_replay(sub) -> None:
    replay = sub.add_parser("replay", help="read, verify and re-watch a run log")
    replay.add_argument("log", type=Path, help="run.mcap, or a run folder")
    replay.add_argument("--json", action="store_true", help="the timeline as JSON")
    replay.add_argument("--topic", metavar="PATTERN", help="dump messages of matching topics "
                        "(glob, e.g. '/vergence/*')")
    replay.add_argument("--gui", action="store_true", help="re-drive the robot in the GUI")
    replay.add_argument("--speed", type=float, default=1.0,
                        help="with --gui: simulated seconds shown per wall second (default 1)")
    replay.add_argument("--verify", action="store_true",
                        help="re-run from the logged config and seed and compare")
    replay.add_argument("--validate", action="store_true",
                        help="check every message against its topic's declared JSON Schema "
                             "(needs the jsonschema package: pip install devstages[test])")


def _add_report(sub) -> None:
    report = sub.add_parser("report", help="write report.html for a run or a sweep folder")
    report.add_argument("folder", type=Path, metavar="RUN_DIR",
                        help="a run folder (summary.json) or a sweep folder (sweep.json)")
    report.add_argument("--out", type=Path, help="where to write it (default "
                        "RUN_DIR/report.html)")


def _add_look(sub) -> None:
    look = sub.add_parser("look", help="render a scene's eye and overview images")
    look.add_argument("config", type=Path)
    look.add_argument("--out", type=Path, default=Path("runs/look"))


def _add_sweep(sub) -> None:
    sweep = sub.add_parser("sweep", help="run a curriculum over seeds and grid values")
    sweep.add_argument("config", type=Path, metavar="CONFIG")
    sweep.add_argument("--seeds", type=int, required=True, metavar="N",
                       help="seeds per grid point: the config's seed and the N-1 after it "
                       "(1 to 1000)")
    sweep.add_argument("--grid", action="append", default=[], metavar="KEY.PATH=v1,v2,...",
                       help="a --set path and its values (YAML typed); repeat for a product")
    sweep.add_argument("--set", dest="overrides", action="append", default=[],
                       metavar="KEY.PATH=VALUE", help="override one value in every run")
    sweep.add_argument("--backend", choices=("local", "ray"), default="local",
                       metavar="local|ray", help="local (the default): a process pool on this "
                       "machine; ray: each run a Ray task, on --address or a local Ray")
    sweep.add_argument("--workers", type=int, metavar="K",
                       help="runs at once, 1 to 1024 (default: the CPUs of this machine or the "
                       "cluster)")
    sweep.add_argument("--address", metavar="RAY_ADDRESS",
                       help="with --backend ray: the cluster (default: a local Ray)")
    sweep.add_argument("--out", type=Path, metavar="DIR",
                       help="sweep folder (default runs/sweep-<name>-<UTC "
                       "time>); the same --out again runs only what is missing or unfinished")
    sweep.add_argument("--rerun-crashed", action="store_true",
                       help="also run again the runs that crashed (after a fix)")
    sweep.add_argument("--quiet", action="store_true", help="print only the final table")


def _add_bench(sub) -> None:
    from devstages.bench.runner import AREAS as BENCH_AREAS  # stdlib only: cheap to import

    bench = sub.add_parser("bench", help="time the curricula and each layer on this machine",
                           description=BENCH_HELP,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    bench.add_argument("--out", type=Path, metavar="FILE.json",
                       help="also write the results file (what --compare reads)")
    bench.add_argument("--results", type=Path, metavar="FILE.md",
                       help="also write the results file as FILE.json and the Markdown page "
                       "generated from it: commit, date (UTC), machine, and each figure under "
                       "the command that measures it again (docs/results.md is this page for "
                       "the full bench; written only when asked)")
    bench.add_argument("--seeds", type=int, metavar="N",
                       help="seeds per curriculum: the config's seed and the N-1 after it "
                       "(default 3; --compare uses the file's)")
    bench.add_argument("--workers", type=int, metavar="K",
                       help="runs of the other seeds at once, each its own process (default: "
                       "2, or 1 on a single CPU)")
    bench.add_argument("--compare", type=Path, metavar="FILE",
                       help="measure again what the results file FILE holds (or what --config, "
                       "--curricula-only or --area select of it) and exit 1 naming each figure "
                       "beyond its stored spread, each claim no longer holding")
    bench.add_argument("--area", action="append", metavar="NAME",
                       choices=[m.rsplit(".", 1)[1] for m in BENCH_AREAS],
                       help="time only this layer's figures, no curricula (repeatable): "
                       + ", ".join(m.rsplit(".", 1)[1] for m in BENCH_AREAS))
    bench.add_argument("--config", type=Path, default=None,
                       help="curriculum to time (default: configs/quick.yaml, pathway.yaml, "
                       "pathway_realistic.yaml and pathway_noisiest.yaml)")
    bench.add_argument("--curricula-only", action="store_true",
                       help="time only the curricula, not each layer's own figures (minutes less)")
