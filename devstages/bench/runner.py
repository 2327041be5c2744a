"""`devstages bench`: figures that matter, measured, grouped under the command that measures
them again (the results file, devstages/bench/results_file.py).

It runs configs/quick.yaml, configs/pathway.yaml, configs/pathway_realistic.yaml (the same
pathway under encoder and pixel noise and an erred self-model) and configs/pathway_noisiest.yaml
(the top of the noise range: noise should cost at most 2x the clean time, so both ratios are
reported), each over seeds: every stage's gate metrics with their spread, the timing of the
config's seed (wall and CPU time per run and per stage, stereo pairs, physics steps, the floor,
log size). Then it asks each area's module (devstages/bench/<area>.py: figures() ->
{name_with_unit: value}, and optionally curricula() -> config paths it runs like the above,
such as the reaching study with its claims) for its own.
"""

from __future__ import annotations

import importlib
import os
import time
from pathlib import Path

AREAS = ("devstages.bench.world", "devstages.bench.reaching", "devstages.bench.self_awareness",
         "devstages.bench.near_space", "devstages.bench.world_awareness",
         "devstages.bench.imitation", "devstages.bench.task_observation",
         "devstages.bench.task_imitation")
REPO_ROOT = Path(__file__).resolve().parents[2]


# (noisy curriculum, its clean counterpart): the noisy one's cost is reported as a ratio
NOISE_PAIRS = (("pathway_realistic", "pathway"), ("pathway_noisiest", "pathway"))


def noise_ratios(figures: dict[str, float]) -> dict[str, float]:
    out = {}
    for noisy, clean in NOISE_PAIRS:
        for kind in ("wall", "cpu"):
            a, b = figures.get(f"{noisy}_run_{kind}_s"), figures.get(f"{clean}_run_{kind}_s")
            if a is not None and b:
                out[f"{noisy}_over_{clean}_{kind}_ratio"] = a / b
    return out


DEFAULT_CURRICULA = ("quick.yaml", "pathway.yaml", "pathway_realistic.yaml",
                     "pathway_noisiest.yaml")
DEFAULT_SEEDS = 3


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def area_name(module_name: str) -> str:
    return module_name.rsplit(".", 1)[1]


def _shown(path: Path) -> str:
    """The config path as a user would type it: relative to the working directory when inside it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)




def stored_path(path: Path) -> str:
    """A config as the results file keeps it: relative to the project when inside it (the file
    is then valid in any checkout), else absolute."""
    path = Path(path).resolve()
    try:
        return str(path.relative_to(REPO_ROOT))
    except ValueError:
        return str(path)


def resolve_stored(text: str) -> Path:
    path = Path(text)
    return path if path.is_absolute() else REPO_ROOT / path


def curriculum_command(path: Path, seeds: int) -> str:
    return f"devstages bench --config {_shown(path)} --curricula-only --seeds {seeds}"


def area_command(module_name: str, seeds: int | None = None) -> str:
    # the reaching area runs the short study when DEVSTAGES_BENCH_QUICK is set
    env = "DEVSTAGES_BENCH_QUICK=1 " if os.environ.get("DEVSTAGES_BENCH_QUICK") else ""
    over = f" --seeds {seeds}" if seeds is not None else ""
    return f"{env}devstages bench --area {area_name(module_name)}{over}"


def measure_curriculum(path: Path, seeds: int = 1, workers: int = 1,
                       first_seed: int | None = None, command: str | None = None) -> dict:
    """One curriculum over seeds as a results group."""
    from devstages.bench.results_file import add_curriculum, new_group
    from devstages.bench.seeds import run_curriculum

    result = run_curriculum(Path(path), seeds, workers, first_seed)
    group = new_group(command or curriculum_command(path, seeds),
                      {"kind": "curriculum", "config": stored_path(path), "seeds": result.seeds})
    add_curriculum(group, result)
    return group


def measure_area(module_name: str, seeds: int = 1, workers: int = 1,
                 curricula: list[tuple[Path, int, int | None]] | None = None,
                 command: str | None = None) -> dict | None:
    """An area's figures (reported) and the curricula it runs (judged, over seeds) as a group;
    None when the area's module is not installed. curricula: (config, seeds, first seed), by
    default the module's own."""
    from devstages.bench.results_file import add_curriculum, new_group, reported
    from devstages.bench.seeds import run_curriculum

    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError:
        return None
    if curricula is None:
        curricula = [(p, seeds, None) for p in getattr(module, "curricula", lambda: ())()]
    group = new_group(command or area_command(module_name, seeds if curricula else None),
                      {"kind": "area", "area": area_name(module_name), "curricula": []})
    started = time.perf_counter()
    figures = dict(module.figures())
    for path, n, first in curricula:
        result = run_curriculum(Path(path), n, workers, first)
        add_curriculum(group, result)
        group["measure"]["curricula"].append({"config": stored_path(path),
                                              "seeds": result.seeds})
    figures[f"bench_{area_name(module_name)}_wall_s"] = time.perf_counter() - started
    group["figures"].update({k: reported(v, None, group["command"]) for k, v in figures.items()})
    return group


def values(groups: list[dict]) -> dict[str, float]:
    """Every figure's value (at the config's seed), by name."""
    return {name: f["value"] for g in groups for name, f in g["figures"].items()}


def ratio_group(groups: list[dict]) -> dict | None:
    from devstages.bench.results_file import new_group, reported

    ratios = noise_ratios({k: v for k, v in values(groups).items() if v is not None})
    if not ratios:
        return None
    group = new_group("devstages bench --curricula-only", {"kind": "ratios"})
    group["figures"] = {k: reported(v, None, group["command"]) for k, v in ratios.items()}
    return group


def collect_groups(config: Path | None, areas: bool = True, only_areas: tuple[str, ...] = (),
                   seeds: int = 1, workers: int = 1) -> list[dict]:
    """Each measured group under the `devstages` command line that measures it again."""
    groups: list[dict] = []
    configs = [config] if config else [REPO_ROOT / "configs" / name for name in DEFAULT_CURRICULA]
    for path in configs if not only_areas else ():
        groups.append(measure_curriculum(path, seeds, workers))
    ratios = ratio_group(groups)
    if ratios:
        groups.append(ratios)
    for module_name in AREAS if areas else ():
        if only_areas and area_name(module_name) not in only_areas:
            continue
        group = measure_area(module_name, seeds, workers)
        if group is not None:
            groups.append(group)
    return groups


def collect(config: Path | None, areas: bool = True) -> dict[str, float]:
    return values(collect_groups(config, areas))
