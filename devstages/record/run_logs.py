"""The logs of a run folder, in the order they were written: run.mcap, then each
run-resume-N.mcap. Read by `devstages replay` and by the run report."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Callable

from devstages.record.reader import LogContents, LogReadError, read_log


class RunLogsError(Exception):
    """A path that holds no readable run log; `source` is the file or folder it is about."""

    def __init__(self, source: Path | str, message: str) -> None:
        self.source = str(source)
        self.message = message
        super().__init__(f"{self.source}: {message}")


_RESUME_LOG = re.compile(r"^run-resume-[1-9][0-9]{0,8}\.mcap$")


def stray_logs(folder: Path) -> list[Path]:
    """MCAP files in a run folder that are none of its logs (e.g. run-resume-x.mcap)."""
    return sorted(p for p in Path(folder).glob("*.mcap")
                  if p.name != "run.mcap" and not _RESUME_LOG.match(p.name))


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
    files += sorted((p for p in folder.glob("run-resume-*.mcap") if _RESUME_LOG.match(p.name)),
                    key=lambda p: int(p.stem.rsplit("-", 1)[1]))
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
    folder = path if path.is_dir() else path.parent if path.name == "run.mcap" else None
    if folder is not None and out:
        out[0].warnings += [f"{p}: not a log of this run (its logs are run.mcap and "
                            "run-resume-N.mcap): skipped" for p in stray_logs(folder)]
    return out
