"""Signals at the edges of a run: a SIGTERM as soon as the process can take one stops it like
Ctrl-C (exit 130, a closed log and summary when a run folder exists), not with a bare 143; a
second SIGINT right after the first still lets the log close and report.html be written; replay
calls such a run INTERRUPTED."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

from devstages.cli import main
from devstages.record.reader import read_log

from test_killed_run import CONFIG, LAUNCH, start, wait_for_ticks


def catches(pid: int, sig: int) -> bool:
    """Whether the process has a handler of its own for `sig` (SigCgt in /proc)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    mask = int(next(line.split()[1] for line in status.splitlines()
                    if line.startswith("SigCgt:")), 16)
    return bool(mask >> (sig - 1) & 1)


def assert_closed_interruption(out: Path, proc: subprocess.Popen) -> None:
    code = proc.wait(timeout=60)
    err = proc.stderr.read().decode()
    assert code == 130, err
    assert "Traceback" not in err
    assert err.splitlines()[-1] == (f"devstages: interrupted; {out} keeps its log and summary "
                                    "(continue with --resume)" if (out / "summary.json").exists()
                                    else "devstages: interrupted")
    if (out / "run.mcap").exists():  # the run was begun: summary and log say it was stopped
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "interrupted"
        assert read_log(out / "run.mcap").complete
        assert (out / "report.html").is_file()


def test_sigterm_as_soon_as_it_is_caught_is_a_clean_interruption(write_config, tmp_path):
    out = tmp_path / "run"
    proc = start(write_config(CONFIG), out)
    deadline = time.monotonic() + 30
    while not catches(proc.pid, signal.SIGTERM):
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.002)
    proc.send_signal(signal.SIGTERM)  # during start-up: config, imports, the run folder
    assert_closed_interruption(out, proc)


def test_sigterm_while_the_run_folder_is_set_up(write_config, tmp_path):
    out = tmp_path / "run"
    proc = start(write_config(CONFIG), out)
    deadline = time.monotonic() + 30
    while not (out / "run.mcap").exists():  # the scheduler is opening the log
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.001)
    proc.send_signal(signal.SIGTERM)
    assert_closed_interruption(out, proc)
    assert (out / "summary.json").exists()


def test_a_second_sigint_right_after_the_first_still_closes_everything(write_config,
                                                                       fake_registry,
                                                                       tmp_path, capsys):
    out = tmp_path / "run"
    proc = start(write_config(CONFIG), out)
    wait_for_ticks(out, proc)
    proc.send_signal(signal.SIGINT)
    for _ in range(20):  # Ctrl-C pressed again and again while the run closes
        time.sleep(0.02)
        if proc.poll() is not None:
            break
        proc.send_signal(signal.SIGINT)
    assert_closed_interruption(out, proc)
    assert main(["replay", str(out)]) == 0
    assert "run: INTERRUPTED" in capsys.readouterr().out
