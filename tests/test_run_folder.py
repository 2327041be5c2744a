"""A run folder is checked before anything is written (usable, empty, not held by another run)
and held by one writer at a time; the lock ends with its process, even after SIGKILL."""

import json
import os
import sys
from pathlib import Path

import pytest

from devstages.cli import main
from devstages.core.run_folder import LOCK_NAME, RunFolderLock

sys.path.insert(0, str(Path(__file__).parent))
from test_killed_run import CONFIG as SLOW_CONFIG, start, wait_for_ticks  # noqa: E402

QUICK = """
name: quick_fake
robot: hoap2_arm
stages:
  - stage: learner
    params: {rate: 0.6}
"""


def one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "Traceback" not in captured.err, captured.err
    return captured.err


def test_a_second_writer_is_refused_while_a_run_writes_and_admitted_after_sigkill(
        write_config, fake_registry, tmp_path, capsys):
    out = tmp_path / "run"
    config = write_config(SLOW_CONFIG)
    proc = start(config, out)
    try:
        wait_for_ticks(out, proc)
        holder = (out / LOCK_NAME).read_text()
        assert f"pid {proc.pid} on " in holder and "started 20" in holder
        before = sorted(p.name for p in out.iterdir())
        for argv in (["run", str(config), "--out", str(out), "--quiet"],
                     ["run", str(config), "--resume", str(out), "--quiet"]):
            assert main(argv) == 2
            err = one_line_error(capsys)
            assert err.startswith(f"devstages: {out}: --") and f"pid {proc.pid} on " in err
            assert "another run is writing this folder" in err
        assert sorted(p.name for p in out.iterdir()) == before  # no run-resume-1.mcap
    finally:
        proc.kill()
        proc.wait(timeout=30)
    assert RunFolderLock.holder(out) is None  # the OS released it with the killed process
    code = main(["run", str(config), "--resume", str(out), "--quiet",
                 "--set", "stages.sleeper.params.messages=5"])
    assert code == 0
    assert json.loads((out / "summary.json").read_text())["passed"]
    assert (out / LOCK_NAME).read_text() == ""  # released: nobody is named


def test_a_held_folder_refuses_a_new_run_in_this_process_too(write_config, fake_registry,
                                                             tmp_path, capsys):
    out = tmp_path / "held"
    out.mkdir()
    lock = RunFolderLock(out)
    lock.acquire("devstages run")
    try:
        assert main(["run", str(write_config(QUICK)), "--out", str(out), "--quiet"]) == 2
        assert f"pid {os.getpid()}" in one_line_error(capsys)
        assert sorted(p.name for p in out.iterdir()) == [LOCK_NAME]
    finally:
        lock.release()
    # a folder that holds only a released lock counts as empty
    assert main(["run", str(write_config(QUICK)), "--out", str(out), "--quiet"]) == 0


@pytest.mark.parametrize("case", ["below_a_file", "a_file", "not_creatable", "read_only"])
def test_an_unusable_out_is_one_line_and_nothing_written(write_config, fake_registry,
                                                         tmp_path, capsys, monkeypatch, case):
    config = write_config(QUICK)
    blocker = tmp_path / "plain.txt"
    blocker.write_text("x")
    if case == "below_a_file":
        out, expected = blocker / "run", f"cannot be created: {blocker} is a file, not a folder"
    elif case == "a_file":
        out, expected = blocker, "is a file, not a folder"
    elif case == "not_creatable":
        out, expected = Path("/proc/devstages-no-such/run"), "cannot be created"
    else:
        parent = tmp_path / "ro"
        parent.mkdir()
        parent.chmod(0o500)
        if os.geteuid() == 0:  # root writes anyway: the folder is read-only to everyone else
            from devstages.core import run_folder

            monkeypatch.setattr(run_folder.os, "access", lambda path, mode: False)
        out, expected = parent / "run", "is not writable"
    listing = sorted(p.name for p in tmp_path.iterdir())
    assert main(["run", str(config), "--out", str(out), "--quiet"]) == 2
    err = one_line_error(capsys)
    assert err.startswith(f"devstages: {out}: --out: ") and expected in err, err
    assert "keeps its log" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == listing
    assert not out.is_dir()


@pytest.mark.parametrize("name, shown", [
    ("../escape", "'../escape'"), ("a/b", "'a/b'"), (".hidden", "'.hidden'"),
    ("x" * 65, "'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx..."), ("with space", "'with space'"),
    ("", "''"), (7, "7")])
def test_a_run_name_must_be_a_folder_name(write_config, fake_registry, tmp_path, capsys,
                                          name, shown):
    text = QUICK.replace("name: quick_fake", f"name: {json.dumps(name)}")
    config = write_config(text)
    for argv in (["validate", str(config)], ["run", str(config), "--quiet"]):
        assert main(argv) == 2
        err = one_line_error(capsys)
        assert err.startswith(f"devstages: {config}: name: expected a folder name: 1 to 64 ")
        assert err.rstrip().endswith(f"got {shown}"), err
    assert not (tmp_path / "escape").exists() and not Path("runs/../escape").exists()


def test_a_name_taken_from_the_file_name_is_made_safe(write_config, fake_registry, capsys):
    config = write_config(QUICK.replace("name: quick_fake\n", ""), name="my config (v2).yaml")
    assert main(["validate", str(config)]) == 0
    assert ": ok: my-config-v2, seed 0" in capsys.readouterr().out
