"""--set paths the config does not have yet: an error inside what --set created names --set,
not the file that happens to hold the nearest existing key (also what a sweep's --grid shows)."""

import pytest

from devstages.config.errors import InputError
from devstages.config.loader import load_config

CONFIG = """
name: t
robot: hoap2_arm
scene: {table: false, objects: []}
stages:
  - stage: learner
    gate: {score: {min: 0.5}}
"""


def error_line(path, overrides):
    with pytest.raises(InputError) as info:
        load_config(path, overrides)
    return info.value.line()


def test_an_error_in_a_mapping_set_created_names_set(write_config, fake_registry):
    path = write_config(CONFIG)
    assert error_line(path, ["stages.learner.gate.scor.min=1"]).startswith(
        "--set: stages[0].gate.scor: stage 'learner' produces no metric 'scor'")
    assert error_line(path, ["stages.learner.params.rat=1"]).startswith(
        "--set: stages[0].params.rat: unknown")
    # what the file wrote is still the file's
    bad = write_config(CONFIG.replace("score: {min: 0.5}", "scor: {min: 0.5}"), "bad.yaml")
    assert error_line(bad, ["stages.learner.gate.scor.min=1"]).startswith(
        f"{bad}: stages[0].gate.scor: stage 'learner' produces no metric 'scor'")
    cfg = load_config(path, ["stages.learner.gate.samples.max=9"])
    assert cfg.stages[0].gate["samples"].max == 9 and cfg.stages[0].gate["score"].min == 0.5
