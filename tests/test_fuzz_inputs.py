"""Generated bad inputs get only the documented answers: a config, a robot folder or an MCAP log
mutated at random (fixed seeds) is exit 0 or exit 2 with one line, never a traceback or another
exit code. `run` is held to the same answer as `validate`, and is stopped where it would start
simulating (nothing here simulates)."""

import random
import shutil
import signal
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

import pytest
import yaml

from devstages.cli import main

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs"
BALTAZAR = REPO / "robots" / "baltazar"
ROBOT_CONFIG = ("name: r\nrobot: {robot}\nscene:\n  objects:\n    - {{name: target, shape: sphere, "
                "colour: orange, size_m: 0.03, kinematic: true, on_table: false, position_m: "
                "[0.45, 0.0, 0.85]}}\nstages:\n  - stage: vergence\n")
BAD_VALUES = [None, True, -1, 0, 10**12, -10**12, 1e308, -1e308, 0.5, "", "x", "../up", [],
              [1, 2, 3], {}, {"unknown": 1}, float("nan"), float("inf"), "1e999", "a" * 300]


class ReachedTheSimulation(BaseException):
    """Raised where `run` would open the simulator: the input passed every check."""


@pytest.fixture
def quick_checks(monkeypatch):
    """The installed entry points do not change during a test: list them once (each listing
    costs more than validating a config), and stop `run` before it simulates."""
    from devstages.core import plugins, scheduler

    monkeypatch.setattr(plugins, "entry_point_sources",
                        lru_cache(maxsize=None)(plugins.entry_point_sources))

    class NoScheduler:
        def __init__(self, *args, **kwargs):
            raise ReachedTheSimulation

    monkeypatch.setattr(scheduler, "Scheduler", NoScheduler)


