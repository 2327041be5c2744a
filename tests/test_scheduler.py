"""Gating, retries, stopping, resuming and products, with small stages defined in the tests."""

import json

from devstages.cli import main
from devstages.record.reader import read_log

CONFIG = """
name: sched
seed: 5
robot: hoap2_arm
scene: {table: false, objects: []}
stages:
  - stage: learner
    params: {rate: RATE, noise: 0.1}
    max_attempts: ATTEMPTS
  - stage: consumer
    gate: {seen: {min: 0.1}}
"""


def config(write_config, rate=0.3, attempts=3, name="c.yaml"):
    return write_config(CONFIG.replace("RATE", str(rate)).replace("ATTEMPTS", str(attempts)),
                        name)


def summary_of(out):
    return json.loads((out / "summary.json").read_text())


def test_retry_continues_learning_then_passes(write_config, fake_registry, tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(config(write_config)), "--out", str(out), "--quiet"]) == 0
    s = summary_of(out)
    assert s["passed"] and [st["attempts"] for st in s["stages"]] == [2, 1]
    learner = s["stages"][0]
    assert learner["metrics"]["samples"] == 6.0  # the second attempt kept the first's samples
    assert learner["gate"]["score"]["passed"] and learner["metrics"]["score"] >= 0.5
    assert (out / learner["products"]["counter_product"]).is_file()
    assert (out / "config.yaml").is_file() and (out / "run.mcap").is_file()
    for key in ("config", "seed", "passed", "wall_s", "stages"):
        assert key in s


def test_gate_failure_stops_before_next_stage(write_config, fake_registry, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", str(config(write_config, rate=0.1, attempts=2)), "--out", str(out),
                 "--quiet"])
    assert code == 1
    s = summary_of(out)
    assert not s["passed"] and len(s["stages"]) == 1
    assert s["failed"]["stage"] == "learner" and s["failed"]["metric"] == "score"
    assert s["failed"]["threshold"] == 0.5 and s["failed"]["value"] < 0.5
    err = capsys.readouterr().err
    assert "stage 'learner' failed its gate after 2 attempt(s): score =" in err


def test_resume_skips_passed_stages_and_covers_whole_run(write_config, fake_registry, tmp_path):
    out = tmp_path / "run"
    path = config(write_config)
    main(["run", str(path), "--out", str(out), "--quiet",
          "--set", "stages.consumer.gate.seen.min=100"])
    first = summary_of(out)
    assert not first["passed"] and first["stages"][0]["passed"]
    assert main(["run", str(path), "--resume", str(out), "--quiet"]) == 0
    s = summary_of(out)
    assert s["passed"] and s["stages"][0]["resumed"] and not s["stages"][1].get("resumed")
    assert s["stages"][1]["metrics"]["seen"] == first["stages"][0]["metrics"]["score"]
    assert s["logs"] == ["run.mcap", "run-resume-1.mcap"]
    resumed_log = read_log(out / "run-resume-1.mcap")
    events = [m.data["event"] for m in resumed_log.on("/run/events")]
    assert events[:2] == ["run_start", "stage_resumed"]


def test_resume_refuses_changed_passed_stage(write_config, fake_registry, tmp_path, capsys):
    out = tmp_path / "run"
    path = config(write_config)
    main(["run", str(path), "--out", str(out), "--quiet",
          "--set", "stages.consumer.gate.seen.min=100"])
    before = (out / "summary.json").read_text()
    code = main(["run", str(path), "--resume", str(out), "--quiet",
                 "--set", "stages.learner.params.rate=0.4"])
    assert code == 2
    assert "stages[0]: stage 'learner' passed in the run being resumed but is configured " \
           "differently" in capsys.readouterr().err
    assert (out / "summary.json").read_text() == before


def test_existing_output_folder_is_never_overwritten(write_config, fake_registry, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "precious.txt").write_text("keep")
    assert main(["run", str(config(write_config)), "--out", str(out), "--quiet"]) == 2
    assert (out / "precious.txt").read_text() == "keep"
    assert not (out / "summary.json").exists()


def test_same_seed_same_metrics_other_seed_differs(write_config, fake_registry, tmp_path):
    path = config(write_config)
    runs = []
    for i, seed in enumerate((5, 5, 6)):
        out = tmp_path / f"run{i}"
        main(["run", str(path), "--out", str(out), "--quiet", "--seed", str(seed)])
        runs.append([st["metrics"] for st in summary_of(out)["stages"]])
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]


