"""Every count has an upper bound checked at validation (a typo of a few zeros is exit 2, not a
run that fills the memory), and a gate no value can pass is refused before anything runs."""

import dataclasses
import typing

import pytest

from devstages.cli import main
from devstages.config.dataclass_io import _optional_inner, field_types
from devstages.config.model import LogConfig
from devstages.sim.scene_config import SceneConfig
from devstages.stages.registry import STAGES, stage_class

QUICK = "configs/quick.yaml"


def _int_fields(cls, prefix=""):
    """(dotted name, field) of every int or tuple-of-int field, nested dataclasses included."""
    hints = field_types(cls)
    for f in dataclasses.fields(cls):
        tp, _ = _optional_inner(hints[f.name])
        if typing.get_origin(tp) is tuple:
            tp = typing.get_args(tp)[0]
        if dataclasses.is_dataclass(tp):
            yield from _int_fields(tp, f"{prefix}{f.name}.")
        elif tp is int:
            yield f"{prefix}{f.name}", f


def test_every_int_parameter_of_every_built_in_stage_has_a_max():
    unbounded = [f"{name}.{path}" for name in STAGES
                 for path, f in _int_fields(stage_class(name).Params)
                 if f.metadata.get("max") is None]
    unbounded += [f"{cls.__name__}.{path}" for cls in (SceneConfig, LogConfig)
                  for path, f in _int_fields(cls) if f.metadata.get("max") is None]
    assert unbounded == []


def test_stages_shows_the_bounds(capsys):
    assert main(["stages", "vergence"]) == 0
    assert "trials: int = 20 range 1..10000" in capsys.readouterr().out


def one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("override, expected", [
    ("stages.vergence.params.trials=1000000000000",
     "stages[0].params.trials: 1000000000000 is above the maximum 10000"),
    ("stages.arm_head_map.params.samples=10000000", "is above the maximum 100000"),
    ("stages.near_space_map.params.objects_per_scene=[3, 600]",
     "stages[2].params.objects_per_scene[1]: 600 is above the maximum 20"),
    ("stages.vergence.max_attempts=1000000", "expected an int from 1 to 100, got 1000000"),
    ("seed=99999999999", "seed: expected an int from 0 to 4294967295"),
    ("log.chunk_kib=100000000", "log.chunk_kib: 100000000 is above the maximum 65536"),
    ("stages.vergence.gate.fixation_error_px={min: 2, max: 1}",
     "stages[0].gate.fixation_error_px: min 2 is above max 1: no value can pass this gate"),
])
def test_validation_refuses_counts_past_their_bound(capsys, override, expected):
    for argv in (["validate", QUICK, "--set", override],
                 ["run", QUICK, "--set", override, "--out", "/nonexistent-never-made"]):
        assert main(argv) == 2
        err = one_line(capsys)
        assert expected in err, err


@pytest.mark.parametrize("argv, expected", [
    (["--seeds", "1000000000"], "--seeds: expected 1 to 1000, got 1000000000"),
    (["--seeds", "20", "--grid", "stages.vergence.params.trials=" + ",".join(
        map(str, range(1, 1001)))], "1000 grid point(s) x 20 seed(s) = 20000 runs"),
    (["--seeds", "2", "--set", "seed=4294967295"], "go past the largest seed 4294967295"),
    (["--seeds", "2", "--workers", "100000"], "--workers: expected 1 to 1024, got 100000"),
])
def test_a_sweep_is_bounded_before_it_validates_its_points(tmp_path, capsys, argv, expected):
    assert main(["sweep", QUICK, "--out", str(tmp_path / "s"), *argv]) == 2
    assert expected in one_line(capsys)
    assert not (tmp_path / "s").exists()
