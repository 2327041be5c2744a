"""`devstages bench --compare FILE` measures again what a results file holds and fails, naming
it, on every gate metric beyond its stored spread, every claim that no longer holds and every
missing figure; a file that is not a results file is bad input (one line, exit 2)."""

import json

import fake_stages
import pytest
from fake_stages import registered_stages

from devstages.cli import main

CONFIG = """
name: tiny
seed: 5
robot: hoap2_arm
scene: {table: false, objects: []}
stages:
  - stage: learner
    params: {rate: 0.6, noise: 0.3}
  - stage: claimer
    params: {holds_below_cm: 0.9}
"""


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """The tiny curriculum's results file over 2 seeds (the text of it)."""
    tmp = tmp_path_factory.mktemp("compare")
    config = tmp / "tiny.yaml"
    config.write_text(CONFIG)
    with registered_stages(fake_stages.TABLE):
        assert main(["bench", "--config", str(config), "--curricula-only", "--seeds", "2",
                     "--out", str(tmp / "results.json")]) == 0
    return config, (tmp / "results.json").read_text()


@pytest.fixture
def compare(baseline, fake_registry, tmp_path, capsys):
    """compare(edit) -> (exit code, stdout, stderr) of a compare against the baseline, edited."""
    config, text = baseline

    def run(edit=lambda data: None, config_text=CONFIG):
        data = json.loads(text)
        edit(data["groups"][0])
        path = tmp_path / "results.json"
        path.write_text(json.dumps(data))
        config.write_text(config_text)
        capsys.readouterr()
        try:
            code = main(["bench", "--compare", str(path)])
        finally:
            config.write_text(CONFIG)
        out, err = capsys.readouterr()
        return code, out, err
    return run


def test_compare_passes_on_its_own_file(compare):
    code, out, _ = compare()
    assert code == 0, out
    assert "all within their spread" in out
    assert "  tiny_run_cpu_s: stored " in out  # timing is shown beside the stored figure


def test_a_stored_figure_better_than_measured_fails_naming_it(compare):
    def better(group):
        score = group["figures"]["tiny_stage_learner_score"]  # min-gated: raise the stored min
        score["min"] += 0.01
        error = group["figures"]["tiny_stage_claimer_error_cm"]  # max-gated: lower the max
        error["max"] -= 0.01

    code, out, _ = compare(better)
    assert code == 1
    failing = [line for line in out.splitlines() if line.startswith("regressed: ")]
    assert len(failing) == 2
    assert "tiny_stage_learner_score" in failing[0] and "below its stored min" in failing[0]
    assert "tiny_stage_claimer_error_cm" in failing[1] and "above its stored max" in failing[1]


def test_a_difference_within_float_noise_passes(compare):
    def nudged(group):
        group["figures"]["tiny_stage_learner_score"]["min"] *= 1 + 1e-8

    assert compare(nudged)[0] == 0


def test_timing_never_fails_but_a_missing_figure_does(compare):
    def edited(group):
        group["figures"]["tiny_run_cpu_s"]["value"] = 1e-9  # now far slower than stored
        group["figures"]["tiny_stage_gone_rate"] = dict(
            group["figures"]["tiny_stage_learner_score"])

    code, out, _ = compare(edited)
    assert code == 1
    [line] = [line for line in out.splitlines() if line.startswith(("regressed", "missing"))]
    assert line.startswith("missing: tiny_stage_gone_rate")


def test_a_claim_turned_false_fails_naming_it(compare):
    code, out, _ = compare(config_text=CONFIG.replace("holds_below_cm: 0.9",
                                                      "holds_below_cm: 0.1"))
    assert code == 1
    lines = [line for line in out.splitlines() if line.startswith("claim: ")]
    assert lines == [f"claim: tiny_stage_claimer_claim_small_error no longer holds on seed "
                     f"{seed}: the error is small" for seed in (5, 6)]


@pytest.mark.parametrize("content, where", [
    ("{not json", "not JSON"),
    ('{"format": "something else"}', "format: not a results file"),
    (None, "groups[0].figures.tiny_stage_learner_score: expected lists `seeds` and `values`"),
])
def test_a_broken_file_is_bad_input(baseline, tmp_path, capsys, content, where):
    path = tmp_path / "broken.json"
    if content is None:  # a results file whose figure lost a seed's value
        data = json.loads(baseline[1])
        data["groups"][0]["figures"]["tiny_stage_learner_score"]["values"].pop()
        content = json.dumps(data)
    path.write_text(content)
    assert main(["bench", "--compare", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"devstages: {path}: ") and where in err[0]


def test_a_missing_file_and_an_empty_selection_are_bad_input(baseline, tmp_path, capsys):
    assert main(["bench", "--compare", str(tmp_path / "none.json")]) == 2
    assert "cannot read the results file" in capsys.readouterr().err
    path = tmp_path / "results.json"
    path.write_text(baseline[1])
    assert main(["bench", "--compare", str(path), "--area", "world"]) == 2
    assert "holds no figures measured by --area world" in capsys.readouterr().err
