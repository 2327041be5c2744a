"""`devstages bench --compare FILE`: measure again what a results file holds (the same configs,
the same seeds) and name every figure that fell beyond its stored spread.

A gate metric regressed when a seed's new value is worse than the stored spread in its gate's
direction (below the stored min of a `min`-gated metric, above the stored max of a `max`-gated
one; beyond TOLERANCE, float noise only). A claim regressed when it no longer holds on a seed
where it held. A figure or claim the new measurement lacks is missing, which fails too. Timing
figures are printed beside the stored ones and never fail: machines differ.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from devstages.bench.results_file import FORMAT, TOLERANCE, VERSION
from devstages.config.errors import InputError

KINDS = ("curriculum", "area", "ratios")


def load(path: Path) -> dict:
    """The results file, checked enough that a compare cannot trip over it (InputError)."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError(str(path), "", f"cannot read the results file ({exc.strerror})") \
            from None
    except ValueError as exc:
        raise InputError(str(path), "", f"not JSON ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InputError(str(path), "format", f"not a results file of `devstages bench` "
                         f"(expected format {FORMAT!r})")
    if data.get("version") != VERSION:
        raise InputError(str(path), "version", f"expected {VERSION}, got {data.get('version')!r}")
    groups = data.get("groups")
    if not isinstance(groups, list) or not groups:
        raise InputError(str(path), "groups", "expected a non-empty list")
    for i, group in enumerate(groups):
        _check_group(path, f"groups[{i}]", group)
    return data


def _fail(path, where: str, message: str):
    raise InputError(str(path), where, message)


def _check_seeds(path, where: str, seeds) -> None:
    if not isinstance(seeds, list) or not seeds or not all(type(s) is int for s in seeds):
        _fail(path, where, "expected a non-empty list of integer seeds")


def _check_group(path, where: str, group) -> None:
    if not isinstance(group, dict) or not isinstance(group.get("command"), str):
        _fail(path, f"{where}.command", "expected a group with its command")
    measure = group.get("measure")
    if not isinstance(measure, dict) or measure.get("kind") not in KINDS:
        _fail(path, f"{where}.measure.kind", f"expected one of {', '.join(KINDS)}")
    curricula = [measure] if measure["kind"] == "curriculum" else measure.get("curricula", [])
    if measure["kind"] == "area" and not isinstance(measure.get("area"), str):
        _fail(path, f"{where}.measure.area", "expected the area's name")
    for k, c in enumerate(curricula if isinstance(curricula, list) else [None]):
        at = f"{where}.measure" + ("" if measure["kind"] == "curriculum" else f".curricula[{k}]")
        if not isinstance(c, dict) or not isinstance(c.get("config"), str):
            _fail(path, f"{at}.config", "expected the config's path")
        _check_seeds(path, f"{at}.seeds", c.get("seeds"))
    for key in ("figures", "claims"):
        entries = group.get(key, {})
        if not isinstance(entries, dict):
            _fail(path, f"{where}.{key}", "expected a mapping of names")
        for name, entry in entries.items():
            _check_entry(path, f"{where}.{key}.{name}", entry, claim=key == "claims")


def _check_entry(path, where: str, entry, claim: bool) -> None:
    if not isinstance(entry, dict):
        _fail(path, where, "expected a mapping")
    seeds, values = entry.get("seeds"), entry.get("values")
    if not isinstance(seeds, list) or not isinstance(values, list) or len(seeds) != len(values):
        _fail(path, where, "expected lists `seeds` and `values` of the same length")
    if not all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
               for v in values):
        _fail(path, f"{where}.values", "expected numbers (or null)")
    if claim:
        holds = entry.get("holds")
        if not isinstance(holds, list) or len(holds) != len(seeds) or \
                not all(isinstance(h, bool) for h in holds):
            _fail(path, f"{where}.holds", "expected one true/false per seed")
        return
    if entry.get("kind") not in ("gate", "reported"):
        _fail(path, f"{where}.kind", "expected 'gate' or 'reported'")
    if entry["kind"] == "gate":
        gate = entry.get("gate")
        if not isinstance(gate, dict) or not gate or any(
                k not in ("min", "max") or not isinstance(v, (int, float)) for k, v in gate.items()):
            _fail(path, f"{where}.gate", "expected {min: x} and/or {max: y}")
        for key in gate:
            if not isinstance(entry.get(key), (int, float, type(None))):
                _fail(path, f"{where}.{key}", "expected a number")


def _tolerance(stored: float) -> float:
    return TOLERANCE["absolute"] + TOLERANCE["relative"] * abs(stored)


def _by_seed(entry: dict) -> dict[int, object]:
    return dict(zip(entry["seeds"], entry["values"]))


def judge_figure(name: str, stored: dict, new: dict | None) -> list[str]:
    """The lines naming how a gate metric regressed (none: it held its spread)."""
    if new is None:
        return [f"missing: {name}: not measured again ({stored.get('command', '')})"]
    if stored["kind"] != "gate":
        return []
    lines, now = [], _by_seed(new)
    for seed, value in _by_seed(stored).items():
        if value is not None and (now.get(seed) is None or not math.isfinite(now[seed])):
            lines.append(f"missing: {name}: no value on seed {seed} (stored {value:.6g})")
    finite = [(v, s) for s, v in now.items() if v is not None and math.isfinite(v)]
    gate = stored["gate"]
    if finite and "min" in gate and stored.get("min") is not None:
        worst, seed = min(finite)
        if worst < stored["min"] - _tolerance(stored["min"]):
            lines.append(f"regressed: {name} = {worst:.6g} on seed {seed}, below its stored "
                         f"min {stored['min']:.6g} (gate min {gate['min']:g})")
    if finite and "max" in gate and stored.get("max") is not None:
        worst, seed = max(finite)
        if worst > stored["max"] + _tolerance(stored["max"]):
            lines.append(f"regressed: {name} = {worst:.6g} on seed {seed}, above its stored "
                         f"max {stored['max']:.6g} (gate max {gate['max']:g})")
    return lines


def judge_claim(name: str, stored: dict, new: dict | None) -> list[str]:
    if new is None:
        return [f"missing: {name}: claim not tested again ({stored.get('command', '')})"]
    now = dict(zip(new["seeds"], new["holds"]))
    return [f"claim: {name} no longer holds on seed {seed}: {stored.get('claim', '')}"
            for seed, held in zip(stored["seeds"], stored["holds"])
            if held and not now.get(seed, False)]


def judge_group(stored: dict, new: dict | None) -> tuple[list[str], list[str], int]:
    """(failure lines, timing lines, figures and claims judged) of one group."""
    new = new or {"figures": {}, "claims": {}}
    failures, timings, judged = [], [], 0
    for name, entry in stored.get("figures", {}).items():
        again = new["figures"].get(name)
        failures += judge_figure(name, entry, again)
        if entry["kind"] == "gate":
            judged += 1
        elif again is not None and entry.get("value") is not None:
            now = again.get("value")
            timings.append(f"  {name}: stored {entry['value']:.4g}, now "
                           + (f"{now:.4g}" if now is not None else "not a number"))
    for name, entry in stored.get("claims", {}).items():
        failures += judge_claim(name, entry, new["claims"].get(name))
        judged += 1
    return failures, timings, judged