@contextmanager
def time_limit(seconds: float, case: str):
    def expired(signum, frame):
        raise AssertionError(f"{case}: still reading after {seconds} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def answer(argv, capsys, case: str) -> tuple[int | str, str]:
    """(exit code or 'reached', stderr) of one command; an exception escaping main fails."""
    try:
        code = main(argv)
    except ReachedTheSimulation:
        code = "reached"
    except AssertionError:
        raise
    except BaseException as exc:  # noqa: BLE001 - the finding: name the case
        raise AssertionError(f"{case}: {' '.join(argv)} raised {type(exc).__name__}: "
                             f"{exc}") from exc
    captured = capsys.readouterr()
    err = captured.err
    assert "Traceback" not in err and "Traceback" not in captured.out, f"{case}:\n{err}"
    problems = [line for line in err.splitlines() if not line.startswith("devstages: warning:")]
    if code == 2:
        assert len(problems) == 1 and problems[0].startswith("devstages: "), f"{case}:\n{err}"
    elif code in (0, "reached"):
        assert problems == [], f"{case}:\n{err}"
    else:
        raise AssertionError(f"{case}: exit {code}, not a documented code:\n{err}")
    return code, err


# -- configs ---------------------------------------------------------------------------------

def _paths(data, prefix=()):
    yield prefix
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _paths(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from _paths(value, prefix + (i,))


def _set(data, path, value):
    for part in path[:-1]:
        data = data[part]
    data[path[-1]] = value


def mutate_tree(text: str, rng: random.Random) -> str:
    data = yaml.safe_load(text)
    paths = [p for p in _paths(data) if p]
    path = rng.choice(paths)
    kind = rng.choice(["value", "value", "unknown_key", "delete", "number"])
    parent = data
    for part in path[:-1]:
        parent = parent[part]
    if kind == "unknown_key" and isinstance(parent, dict):
        parent[f"unknown_{rng.randrange(100)}"] = rng.choice(BAD_VALUES)
    elif kind == "delete":
        del parent[path[-1]]
    elif kind == "number":
        _set(data, path, rng.choice([10**rng.randrange(3, 19), -rng.randrange(1, 10**6),
                                     rng.uniform(-1e9, 1e9)]))
    else:
        _set(data, path, rng.choice(BAD_VALUES))
    return yaml.safe_dump(data, sort_keys=False)


def mutate_text(text: str, rng: random.Random) -> str:
    kind = rng.choice(["truncate", "garbage", "line", "indent", "duplicate"])
    lines = text.splitlines(keepends=True)
    if kind == "truncate":
        return text[:rng.randrange(len(text))]
    if kind == "garbage":
        at = rng.randrange(len(text))
        return text[:at] + rng.choice(["{", "]", ": :", "\t", "&a *a", "!!python/object:os.system",
                                       "\x00", "'", "%", "- -"]) + text[at:]
    i = rng.randrange(len(lines))
    if kind == "line":
        return "".join(lines[:i] + lines[i + 1:])
    if kind == "indent":
        return "".join(lines[:i] + ["   " + lines[i]] + lines[i + 1:])
    return "".join(lines[:i + 1] + [lines[i]] + lines[i + 1:])


def test_mutated_shipped_configs_validate_or_are_one_line(tmp_path, capsys, quick_checks):
    rng = random.Random(2024)
    folder = tmp_path / "configs"
    shutil.copytree(CONFIGS, folder)
    names = sorted(p.name for p in CONFIGS.glob("*.yaml"))
    originals = {n: (folder / n).read_text() for n in names}
    codes = []
    for case in range(160):
        name = rng.choice(names)
        text = originals[name]
        bad = mutate_tree(text, rng) if rng.random() < 0.6 else mutate_text(text, rng)
        target = folder / f"fuzz_{name}"
        target.write_text(bad)
        label = f"config case {case} ({name})"
        code, err = answer(["validate", str(target)], capsys, label)
        codes.append(code)
        if case % 4 == 0:  # run answers as validate did, and writes nothing when refusing
            out = tmp_path / f"out{case}"
            run_code, run_err = answer(["run", str(target), "--out", str(out), "--quiet"],
                                       capsys, label)
            assert run_code == (2 if code == 2 else "reached"), label
            assert code != 2 or (run_err == err and not out.exists()), label
    assert codes.count(2) > 100 and codes.count(0) > 5  # the mutations mostly break something


# -- robot folders ---------------------------------------------------------------------------

def mutate_urdf(text: str, rng: random.Random) -> str:
    import re

    attrs = list(re.finditer(r'(xyz|rpy|link|radius|size|length|value|lower|upper|name|'
                             r'filename|effort|velocity)="([^"]*)"', text))
    kind = rng.choice(["attr", "attr", "attr", "truncate", "mesh", "drop_link"])
    if kind == "truncate":
        return text[:rng.randrange(len(text))]
    if kind == "mesh":
        return text.replace('<sphere radius="0.016"/>', '<mesh filename="m.stl"/>', 1)
    if kind == "drop_link":
        links = list(re.finditer(r"<link name=\"[^\"]+\">.*?</link>", text, re.S))
        link = rng.choice(links)
        return text[:link.start()] + text[link.end():]
    m = rng.choice(attrs)
    value = rng.choice(["", "a b c", "1 2", "nan 0 0", "0 0 inf", "-1", "0", "1e400 0 0",
                        "missing_link", m.group(2) + " 1", "0x10 0 0"])
    return text[:m.start(2)] + value + text[m.end(2):]


def mutate_robot_yaml(text: str, rng: random.Random) -> str:
    if rng.random() < 0.3:
        return mutate_text(text, rng)
    return mutate_tree(text, rng)


def test_mutated_robot_folders_validate_or_are_one_line(tmp_path, capsys, quick_checks):
    rng = random.Random(7)
    robot = tmp_path / "robot"
    shutil.copytree(BALTAZAR, robot)
    yaml_text, urdf_text = (BALTAZAR / "robot.yaml").read_text(), (BALTAZAR / "robot.urdf")\
        .read_text()
    config = tmp_path / "c.yaml"
    config.write_text(ROBOT_CONFIG.format(robot=robot))
    codes = []
    for case in range(100):
        in_urdf = rng.random() < 0.5
        (robot / "robot.yaml").write_text(yaml_text if in_urdf else
                                          mutate_robot_yaml(yaml_text, rng))
        (robot / "robot.urdf").write_text(mutate_urdf(urdf_text, rng) if in_urdf else urdf_text)
        label = f"robot case {case} ({'robot.urdf' if in_urdf else 'robot.yaml'})"
        code, err = answer(["validate", str(config)], capsys, label)
        codes.append(code)
        if code == 2:
            assert f"devstages: {robot}/robot." in err or f"{config}: robot" in err, \
                f"{label}: the line names neither robot file: {err}"
        if case % 4 == 0:
            out = tmp_path / f"out{case}"
            run_code, _ = answer(["run", str(config), "--out", str(out), "--quiet"], capsys,
                                 label)
            assert run_code == (2 if code == 2 else "reached"), label
            assert code != 2 or not out.exists(), label
    assert codes.count(2) > 60


# -- MCAP logs -------------------------------------------------------------------------------

LOG_CONFIG = """
name: fuzzlog
robot: hoap2_arm
stages:
  - stage: learner
    params: {rate: 0.6}
  - stage: consumer
    gate: {seen: {min: 0.1}}
"""


def _records(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, length) of each record after the magic bytes."""
    out, at = [], 8
    while at + 9 <= len(data):
        length = int.from_bytes(data[at + 1:at + 9], "little")
        out.append((at, data[at], length))
        at += 9 + length
    return out


def mutate_log(data: bytes, rng: random.Random) -> bytes:
    kind = rng.choice(["truncate", "flip", "flip", "length", "length", "chunk_size"])
    if kind == "truncate":
        return data[:rng.randrange(len(data))]
    if kind == "flip":
        out = bytearray(data)
        for _ in range(rng.randrange(1, 8)):
            at = rng.randrange(len(out))
            out[at] ^= 1 << rng.randrange(8)
        return bytes(out)
    records = _records(data)
    out = bytearray(data)
    if kind == "chunk_size":
        chunks = [r for r in records if r[1] == 0x06]
        if chunks:  # a chunk that declares 400 MiB uncompressed (its content is 13 KB)
            at = rng.choice(chunks)[0] + 9 + 16
            out[at:at + 8] = (400 << 20).to_bytes(8, "little")
            return bytes(out)
    at = rng.choice(records)[0]
    out[at + 1:at + 9] = rng.choice([400 << 20, 2**40, 2**63 - 1]).to_bytes(8, "little")
    return bytes(out)


@pytest.fixture
def a_log(write_config, fake_registry, tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(write_config(LOG_CONFIG)), "--out", str(out), "--quiet"]) == 0
    return (out / "run.mcap").read_bytes()


def test_damaged_logs_replay_or_are_one_line(a_log, tmp_path, capsys, fake_registry):
    rng = random.Random(11)
    folder = tmp_path / "damaged"
    folder.mkdir()
    capsys.readouterr()
    codes = []
    for case in range(120):
        bad = mutate_log(a_log, rng)
        path = folder / "run.mcap"
        path.write_bytes(bad)
        label = f"log case {case}"
        with time_limit(5.0, label):
            codes.append(answer(["replay", str(path)], capsys, label)[0])
    assert codes.count(0) > 60  # most damaged logs still replay up to the damage
