"""Stages and product types from outside the repo: 'package.module:Class' in a config, installed
entry points (a real .dist-info on sys.path, found by importlib.metadata), `devstages stages`
saying where each comes from, one-line errors for what does not import or breaks the contract,
and devstages.testing.check_stage catching broken stages."""

import json
import textwrap

import pytest

from devstages.cli import main
from devstages.testing import check_stage, run_stage

PLUGIN = '''
import json
from dataclasses import dataclass
from pathlib import Path

from devstages.core.stage import Stage, param


@dataclass
class Tally:
    kind = "tally"
    value: float

    def save(self, path):
        path = Path(path).with_suffix(".json")
        path.write_text(json.dumps({"value": self.value}))
        return path

    @classmethod
    def load(cls, path):
        return cls(json.loads(Path(path).read_text())["value"])


@dataclass(frozen=True)
class CountParams:
    count: int = param(3, min=1, help="how many draws")


class CountStage(Stage):
    """Counts random draws (a stage without a world)."""

    name = "count"
    Params = CountParams
    provides = ("tally",)
    needs_world = False
    default_gate = {"draws": {"min": 1}}
    topics = {"draws": {"values": ["number"]}}

    @classmethod
    def metric_names(cls, params):
        return ("draws", "mean_draw")

    def run(self, ctx, attempt):
        draws = ctx.rng.random(self.params.count)
        ctx.log("draws", {"values": draws.tolist()})
        ctx.provide("tally", Tally(float(draws.sum())))
        return {"draws": float(self.params.count), "mean_draw": float(draws.mean())}


@dataclass(frozen=True)
class NoDefaultParams:
    count: int = param(3, help="how many")
    rate: float = None  # no param(): no help


class BrokenStage(CountStage):
    name = "broken"
    Params = NoDefaultParams
    default_gate = {"speed": {"max": 1.0}}
'''


