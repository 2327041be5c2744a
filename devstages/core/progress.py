"""Terminal progress: long work never looks frozen, and --quiet keeps only the final table."""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


class Progress:
    def __init__(self, quiet: bool = False, stream: TextIO | None = None,
                 interval_s: float = 10.0) -> None:
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.live = bool(getattr(self.stream, "isatty", lambda: False)())
        self.interval_s = interval_s if not self.live else 0.1
        self._last_print = 0.0
        self._prefix = ""
        self._line_open = False

    def _emit(self, text: str, final: bool = False) -> None:
        if self.quiet:
            return
        if self.live:
            self.stream.write("\r\033[K" + text + ("\n" if final else ""))
            self._line_open = not final
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def stage_start(self, index: int, count: int, label: str, attempt: int,
                    max_attempts: int) -> None:
        self._prefix = f"[{index + 1}/{count}] {label} (attempt {attempt}/{max_attempts})"
        self._emit(self._prefix + " ...", final=not self.live)
        self._last_print = time.monotonic()

    def trial(self, k: int, n: int, latest: dict) -> None:
        now = time.monotonic()
        if now - self._last_print < self.interval_s and k < n:
            return
        self._last_print = now
        values = "  ".join(f"{name}={_fmt(v)}" for name, v in latest.items())
        self._emit(f"{self._prefix} trial {k}/{n}  {values}".rstrip())

    def message(self, text: str) -> None:
        self._emit(text, final=True)

    def stage_end(self, label: str, passed: bool, wall_s: float, gate_text: str) -> None:
        verdict = "passed" if passed else "FAILED"
        self._emit(f"{self._prefix}: {verdict} in {wall_s:.1f} s  {gate_text}".rstrip(),
                   final=True)
