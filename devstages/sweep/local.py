"""The local backend: up to K runs at once on this machine, each in its own child process (a
process pool whose workers cannot take each other down)."""

from __future__ import annotations

import os
import socket
import time
from dataclasses import dataclass
from pathlib import Path

from devstages.sweep import task


@dataclass
class Finished:
    spec: object
    staging: Path  # the task folder, holding output.log and run/ (if the run started)
    exit_code: int | None  # None: no exit code (the task was lost)
    wall_s: float
    host: str
    error: str | None = None  # why there is no exit code
    task_dir: str | None = None  # where the run's folder was written (on host)
    lost_workers: tuple[str, ...] = ()  # why each try of the task that lost its worker did
    task_attempts: int = 1  # tries of the task (more than one after a lost worker)
    started_unix_s: float | None = None  # when the (last) try started, on host's clock


class LocalBackend:
    name = "local"

    def __init__(self, workers: int | None) -> None:
        self.slots = workers or max(1, os.cpu_count() or 1)
        self._running: dict[str, tuple] = {}
        self._started_unix_s: dict[str, float] = {}

    def describe(self) -> str:
        return f"local, {self.slots} worker(s)"

    @property
    def running(self) -> list:
        return [entry[0] for entry in self._running.values()]

    def submit(self, spec, payload: dict, staging: Path) -> None:
        process = task.start(staging, payload)
        self._running[spec.run_id] = (spec, staging, process, time.monotonic())
        self._started_unix_s[spec.run_id] = time.time()

    def wait(self, timeout_s: float) -> list[Finished]:
        deadline = time.monotonic() + timeout_s
        while True:
            done = []
            for run_id, (spec, staging, process, started) in list(self._running.items()):
                code = process.poll()
                if code is not None:
                    del self._running[run_id]
                    done.append(Finished(spec, staging, code,
                                         round(time.monotonic() - started, 3),
                                         socket.gethostname(), task_dir=str(staging),
                                         started_unix_s=round(
                                             self._started_unix_s.pop(run_id), 3)))
            if done or time.monotonic() >= deadline or not self._running:
                return done
            time.sleep(0.05)

    def stop(self) -> None:
        """Interrupt every running run (each closes its log and summary), then forget them."""
        for spec, staging, process, started in self._running.values():
            if process.poll() is None:
                process.send_signal(2)  # SIGINT
        deadline = time.monotonic() + task.STOP_GRACE_S
        for spec, staging, process, started in self._running.values():
            try:
                process.wait(timeout=max(0.1, deadline - time.monotonic()))
            except Exception:  # noqa: BLE001 - past the grace period: kill
                process.kill()
                process.wait()
        self._running.clear()
        self._started_unix_s.clear()

    def kill(self) -> None:
        """SIGKILL every running run now (a second Ctrl-C): their folders stay unfinished."""
        for spec, staging, process, started in self._running.values():
            if process.poll() is None:
                process.kill()
            process.wait()
        self._running.clear()
        self._started_unix_s.clear()

    def close(self) -> None:
        if self._running:
            self.stop()