@pytest.fixture
def plugin_dir(tmp_path, monkeypatch):
    """A folder on sys.path with the module my_lab_plugin and, when `install` is called, a
    distribution 'my-lab' whose entry points name it (what pip writes, without pip)."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "my_lab_plugin.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(site))

    def install(dist: str, stages: dict, products: dict | None = None, version="0.1.0"):
        info = site / f"{dist.replace('-', '_')}-{version}.dist-info"
        info.mkdir()
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\n"
                                       f"Version: {version}\n")
        text = "[devstages.stages]\n" + "".join(f"{k} = {v}\n" for k, v in stages.items())
        if products:
            text += "[devstages.products]\n" + "".join(f"{k} = {v}\n"
                                                       for k, v in products.items())
        (info / "entry_points.txt").write_text(text)

    yield install
    import sys
    sys.modules.pop("my_lab_plugin", None)


def _config(write_config, stage_lines: str) -> str:
    return str(write_config(textwrap.dedent("""\
        name: plug
        robot: baltazar
        stages:
        """) + textwrap.indent(textwrap.dedent(stage_lines), "  ")))


def test_a_config_names_a_stage_by_its_class_path(plugin_dir, write_config, tmp_path, capsys):
    config = _config(write_config, "- stage: my_lab_plugin:CountStage\n  params: {count: 4}\n")
    assert main(["validate", config]) == 0
    assert "1 stage(s): count (my_lab_plugin:CountStage)" in capsys.readouterr().out
    assert main(["run", config, "--out", str(tmp_path / "run"), "--quiet"]) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    record = summary["stages"][0]
    assert record["name"] == "count" and record["stage"] == "my_lab_plugin:CountStage"
    assert record["metrics"]["draws"] == 4.0
    assert record["product_types"] == {"tally": "my_lab_plugin:Tally"}
    # the resolved config names the class the same way, so it runs again as it is
    assert main(["validate", str(tmp_path / "run" / "config.yaml")]) == 0


@pytest.mark.parametrize("stage, message", [
    ("no_such_lab.stages:GoalBabbling", "stages[0].stage: cannot import "
     "'no_such_lab.stages:GoalBabbling': no module named 'no_such_lab'"),
    ("my_lab_plugin:Nope", "stages[0].stage: cannot import 'my_lab_plugin:Nope': module "
     "'my_lab_plugin' has no attribute 'Nope'"),
    ("my_lab_plugin:Tally", "stages[0].stage: stage 'my_lab_plugin:Tally' breaks the stage "
     "contract: class Tally is not a subclass of devstages.core.stage.Stage"),
    ("my_lab_plugin:BrokenStage", "stages[0].stage: stage 'my_lab_plugin:BrokenStage' breaks "
     "the stage contract: Params field 'rate' has no help"),
    ("my_lab_plugin:BrokenStage", "default_gate is on speed, which metric_names(Params()) does "
     "not name"),
    ("counts", "stages[0].stage: unknown stage 'counts'"),
])
def test_a_stage_that_does_not_resolve_is_one_line_naming_file_and_key(
        plugin_dir, write_config, capsys, stage, message):
    config = _config(write_config, f"- stage: {stage}\n")
    assert main(["validate", config]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"devstages: {config}: stages[0].stage: ")
    assert message in err


def test_an_import_that_raises_names_the_plugins_line(plugin_dir, write_config, tmp_path,
                                                      capsys):
    (tmp_path / "site" / "bad_lab.py").write_text("import json\n\nVALUE = 1 / 0\n")
    config = _config(write_config, "- stage: bad_lab:Stage\n")
    assert main(["validate", config]) == 2
    err = capsys.readouterr().err
    assert "cannot import 'bad_lab:Stage': importing it raised ZeroDivisionError: division by " \
           "zero" in err and "bad_lab.py:3)" in err and err.count("\n") == 1


def test_installed_entry_points_register_stages_and_products(plugin_dir, write_config,
                                                            tmp_path, capsys):
    plugin_dir("my-lab", {"count": "my_lab_plugin:CountStage"},
               {"tally": "my_lab_plugin:Tally"})
    assert main(["stages", "--json"]) == 0
    listing = {e["name"]: e for e in json.loads(capsys.readouterr().out)}
    assert listing["count"]["source"] == "entry point of my-lab 0.1.0"
    assert listing["count"]["class"] == "my_lab_plugin:CountStage"
    assert listing["vergence"]["source"] == "built-in"
    assert main(["stages"]) == 0
    text = capsys.readouterr().out
    assert "count: Counts random draws" in text
    assert "  from: entry point of my-lab 0.1.0 (my_lab_plugin:CountStage)" in text
    assert "  tally: my_lab_plugin:Tally  (entry point of my-lab 0.1.0)" in text
    assert main(["stages", "--products", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["tally"]["kind"] == "tally" and rows["arm_head_map"]["source"] == "built-in"
    # a config uses the registered name; the scheduler and the product check find the class
    config = _config(write_config, "- stage: count\n")
    assert main(["run", config, "--out", str(tmp_path / "run"), "--quiet"]) == 0
    check = check_stage("count", tmp_path / "check", {"count": 2})
    assert check.runs[0].products["tally"].value == check.runs[1].products["tally"].value


def test_a_broken_entry_point_is_listed_and_is_bad_input(plugin_dir, write_config, capsys):
    plugin_dir("broken-lab", {"lost": "broken_lab_gone.stages:Lost",
                              "count": "my_lab_plugin:CountStage"},
               {"tally": "my_lab_plugin:Nope"})
    assert main(["stages"]) == 2
    captured = capsys.readouterr()
    assert "lost: NOT USABLE: cannot import 'broken_lab_gone.stages:Lost'" in captured.out
    assert "count: Counts random draws" in captured.out  # the rest is still listed
    assert "tally: my_lab_plugin:Nope  (entry point of broken-lab 0.1.0)  NOT USABLE" \
        in captured.out
    assert "devstages: stage 'lost': cannot import 'broken_lab_gone.stages:Lost'" in captured.err
    config = _config(write_config, "- stage: lost\n")
    assert main(["validate", config]) == 2
    assert ": stages[0].stage: cannot import 'broken_lab_gone.stages:Lost': no module named " \
           "'broken_lab_gone'" in capsys.readouterr().err


def test_an_entry_point_cannot_take_a_built_in_name_and_two_packages_cannot_share_one(
        plugin_dir, write_config, capsys):
    plugin_dir("lab-a", {"vergence": "my_lab_plugin:CountStage",
                         "count": "my_lab_plugin:CountStage"})
    plugin_dir("lab-b", {"count": "my_lab_plugin:CountStage"})
    assert main(["stages", "vergence"]) == 0
    captured = capsys.readouterr()
    assert "from: built-in (devstages.stages.vergence:VergenceStage)" in captured.out
    assert "warning: stage 'vergence' of entry point of lab-a 0.1.0 (my_lab_plugin:" \
           "CountStage) is not used: the name belongs to the built-in one" in captured.err
    config = _config(write_config, "- stage: count\n")
    assert main(["validate", config]) == 2
    assert "stage 'count' is registered by several packages (entry point of lab-a 0.1.0, " \
           "entry point of lab-b 0.1.0); name one by its 'package.module:Class'" \
        in capsys.readouterr().err
    assert main(["validate", _config(write_config, "- stage: my_lab_plugin:CountStage\n")]) == 0


def test_stages_names_a_class_path_and_rejects_unknown_names(plugin_dir, capsys):
    assert main(["stages", "my_lab_plugin:CountStage"]) == 0
    assert "from: module path (my_lab_plugin:CountStage)" in capsys.readouterr().out
    assert main(["stages", "countt"]) == 2
    assert "devstages: unknown stage 'countt'" in capsys.readouterr().err


# ---- devstages.testing -------------------------------------------------------------------------

def test_check_stage_passes_a_good_stage_and_run_stage_runs_a_class(plugin_dir, tmp_path):
    import my_lab_plugin

    check = check_stage(my_lab_plugin.CountStage, tmp_path, {"count": 5}, seed=3)
    first = check.runs[0]
    assert first.passed and first.metrics["draws"] == 5.0
    assert (first.out_dir / "run.mcap").is_file()
    assert first.product_file("tally").suffix == ".json"
    other = run_stage(my_lab_plugin.CountStage, tmp_path / "seed4", {"count": 5}, seed=4)
    assert other.metrics["mean_draw"] != first.metrics["mean_draw"]


BAD_STAGES = '''
import math
import os

from my_lab_plugin import CountStage, Tally


class NonFinite(CountStage):
    def run(self, ctx, attempt):
        out = super().run(ctx, attempt)
        return {**out, "mean_draw": math.nan}


class Forgetful(CountStage):
    def run(self, ctx, attempt):
        return {"draws": 1.0, "mean_draw": 0.5}


class Unseeded(CountStage):
    def run(self, ctx, attempt):
        out = super().run(ctx, attempt)
        return {**out, "mean_draw": float(os.urandom(1)[0])}


class LossyTally(Tally):
    @classmethod
    def load(cls, path):  # forgets the value
        return cls(0.0)


class Lossy(CountStage):
    def run(self, ctx, attempt):
        out = super().run(ctx, attempt)
        ctx.provide("tally", LossyTally(0.25))
        return out
'''


@pytest.mark.parametrize("cls_name, gate, problem", [
    ("NonFinite", None, "metric 'mean_draw' = nan is not a finite number"),
    ("Forgetful", {"draws": {"min": 5}}, "the stage did not pass its gate (draws = 1.0)"),
    ("Forgetful", None, "stage 'bad_stages:Forgetful' passed but did not provide 'tally'"),
    ("Unseeded", None, "the same seed gave different metrics: ['mean_draw']"),
    ("Lossy", None, "product 'tally': load(save(p)) saves different bytes"),
])
def test_check_stage_names_the_broken_rule(plugin_dir, tmp_path, cls_name, gate, problem):
    (tmp_path / "site" / "bad_stages.py").write_text(BAD_STAGES)
    import importlib

    module = importlib.import_module("bad_stages")
    with pytest.raises(AssertionError) as info:
        check_stage(getattr(module, cls_name), tmp_path, {"count": 2}, gate=gate)
    assert problem in str(info.value)
    assert f"stage bad_stages:{cls_name} breaks the stage contract" in str(info.value)


def test_check_stage_refuses_a_product_of_another_type_than_registered(plugin_dir, tmp_path,
                                                                        monkeypatch):
    from devstages.core import products

    monkeypatch.setitem(products.PRODUCT_TYPES, "tally",
                        "devstages.perception.near_space_map:NearSpaceMap")
    import my_lab_plugin

    with pytest.raises(AssertionError, match="product 'tally' is a Tally, not the registered "
                       "devstages.perception.near_space_map:NearSpaceMap"):
        check_stage(my_lab_plugin.CountStage, tmp_path)
