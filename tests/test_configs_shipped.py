"""Every curriculum shipped in configs/ validates, so a renamed parameter cannot break one
silently."""

from pathlib import Path

import pytest

from devstages.cli import main

CONFIGS = sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.yaml"))


def test_configs_exist():
    names = {p.name for p in CONFIGS}
    assert {"pathway.yaml", "quick.yaml", "reaching_study.yaml"} <= names


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_shipped_config_validates(path, capsys):
    assert main(["validate", str(path)]) == 0, capsys.readouterr().err


def test_quick_is_pathway_with_fewer_trials():
    from devstages.config.loader import load_config

    root = CONFIGS[0].parent
    pathway, quick = load_config(root / "pathway.yaml"), load_config(root / "quick.yaml")
    # the pathway's stages in the pathway's order, the reaching primitive among them
    assert [s.label for s in quick.stages if s.label != "reaching"] == \
        [s.label for s in pathway.stages]
    assert quick.stages[0].params.trials < pathway.stages[0].params.trials
    assert quick.stages[1].params.samples < pathway.stages[1].params.samples
    assert quick.scene == pathway.scene
