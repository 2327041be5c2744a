"""`python -m devstages.sweep.worker TASK_DIR`: run one sweep task laid out by task.lay_out
(configs/run.yaml, robots/, stages.json) into TASK_DIR/run; the exit code is `devstages run`'s."""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    import signal

    from devstages.cli import main as cli_main

    # a Ray worker ignores (or blocks) SIGINT and its children inherit that; the sweep stops a
    # run by SIGINT, so the run can close its log and summary
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from devstages.stages import registry

    task_dir = Path(argv[0])
    registry.STAGES.update(json.loads((task_dir / "stages.json").read_text()))
    return cli_main(["run", str(task_dir / "configs" / "run.yaml"), "--out",
                     str(task_dir / "run"), "--quiet"])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
