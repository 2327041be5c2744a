"""The CLI surface: stage listing, progress output, help and usage errors."""

import io
import json

from devstages.cli import main
from devstages.core.progress import Progress


def test_stages_lists_params_metrics_and_products(fake_registry, capsys):
    assert main(["stages", "--json"]) == 0
    listing = {e["name"]: e for e in json.loads(capsys.readouterr().out)}
    learner = listing["learner"]
    assert learner["provides"] == ["counter_product"] and learner["metrics"] == ["score",
                                                                                "samples"]
    rate = next(p for p in learner["params"] if p["name"] == "rate")
    assert rate["type"] == "number" and rate["default"] == 0.3 and rate["min"] == 0.0
    assert listing["consumer"]["requires"] == ["counter_product"]
    assert learner["retry_keeps_learning"] is True
    assert listing["consumer"]["retry_keeps_learning"] is False
    assert listing["vergence"]["retry_keeps_learning"] is False
    assert listing["arm_head_map"]["retry_keeps_learning"] is True
    assert main(["stages"]) == 0
    text = capsys.readouterr().out
    assert "learner:" in text and "rate: number = 0.3" in text
    consumer = text[text.index("consumer:"):].split("\n\n")[0]
    assert "retry: re-measures only (nothing is learned between attempts)" in consumer
    assert "retry: keeps learning" in text[text.index("learner:"):].split("\n\n")[0]


def test_shipped_configs_retry_only_stages_that_keep_learning():
    from pathlib import Path

    from devstages.config.loader import load_config

    root = Path(__file__).resolve().parents[1] / "configs"
    for path in sorted(root.glob("*.yaml")):
        assert not load_config(path).warnings, path


def test_progress_shows_stage_attempt_trial_and_metric():
    stream = io.StringIO()
    progress = Progress(stream=stream, interval_s=0.0)
    progress.stage_start(0, 2, "vergence", 1, 3)
    progress.trial(4, 20, {"fixation_error_px": 0.73})
    progress.stage_end("vergence", True, 1.5, "fixation_error_px=0.73")
    text = stream.getvalue()
    assert "[1/2] vergence (attempt 1/3) trial 4/20  fixation_error_px=0.73" in text
    assert "passed in 1.5 s" in text


def test_quiet_progress_prints_nothing():
    stream = io.StringIO()
    progress = Progress(quiet=True, stream=stream, interval_s=0.0)
    progress.stage_start(0, 1, "x", 1, 1)
    progress.trial(1, 1, {"m": 1.0})
    assert stream.getvalue() == ""


def test_usage_errors_print_the_usage_line_once_and_one_line(capsys):
    for argv, why in ((["run"], "required: config"),
                      (["run", "x.yaml", "--seed", "many"], "invalid int value"),
                      ([], "required: command"), (["validate", "x.yaml", "--bogus"],
                                                  "unrecognized arguments: --bogus")):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("usage: devstages") == 1, err
        problems = [line for line in err.splitlines() if line.startswith("devstages:")]
        assert len(problems) == 1 and why in problems[0], err
        assert "devstages: devstages" not in err


def test_version(capsys):
    import pytest

    from devstages import __version__

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"devstages {__version__}\n"


def test_validate_print_shows_the_config_resolved_after_extends_and_set(write_config,
                                                                       fake_registry, capsys):
    import yaml

    from devstages.config.loader import load_config

    write_config("name: base\nseed: 1\nrobot: hoap2_arm\nscene: {table: false, objects: []}\n"
                 "stages:\n  - stage: learner\n    params: {rate: 0.3}\n"
                 "  - stage: consumer\n", "base.yaml")
    child = write_config("extends: base.yaml\nname: child\nstages:\n"
                         "  - stage: learner\n    params: {noise: 0.5}\n")
    assert main(["validate", str(child), "--print", "--set", "seed=9"]) == 0
    printed = yaml.safe_load(capsys.readouterr().out)
    assert printed == load_config(child, ["seed=9"]).plain()
    assert printed["name"] == "child" and printed["seed"] == 9
    learner = printed["stages"][0]
    assert learner["stage"] == "learner"
    assert learner["params"]["rate"] == 0.3 and learner["params"]["noise"] == 0.5
    # what it prints is a config that loads to the same thing
    again = write_config(yaml.safe_dump(printed, sort_keys=False), "again.yaml")
    assert load_config(again).plain() == printed


def test_bench_help_says_what_it_times(capsys):
    import pytest

    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    text = capsys.readouterr().out
    for what in ("configs/quick.yaml", "wall and CPU time per run and per stage",
                 "devstages/bench/<area>.py", "imitate_task per task"):
        assert what in " ".join(text.split()), what
