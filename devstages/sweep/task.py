"""One run of a sweep, as a task a backend executes where it likes: a self-contained folder (the
resolved config, the robot's files, the stage table) run by `python -m devstages.sweep.worker` in
a child process, so a crash, a kill or a hung simulator ends only that run. The finished folder
is packed for the trip back when the task ran elsewhere."""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tarfile
import time
from pathlib import Path
from typing import Any

import devstages
from devstages import BLAS_THREAD_VARIABLES

EXIT_INTERRUPTED = 130
STOP_GRACE_S = 20.0  # after SIGINT, how long a run may take to close its log and summary


def task_payload(spec, stage_table: dict[str, str]) -> dict:
    """What a task needs, as plain data (it may travel to another machine)."""
    robot_files = {}
    for path in sorted(Path(spec.robot_dir).rglob("*")):
        if path.is_file() and path.stat().st_size < 50 * 2**20:
            robot_files[str(path.relative_to(spec.robot_dir))] = path.read_bytes()
    return {"run_id": spec.run_id, "config_yaml": spec.config_yaml,
            "robot_name": spec.robot_name, "robot_files": robot_files,
            "stage_table": stage_table, "sys_path": [p for p in sys.path if p]}


def stage_table_strings(table: dict) -> dict[str, str]:
    """The registry as 'module:Class' strings, so a worker process sees the same stages (also
    ones a test or a user registered at run time)."""
    out = {}
    for name, target in table.items():
        out[name] = target if isinstance(target, str) else \
            f"{target.__module__}:{target.__qualname__}"
    return out


def lay_out(task_dir: Path, payload: dict) -> Path:
    """Write the task's inputs: configs/run.yaml and robots/<name>/ (found by name from there)."""
    (task_dir / "configs").mkdir(parents=True, exist_ok=True)
    config = task_dir / "configs" / "run.yaml"
    config.write_text(payload["config_yaml"])
    robot = task_dir / "robots" / payload["robot_name"]
    for rel, data in payload["robot_files"].items():
        (robot / rel).parent.mkdir(parents=True, exist_ok=True)
        (robot / rel).write_bytes(data)
    (task_dir / "stages.json").write_text(json.dumps(payload["stage_table"]))
    return config


def _child_env(payload: dict) -> dict:
    env = dict(os.environ)
    here = str(Path(devstages.__file__).resolve().parents[1])  # this devstages, first
    paths = [here] + [p for p in payload.get("sys_path", []) if os.path.isdir(p)]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    env["PYTHONUNBUFFERED"] = "1"
    # one BLAS thread per run: K runs share K cores without oversubscription, and the metrics
    # do not depend on the machine's core count (multi-threaded BLAS sums in another order,
    # which changes the reaching study's metrics in the 3rd digit); Ray sets OMP_NUM_THREADS=1
    # in its workers anyway, so local and Ray runs agree
    for name in BLAS_THREAD_VARIABLES:
        env[name] = "1"
    return env


def start(task_dir: Path, payload: dict) -> subprocess.Popen:
    """Lay out the task and start its child process (in its own session, so a terminal's
    Ctrl-C reaches only the sweep, which then stops each run once, cleanly)."""
    task_dir = Path(task_dir).resolve()  # the child runs inside it
    lay_out(task_dir, payload)
    log = open(task_dir / "output.log", "wb")
    try:
        orphan = ["--remove-if-orphaned"] if payload.get("scratch") else []
        return subprocess.Popen(
            [sys.executable, "-m", "devstages.sweep.worker", str(task_dir), *orphan],
            cwd=task_dir, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env=_child_env(payload), start_new_session=True)
    finally:
        log.close()


def stop(process: subprocess.Popen, grace_s: float = STOP_GRACE_S) -> int:
    """SIGINT (the run closes its log and summary and exits 130), then SIGKILL after grace_s."""
    if process.poll() is None:
        try:
            process.send_signal(signal.SIGINT)
            return process.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            process.kill()
        except ProcessLookupError:
            pass
    return process.wait()


def run_here(task_dir: Path, payload: dict) -> dict:
    """Run the task to its end in task_dir: {exit_code, wall_s, host}."""
    started, started_unix_s = time.monotonic(), time.time()
    process = start(task_dir, payload)
    try:
        while True:  # short waits: a Ray cancel only interrupts Python between bytecodes
            try:
                code = process.wait(timeout=0.2)
                break
            except subprocess.TimeoutExpired:
                continue
    except KeyboardInterrupt:  # a cancelled Ray task, or Ctrl-C
        stop(process)
        raise
    return {"exit_code": code, "wall_s": round(time.monotonic() - started, 3),
            "host": socket.gethostname(), "task_dir": str(Path(task_dir).resolve()),
            "started_unix_s": round(started_unix_s, 3)}


def pack(task_dir: Path) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w:gz", compresslevel=1) as tar:
        for path in sorted(task_dir.iterdir()):
            if path.name not in ("configs", "robots", "stages.json", SCRATCH_LOCK):
                tar.add(path, arcname=path.name)
    return buffer.getvalue()


def unpack(archive: bytes, task_dir: Path) -> None:
    task_dir.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
        try:
            tar.extractall(task_dir, filter="data")  # no paths outside task_dir
        except TypeError:  # Python < 3.10.12 has no filters; our own archive, from pack()
            tar.extractall(task_dir)


SCRATCH_PREFIX = "devstages-sweep-"
SCRATCH_LOCK = ".owner.lock"  # held while the task runs; a killed worker's lock is released


def remove_abandoned_scratch(root: Path | None = None) -> list[Path]:
    """Scratch folders of tasks whose worker died (killed, lost) are removed: the owner's
    lock on them is free. A folder whose lock someone holds, or that has none yet, is left."""
    import fcntl
    import tempfile

    removed = []
    for folder in sorted(Path(root or tempfile.gettempdir()).glob(SCRATCH_PREFIX + "*")):
        try:
            with open(folder / SCRATCH_LOCK, "rb") as lock:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                shutil.rmtree(folder, ignore_errors=True)
                removed.append(folder)
        except OSError:  # no lock file yet, or held by a live task
            continue
    return removed


def run_and_pack(payload: dict) -> dict:
    """The whole task where no file system is shared: run in a scratch folder, bring back the
    run folder and the output as an archive. The folder is removed when the task ends, and by
    the next task on the host when its worker was killed before it could."""
    import fcntl
    import tempfile

    remove_abandoned_scratch()
    scratch = Path(tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{payload['run_id']}-"))
    with open(scratch / SCRATCH_LOCK, "wb") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            result = run_here(scratch, payload)
            result["archive"] = pack(scratch)
            return result
        finally:
            shutil.rmtree(scratch, ignore_errors=True)


def read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None
