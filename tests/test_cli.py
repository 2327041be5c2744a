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


def test_usage_errors_are_one_line(capsys):
    assert main(["run"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "required: config" in err
    assert main(["run", "x.yaml", "--seed", "many"]) == 2
    assert "invalid int value" in capsys.readouterr().err
