"""pybullet's C code prints banners ("pybullet build time", "argv[0]=") straight to the process's
file descriptors; this keeps them off a researcher's terminal and out of piped JSON output."""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def c_output_silenced():
    """Send file descriptors 1 and 2 to /dev/null for the duration (Python's streams flushed)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [devnull]:
            os.close(fd)