def test_stage_crash_leaves_summary_and_readable_log(write_config, fake_registry, tmp_path,
                                                     capsys):
    out = tmp_path / "run"
    path = config(write_config)
    code = main(["run", str(path), "--out", str(out), "--quiet",
                 "--set", "stages.consumer.params.fail=true"])
    assert code == 3  # distinct from a failed gate (1) and bad input (2)
    err = capsys.readouterr().err
    assert "Traceback" in err and "the run crashed (RuntimeError: consumer crashed on purpose)" \
        in err
    s = summary_of(out)
    assert s["status"] == "error" and "crashed on purpose" in s["error"]
    assert s["stages"][0]["passed"]
    log = read_log(out / "run.mcap")
    assert log.complete and log.on("/run/log")


def test_resume_checks_stages_against_the_config_they_passed_under(write_config, fake_registry,
                                                                    tmp_path, capsys):
    out = tmp_path / "run"
    path = config(write_config)
    # the consumer fails its gate, is resumed with a gate it passes, then the run is resumed
    # again: the consumer must be compared with the config it passed under, not config.yaml
    main(["run", str(path), "--out", str(out), "--quiet",
          "--set", "stages.consumer.gate.seen.min=100"])
    assert main(["run", str(path), "--resume", str(out), "--quiet"]) == 0
    assert (out / "config-resume-1.yaml").is_file()
    assert "min: 100" in (out / "config.yaml").read_text()  # run.mcap's config is kept
    assert main(["run", str(path), "--resume", str(out), "--quiet"]) == 0
    code = main(["run", str(path), "--resume", str(out), "--quiet",
                 "--set", "stages.consumer.params.fail=true"])
    assert code == 2
    assert "stages[1]: stage 'consumer' passed in the run being resumed but is configured " \
           "differently" in capsys.readouterr().err


def test_resume_refuses_changed_robot_files(write_config, fake_registry, tmp_path, capsys):
    import shutil

    from devstages.config.loader import REPO_ROOT

    robot = tmp_path / "robots" / "hoap2_arm"
    shutil.copytree(REPO_ROOT / "robots" / "hoap2_arm", robot)
    out = tmp_path / "run"
    path = config(write_config)  # tmp_path/configs/c.yaml: robots/ beside configs/ is found
    main(["run", str(path), "--out", str(out), "--quiet",
          "--set", "stages.consumer.gate.seen.min=100"])
    with open(robot / "robot.yaml", "a") as f:
        f.write("# edited\n")
    assert main(["run", str(path), "--resume", str(out), "--quiet"]) == 2
    assert "the robot's files changed since the run being resumed" in capsys.readouterr().err


def test_resume_of_damaged_run_folders_is_bad_input(write_config, fake_registry, tmp_path,
                                                    capsys):
    path = config(write_config)
    out = tmp_path / "run"
    main(["run", str(path), "--out", str(out), "--quiet",
          "--set", "stages.consumer.gate.seen.min=100"])
    product = out / "products" / "counter_product.json"
    product.write_text("{trunc")
    assert main(["run", str(path), "--resume", str(out), "--quiet"]) == 2
    assert f"{product}: cannot load product 'counter_product': JSONDecodeError" in \
        capsys.readouterr().err
    (out / "summary.json").write_text("[1, 2]")
    assert main(["run", str(path), "--resume", str(out), "--quiet"]) == 2
    assert "not a devstages run summary" in capsys.readouterr().err
    (out / "config.yaml").write_text("")
    (out / "summary.json").write_text('{"stages": []}')
    assert main(["run", str(path), "--resume", str(out), "--quiet"]) == 2
    assert "not a resolved devstages config" in capsys.readouterr().err


