"""A run folder before anything is written to it: usable (`folder_problem`), and held by one
writer at a time (`RunFolderLock`), so `run --out` or `--resume` on a folder another run is
still writing is refused instead of two processes writing one summary, log and products."""

from __future__ import annotations

import datetime as dt
import os
import socket
from pathlib import Path

LOCK_NAME = "run.lock"


class FolderBusy(Exception):
    """Another process holds the folder's lock; the message says who."""


def folder_problem(folder: Path) -> str | None:
    """Why `folder` cannot be a run folder (a file, below a file, or a folder that cannot be
    created or written), or None. Nothing is created."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        return "is a file, not a folder"
    existing = folder
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if existing != folder and not existing.is_dir():
        return f"cannot be created: {existing} is a file, not a folder"
    if not os.access(existing, os.W_OK | os.X_OK):
        what = "is not writable" if existing == folder else \
            f"cannot be created: {existing} is not writable"
        return what
    return None


def create_folder(folder: Path) -> str | None:
    """Create the folder (and its parents); the OS's reason when it cannot, or None."""
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return f"cannot be created: {exc.strerror or exc}"
    return None


def holds_only_lock(folder: Path) -> bool:
    """True for an empty folder or one that holds only a released lock file."""
    return all(p.name == LOCK_NAME for p in Path(folder).iterdir())


class RunFolderLock:
    """An exclusive OS lock (flock) on `<folder>/run.lock`: it ends with the process, even one
    killed by SIGKILL, so a crashed run never leaves a folder locked. The file says who holds it
    (pid, host, start time) while it is held and is emptied when released."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / LOCK_NAME
        self._file = None

    @staticmethod
    def holder(folder: Path) -> str | None:
        """Who holds the folder's lock now, or None (no lock file, or nobody holds it)."""
        import fcntl

        path = Path(folder) / LOCK_NAME
        try:
            probe = open(path, "r")
        except OSError:
            return None
        with probe:
            try:
                fcntl.flock(probe, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except OSError:
                return probe.read(200).strip() or "another process"
            return None

    def acquire(self, command: str) -> None:
        """Take the lock (the folder exists) or raise FolderBusy naming the holder."""
        import fcntl

        handle = open(self.path, "a+")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.seek(0)
            who = handle.read(200).strip() or "another process"
            handle.close()
            raise FolderBusy(who) from None
        started = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        handle.seek(0)
        handle.truncate()
        handle.write(f"{command} (pid {os.getpid()} on {socket.gethostname()}, "
                     f"started {started})\n")
        handle.flush()
        self._file = handle

    def release(self) -> None:
        if self._file is None:
            return
        try:
            self._file.seek(0)
            self._file.truncate()
        except OSError:
            pass
        self._file.close()  # closing the last descriptor releases the flock
        self._file = None
