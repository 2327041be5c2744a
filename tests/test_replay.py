"""replay: the timeline (text and JSON), topic dumps, truncated logs and --verify."""

import json
import shutil

from devstages.cli import main

CONFIG = """
name: rep
seed: 2
robot: hoap2_arm
scene: {table: false, objects: []}
stages:
  - stage: learner
    params: {rate: 0.3, noise: 0.2}
    max_attempts: 3
  - stage: consumer
"""


def make_run(write_config, tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(write_config(CONFIG)), "--out", str(out), "--quiet"]) == 0
    return out


def test_replay_json_timeline(write_config, fake_registry, tmp_path, capsys):
    out = make_run(write_config, tmp_path)
    capsys.readouterr()
    assert main(["replay", str(out / "run.mcap"), "--json"]) == 0
    t = json.loads(capsys.readouterr().out)
    assert t["config"] == "rep" and t["seed"] == 2 and t["passed"] is True and t["complete"]
    assert [s["name"] for s in t["stages"]] == ["learner", "consumer"]
    learner = t["stages"][0]
    assert [a["passed"] for a in learner["attempts"]] == [False, True]
    summary = json.loads((out / "summary.json").read_text())
    assert learner["metrics"] == summary["stages"][0]["metrics"]
    assert t["versions"]["pybullet"]


def test_replay_text_and_topic_dump(write_config, fake_registry, tmp_path, capsys):
    out = make_run(write_config, tmp_path)
    capsys.readouterr()
    assert main(["replay", str(out)]) == 0
    text = capsys.readouterr().out
    assert "config: rep  seed: 2" in text and "attempt 1: gate fail" in text
    assert main(["replay", str(out / "run.mcap"), "--topic", "/learner/trial"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 6 and json.loads(lines[0])["data"] == {"k": 0, "attempt": 1}


def test_replay_of_truncated_log_says_incomplete(write_config, fake_registry, tmp_path,
                                                 capsys):
    out = make_run(write_config, tmp_path)
    data = (out / "run.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) - 200])
    capsys.readouterr()
    assert main(["replay", str(cut)]) == 0
    assert "INCOMPLETE" in capsys.readouterr().out


def test_replay_rejects_non_mcap(tmp_path, capsys):
    bad = tmp_path / "x.mcap"
    bad.write_text("hello")
    assert main(["replay", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"devstages: {bad}: not an MCAP file (bad magic bytes)"
    assert main(["replay", str(tmp_path / "none.mcap")]) == 2


def test_verify_matches_and_detects_tampering(write_config, fake_registry, tmp_path, capsys):
    out = make_run(write_config, tmp_path)
    assert main(["replay", str(out / "run.mcap"), "--verify"]) == 0
    assert "verify: MATCH" in capsys.readouterr().out
    # a log whose config says another seed no longer matches its own metrics
    other = tmp_path / "other"
    assert main(["run", str(write_config(CONFIG)), "--out", str(other), "--quiet",
                 "--seed", "3"]) == 0
    mixed = tmp_path / "mixed"
    shutil.copytree(out, mixed)
    from devstages.record.reader import read_log
    from devstages.record.writer import Recorder

    src = read_log(out / "run.mcap")
    fake = read_log(other / "run.mcap")
    rec = Recorder(mixed / "run.mcap")
    rec.metadata("devstages.run", src.metadata["devstages.run"])
    for topic, schema_name in fake.topics.items():
        rec.declare(topic, fake.schemas[topic], schema_name)
    for m in fake.messages:
        rec.write(m.topic, m.data, m.log_time_ns)
    rec.close()
    assert main(["replay", str(mixed / "run.mcap"), "--verify"]) == 1
    assert "verify: MISMATCH" in capsys.readouterr().out


def test_verify_uses_the_recorded_robot_and_notices_changes(write_config, fake_registry,
                                                            tmp_path, capsys):
    import shutil

    from devstages.config.loader import REPO_ROOT

    robot = tmp_path / "robots" / "hoap2_arm"  # found beside configs/ for this run
    shutil.copytree(REPO_ROOT / "robots" / "hoap2_arm", robot)
    out = make_run(write_config, tmp_path)
    assert main(["replay", str(out / "run.mcap"), "--verify"]) == 0
    with open(robot / "robot.yaml", "a") as f:
        f.write("# edited\n")
    capsys.readouterr()
    assert main(["replay", str(out / "run.mcap"), "--verify"]) == 1
    assert "the robot's files" in capsys.readouterr().out


def test_verify_of_a_log_cut_before_its_first_chunk_is_bad_input(write_config, fake_registry,
                                                                  tmp_path, capsys):
    from devstages.record.reader import read_log

    out = make_run(write_config, tmp_path)
    data = (out / "run.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    for n in range(64, len(data), 64):  # the shortest cut that still has the run's metadata
        cut.write_bytes(data[:n])
        log = read_log(cut)
        if log.metadata.get("devstages.run"):
            break
    assert log.metadata.get("devstages.run") and not log.on("/run/events")
    capsys.readouterr()
    assert main(["replay", str(cut), "--verify"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"devstages: {cut}: nothing to verify") and "\n" not in err
