"""`python -m devstages.sweep.worker TASK_DIR [--remove-if-orphaned]`: run one sweep task laid
out by task.lay_out (configs/run.yaml, robots/, stages.json) into TASK_DIR/run; the exit code is
`devstages run`'s.

The run lives in its own session (a terminal's Ctrl-C reaches only the sweep), so when whoever
started it dies (a SIGKILLed sweep, a Ray worker the OOM killer took) nothing would stop it: a
watchdog sees the parent go and interrupts the run (it closes its log and summary, exit 130);
with --remove-if-orphaned (a scratch folder nobody will collect) the folder is removed too."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import threading
import time
from pathlib import Path

PARENT_POLL_S = 0.5
ORPHAN_GRACE_S = 20.0  # after the interrupt, how long the run may take to close its files


def watch_parent(on_orphaned) -> threading.Thread | None:
    """Call on_orphaned() once, from a daemon thread, when this process's parent has gone."""
    parent = os.getppid()
    if parent <= 1:
        return None

    def loop():
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        on_orphaned()

    thread = threading.Thread(target=loop, name="devstages-parent-watch", daemon=True)
    thread.start()
    return thread


def main(argv: list[str]) -> int:
    from devstages.cli import main as cli_main

    # a Ray worker ignores (or blocks) SIGINT and its children inherit that; the sweep stops a
    # run by SIGINT, so the run can close its log and summary
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from devstages.stages import registry

    task_dir = Path(argv[0])
    remove_if_orphaned = "--remove-if-orphaned" in argv[1:]
    orphaned = threading.Event()

    def on_orphaned():
        orphaned.set()
        os.kill(os.getpid(), signal.SIGINT)  # the run stops as on Ctrl-C
        time.sleep(ORPHAN_GRACE_S)
        os._exit(137)  # it did not stop in time

    watch_parent(on_orphaned)
    registry.STAGES.update(json.loads((task_dir / "stages.json").read_text()))
    code = cli_main(["run", str(task_dir / "configs" / "run.yaml"), "--out",
                     str(task_dir / "run"), "--quiet"])
    if orphaned.is_set() and remove_if_orphaned:
        shutil.rmtree(task_dir, ignore_errors=True)
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
