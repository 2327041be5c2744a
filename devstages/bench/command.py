"""`devstages bench` and `devstages bench --compare FILE`: measure, print, write the results file
(and the page generated from it), or measure again what a results file holds and judge it."""

from __future__ import annotations

import sys
from pathlib import Path

from devstages.bench import runner
from devstages.config.errors import InputError

EXIT_OK, EXIT_REGRESSED = 0, 1


def _seeds_and_workers(args) -> tuple[int | None, int]:
    seeds, workers = getattr(args, "seeds", None), getattr(args, "workers", None)
    if seeds is not None and seeds < 1:
        raise InputError("--seeds", "", f"expected at least 1, got {seeds}")
    if workers is not None and workers < 1:
        raise InputError("--workers", "", f"expected at least 1, got {workers}")
    return seeds, workers or runner.default_workers()


def _invocation(args, seeds: int) -> str:
    parts = ["devstages bench"]
    if args.config:
        parts.append(f"--config {runner._shown(args.config)}")
    if getattr(args, "curricula_only", False):
        parts.append("--curricula-only")
    parts += [f"--area {name}" for name in getattr(args, "area", None) or ()]
    parts.append(f"--seeds {seeds}")
    if getattr(args, "results", None):
        parts.append(f"--results {runner._shown(args.results)}")
    elif getattr(args, "out", None):
        parts.append(f"--out {runner._shown(args.out)}")
    return " ".join(parts)


def _document(groups: list[dict], invocation: str) -> dict:
    from devstages.bench.results_file import document
    from devstages.bench.results_page import date_text, git_commit, machine_info

    return document(groups, machine_info(), git_commit(), date_text(), invocation)


def _print(groups: list[dict], machine: dict) -> None:
    print(f"devstages bench on {machine['cores']} CPU(s), Python {machine['python']}")
    width = max((len(k) for g in groups for k in g["figures"]), default=0)
    for group in groups:
        print(f"{group['command']}:")
        for name, f in group["figures"].items():
            value = "nan" if f["value"] is None else f"{f['value']:.4g}"
            extra = (f"  median {f['median']:.4g} [{f['min']:.4g}, {f['max']:.4g}] over "
                     f"{f['n']} seed(s)" if f["kind"] == "gate" and f["min"] is not None else "")
            print(f"  {name.ljust(width)}  {value}{extra}")
        for name, c in group["claims"].items():
            print(f"  {name}: holds on {sum(c['holds'])} of {c['n']} seed(s)")
        for floor in group["floors"]:
            print(f"  floor of {floor['config']} (a stereo pair {floor['stereo_pair_cpu_ms']:.3g} "
                  f"ms, a physics step {floor['physics_step_cpu_ms']:.3g} ms of CPU):")
            for r in floor["stages"]:
                ratio = r["cpu_over_floor_ratio"]
                print(f"    {r['stage']:<16} CPU {r['cpu_s']:8.2f} s  pairs {r['stereo_pairs']:6d}  "
                      f"steps {r['physics_steps']:7d}  floor {r['floor_s']:7.2f} s  CPU/floor "
                      + (f"{ratio:.2f}" if ratio else "-"))


def main(args) -> int:
    if getattr(args, "compare", None):
        return compare_main(args)
    from devstages.bench.results_file import save
    from devstages.bench.results_page import write_page

    seeds, workers = _seeds_and_workers(args)
    seeds = seeds or runner.DEFAULT_SEEDS
    groups = runner.collect_groups(args.config, areas=not getattr(args, "curricula_only", False),
                                   only_areas=tuple(getattr(args, "area", None) or ()),
                                   seeds=seeds, workers=workers)
    data = _document(groups, _invocation(args, seeds))
    _print(groups, data["machine"])
    if args.out:
        save(Path(args.out), data)
        print(f"results file: {args.out}")
    if getattr(args, "results", None):
        page = Path(args.results)
        save(page.with_suffix(".json"), data)
        write_page(page, data)
        print(f"results page: {page} (from {page.with_suffix('.json')})")
    sys.stdout.flush()
    return EXIT_OK


def _selected(path: Path, data: dict, args) -> list[dict]:
    config, areas = args.config, tuple(getattr(args, "area", None) or ())
    groups = []
    for group in data["groups"]:
        kind = group["measure"]["kind"]
        if config is not None:
            keep = kind == "curriculum" and runner.resolve_stored(
                group["measure"]["config"]).resolve() == Path(config).resolve()
        elif areas:
            keep = kind == "area" and group["measure"]["area"] in areas
        elif getattr(args, "curricula_only", False):
            keep = kind in ("curriculum", "ratios")
        else:
            keep = True
        if keep:
            groups.append(group)
    if not groups:
        asked = f"--config {config}" if config else (" ".join(f"--area {a}" for a in areas)
                                                     or "--curricula-only")
        raise InputError(str(path), "groups", f"holds no figures measured by {asked}")
    return groups


def remeasure(group: dict, workers: int, measured: list[dict]) -> dict | None:
    """The group measured again as it was: the same configs and seeds (ratios from the
    groups measured again before it)."""
    measure = group["measure"]
    if measure["kind"] == "curriculum":
        seeds = measure["seeds"]
        return runner.measure_curriculum(runner.resolve_stored(measure["config"]), len(seeds),
                                         workers, seeds[0], command=group["command"])
    if measure["kind"] == "area":
        curricula = [(runner.resolve_stored(c["config"]), len(c["seeds"]), c["seeds"][0])
                     for c in measure.get("curricula", [])]
        return runner.measure_area(f"devstages.bench.{measure['area']}", workers=workers,
                                   curricula=curricula, command=group["command"])
    return runner.ratio_group(measured)


def compare_main(args) -> int:
    from devstages.bench.compare import TOLERANCE, judge_group, load

    path = Path(args.compare)
    data = load(path)
    _, workers = _seeds_and_workers(args)
    if getattr(args, "seeds", None) is not None:
        raise InputError("--seeds", "", "--compare measures the seeds the file holds; drop "
                         "--seeds")
    for flag in ("out", "results"):
        if getattr(args, flag, None):
            raise InputError(f"--{flag}", "", "--compare writes no results; drop it (measure "
                             "a new file without --compare)")
    stored_groups = _selected(path, data, args)  # before anything runs: it may be bad input
    failures, timings, judged, measured = [], [], 0, []
    for stored in stored_groups:
        new = remeasure(stored, workers, measured)
        if new is not None:
            measured.append(new)
        f, t, j = judge_group(stored, new)
        failures, timings, judged = failures + f, timings + t, judged + j
    if timings:
        print("reported figures, stored and now (never judged: timing differs by machine):")
        print("\n".join(timings))
    for line in failures:
        print(line)
    verdict = f"{len(failures)} beyond their spread" if failures else "all within their spread"
    print(f"compare: {judged} gate metric(s) and claim(s) of {path} measured again on the same "
          f"seeds ({len(stored_groups)} group(s), tolerance {TOLERANCE['relative']:g} "
          f"relative): {verdict}")
    sys.stdout.flush()
    return EXIT_REGRESSED if failures else EXIT_OK
