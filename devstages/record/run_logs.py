"""The logs of a run folder, in the order they were written: run.mcap, then each
run-resume-N.mcap. Read by `devstages replay` and by the run report."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from devstages.record.reader import LogContents, LogReadError, read_log


class RunLogsError(Exception):
    """A path that holds no readable run log; `source` is the file or folder it is about."""

    def __init__(self, source: Path | str, message: str) -> None:
        self.source = str(source)
        self.message = message
        super().__init__(f"{self.source}: {message}")


def log_files(path: Path) -> list[Path]:
    """The log and, for a run folder or its run.mcap, the resume logs beside it, in order."""
    path = Path(path)
    if path.is_dir():
        folder = path
    elif path.name == "run.mcap":
        folder = path.parent
    else:
        return [path]
    files = [folder / "run.mcap"] if (folder / "run.mcap").exists() else []
    files += sorted(folder.glob("run-resume-*.mcap"), key=lambda p: int(p.stem.rsplit("-", 1)[1]))
    if not files:
        raise RunLogsError(path, "no run.mcap in that folder")
    return files


def read_run_logs(path: Path, keep: Callable[[str], bool] = lambda topic: True
                  ) -> list[LogContents]:
    """Every log of a run (a folder, its run.mcap, or one log file), messages on topics for which
    `keep(topic)` is true; RunLogsError for a missing path or a file that is no MCAP log."""
    path = Path(path)
    if not path.exists():
        raise RunLogsError(path, "no such file")
    out = []
    for file in log_files(path):
        try:
            out.append(read_log(file, keep))
        except LogReadError as exc:
            raise RunLogsError(file, str(exc)) from None
    return out
