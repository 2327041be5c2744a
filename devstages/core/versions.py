"""Versions recorded with every run, so a result can be traced to the code that made it."""

from __future__ import annotations

import platform
import subprocess
from functools import lru_cache
from importlib import metadata
from pathlib import Path

import devstages


def _dist_version(name: str) -> str:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "unknown"


def _git_commit() -> str:
    here = Path(devstages.__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], check=True,
                                capture_output=True, text=True, timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain",
                                "--untracked-files=no"], check=True, capture_output=True,
                               text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + ("-dirty" if dirty else "")


@lru_cache(maxsize=1)
def versions() -> dict[str, str]:
    return {"devstages": devstages.__version__, "pybullet": _dist_version("pybullet"),
            "numpy": _dist_version("numpy"), "scipy": _dist_version("scipy"),
            "mcap": _dist_version("mcap"), "python": platform.python_version(),
            "git_commit": _git_commit()}
