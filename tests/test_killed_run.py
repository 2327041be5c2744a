"""A run killed mid-stage keeps a log that replay reads up to its last flush; SIGTERM stops a run
cleanly enough to resume."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

from devstages.cli import main
from devstages.record.reader import LogReadError, read_log

CONFIG = """
name: slow
robot: hoap2_arm
log: {flush_s: 0.1}
stages:
  - stage: learner
    params: {rate: 0.6}
  - stage: sleeper
    params: {messages: 100000, pause_s: 0.002}
"""
LAUNCH = (
    "import sys; sys.path.insert(0, {tests!r});"
    "import fake_stages; from devstages.stages import registry;"
    "registry.STAGES.update(fake_stages.TABLE);"
    "from devstages.cli import main; sys.exit(main(sys.argv[1:]))"
)


def start(config: Path, out: Path) -> subprocess.Popen:
    code = LAUNCH.format(tests=str(Path(__file__).parent))
    return subprocess.Popen([sys.executable, "-c", code, "run", str(config), "--out", str(out),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def wait_for_ticks(out: Path, proc: subprocess.Popen, timeout_s: float = 60) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        log = out / "run.mcap"
        try:
            if log.exists() and len(read_log(log).on("/sleeper/tick")) > 50:
                return
        except LogReadError:  # the writer has not written its magic bytes yet
            pass
        assert proc.poll() is None, proc.stderr.read().decode()
        time.sleep(0.2)
    raise AssertionError("the run logged nothing in time")


def test_sigkill_leaves_a_readable_log(write_config, fake_registry, tmp_path, capsys):
    out = tmp_path / "run"
    proc = start(write_config(CONFIG), out)
    wait_for_ticks(out, proc)
    proc.kill()
    proc.wait(timeout=30)
    log = read_log(out / "run.mcap")
    ticks = [m.data["i"] for m in log.on("/sleeper/tick")]
    assert not log.complete and ticks == list(range(len(ticks))) and len(ticks) > 50
    assert main(["replay", str(out / "run.mcap")]) == 0
    text = capsys.readouterr().out
    assert "INCOMPLETE" in text and "stage sleeper" in text
    assert "the run stopped inside this stage" in text


def test_sigterm_closes_the_run_for_resume(write_config, fake_registry, tmp_path):
    out = tmp_path / "run"
    config = write_config(CONFIG)
    proc = start(config, out)
    wait_for_ticks(out, proc)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["stages"][0]["passed"]
    assert read_log(out / "run.mcap").complete
    code = main(["run", str(config), "--resume", str(out), "--quiet",
                 "--set", "stages.sleeper.params.messages=5"])
    assert code == 0  # a stage that had not passed may be resumed with new parameters
    summary = json.loads((out / "summary.json").read_text())
    assert summary["passed"] and summary["stages"][0]["resumed"]
    assert summary["logs"] == ["run.mcap", "run-resume-1.mcap"]