def test_out_that_is_a_file_is_bad_input(write_config, fake_registry, tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["run", str(config(write_config)), "--out", str(target), "--quiet"]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def test_summary_keeps_every_attempt(write_config, fake_registry, tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(config(write_config, rate=0.2, attempts=4)), "--out", str(out),
                 "--quiet"]) == 0
    learner = summary_of(out)["stages"][0]
    history = learner["attempt_history"]
    assert [a["attempt"] for a in history] == [1, 2, 3] == list(range(1, learner["attempts"] + 1))
    assert [a["passed"] for a in history] == [False, False, True]
    assert [a["metrics"]["samples"] for a in history] == [3.0, 6.0, 9.0]
    scores = [a["metrics"]["score"] for a in history]
    assert scores == sorted(scores) and history[0]["gate"]["score"]["value"] == scores[0]
    assert not history[0]["gate"]["score"]["passed"] and history[-1]["gate"]["score"]["passed"]
    # the stage's own fields are the last attempt's, as before
    assert learner["metrics"] == history[-1]["metrics"] and learner["gate"] == history[-1]["gate"]


def test_resume_judges_stored_metrics_against_the_gate_now(write_config, fake_registry,
                                                            tmp_path, capsys):
    out = tmp_path / "run"
    path = config(write_config)
    main(["run", str(path), "--out", str(out), "--quiet",
          "--set", "stages.consumer.gate.seen.min=100"])
    first = summary_of(out)
    score = first["stages"][0]["metrics"]["score"]
    assert first["stages"][0]["passed"] and 0.5 <= score < 0.9
    # a stricter gate on the passed learner: its stored score fails it, so it runs again (and
    # fails again, its attempts exhausted) instead of being trusted for its `passed` flag
    code = main(["run", str(path), "--resume", str(out), "--quiet",
                 "--set", "stages.learner.gate.score.min=5",
                 "--set", "stages.learner.max_attempts=1"])
    assert code == 1
    s = summary_of(out)
    learner = s["stages"][0]
    assert not learner.get("resumed") and not learner["passed"]
    assert "stored metrics fail the gate now (score = " in learner["rerun_reason"]
    assert s["failed"]["stage"] == "learner" and s["failed"]["threshold"] == 5
    assert "stage 'learner' failed its gate" in capsys.readouterr().err
    # a looser gate: the stored metrics pass it, the stage is kept, its gate detail is the new one
    out2 = tmp_path / "run2"
    main(["run", str(path), "--out", str(out2), "--quiet",
          "--set", "stages.consumer.gate.seen.min=100"])
    assert main(["run", str(path), "--resume", str(out2), "--quiet",
                 "--set", "stages.learner.gate.score.min=0.4"]) == 0
    learner = summary_of(out2)["stages"][0]
    assert learner["resumed"] and learner["gate"]["score"]["min"] == 0.4
    assert learner["gate_passed_earlier"]["score"]["min"] == 0.5


def test_resume_does_not_trust_a_stored_passed_flag(write_config, fake_registry, tmp_path):
    out = tmp_path / "run"
    path = config(write_config)
    main(["run", str(path), "--out", str(out), "--quiet",
          "--set", "stages.consumer.gate.seen.min=100"])
    data = summary_of(out)
    data["stages"][0]["metrics"]["score"] = 0.1  # a summary that says passed with a failing score
    (out / "summary.json").write_text(json.dumps(data))
    assert main(["run", str(path), "--resume", str(out), "--quiet"]) == 0
    learner = summary_of(out)["stages"][0]
    assert not learner.get("resumed") and learner["passed"] and "rerun_reason" in learner


def test_retry_of_a_stage_that_learns_nothing_is_a_warning(write_config, fake_registry,
                                                           tmp_path, capsys):
    path = config(write_config)
    assert main(["validate", str(path), "--set", "stages.consumer.max_attempts=3"]) == 0
    err = capsys.readouterr().err
    assert "devstages: warning: --set: stages[1].max_attempts: stage 'consumer' learns " \
           "nothing between attempts, so its 3 attempts only re-measure" in err
    assert main(["validate", str(path)]) == 0  # the learner's retries are no warning
    assert "warning" not in capsys.readouterr().err
    out = tmp_path / "run"
    path.write_text(path.read_text().replace("gate: {seen: {min: 0.1}}",
                                             "gate: {seen: {min: 0.1}}\n    max_attempts: 2"))
    assert main(["validate", str(path)]) == 0
    assert f"warning: {path}: stages[1].max_attempts" in capsys.readouterr().err
    main(["run", str(path), "--out", str(out), "--quiet"])
    assert "stages[1].max_attempts" in summary_of(out)["warnings"][0]
