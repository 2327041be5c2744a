"""How a run is stopped from outside: Ctrl-C (SIGINT) and a cluster's pre-emption (SIGTERM) both
end it as KeyboardInterrupt, so the scheduler closes its log and summary and the run can be
continued with --resume. After the first, further signals are noted and not raised: a second
Ctrl-C right after the first must not cut the closing of the log or the writing of the report."""

from __future__ import annotations

import signal
import sys
from typing import Callable

_STOPS = (signal.SIGINT, signal.SIGTERM)


def install_stop_handlers(hold_after_first: bool = True) -> Callable[[], None]:
    """SIGINT and SIGTERM raise KeyboardInterrupt once (then, with hold_after_first, are only
    noted); returns what puts the previous handlers back (after a stop with hold_after_first:
    ignores them). Nothing happens off the main thread (signal handlers belong to it)."""
    state = {"stopped": False}

    def handler(signum, frame):
        if state["stopped"] and hold_after_first:
            print("devstages: still closing the run's log and report; one moment",
                  file=sys.stderr)
            return
        state["stopped"] = True
        raise KeyboardInterrupt

    previous = {}
    try:
        for sig in _STOPS:
            previous[sig] = signal.signal(sig, handler)
    except ValueError:  # not the main thread (e.g. called from a test runner thread)
        pass

    def restore() -> None:
        for sig, old in previous.items():
            if state["stopped"] and hold_after_first:
                # the process is on its way out: a late Ctrl-C must not cut its exit (an
                # ignored signal stays ignored while the interpreter shuts down)
                old = signal.SIG_IGN
            signal.signal(sig, old if old is not None else signal.SIG_DFL)

    return restore


def defer_stops() -> Callable[[], None]:
    """Hold SIGINT and SIGTERM back (blocked, not lost) until the returned function is called:
    while a run folder is being set up, a stop would leave it without a summary or a closed
    log; once released, a held signal is delivered there and then."""
    try:
        before = signal.pthread_sigmask(signal.SIG_BLOCK, _STOPS)
    except (AttributeError, OSError):  # a platform without thread signal masks
        return lambda: None

    def release() -> None:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)

    return release
