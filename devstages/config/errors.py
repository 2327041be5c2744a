"""Input errors that end in one line naming the file and the key path, and exit code 2."""

from __future__ import annotations

import difflib
from typing import Iterable


class InputError(Exception):
    """Bad input from a user: printed as one line, never as a traceback."""

    def __init__(self, source: str, key_path: str, message: str) -> None:
        self.source = str(source)
        self.key_path = key_path
        self.message = message
        super().__init__(self.line())

    def line(self) -> str:
        where = f"{self.source}: {self.key_path}" if self.key_path else self.source
        return f"{where}: {self.message}"


def did_you_mean(word: str, candidates: Iterable[str]) -> str:
    """'; did you mean 'x'?' for the closest candidate, or the known names when none is close."""
    candidates = sorted(set(candidates))
    close = difflib.get_close_matches(word, candidates, n=1, cutoff=0.6)
    if close:
        return f"; did you mean '{close[0]}'?"
    if candidates and len(candidates) <= 12:
        return "; known: " + ", ".join(candidates)
    return ""


def format_path(parts: Iterable) -> str:
    """('stages', 2, 'params', 'x') -> 'stages[2].params.x'."""
    out = ""
    for part in parts:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out
