"""`param`: a dataclass field with what validation and `devstages stages` need (help, unit,
range, choices). A leaf module (no devstages imports), so the scene and run configs and the
stage contract can all declare their fields with it without importing one another.
`devstages.core.stage` re-exports it: a stage writes `from devstages.core.stage import param`."""

from __future__ import annotations

import dataclasses
from typing import Any


def param(default: Any, *, help: str, unit: str = "", min: float | None = None,
          max: float | None = None, choices: tuple | None = None) -> Any:
    """A stage parameter: its default plus what `devstages stages` and validation need."""
    meta = {"help": help, "unit": unit, "min": min, "max": max, "choices": choices}
    if isinstance(default, (list, dict)):
        raise TypeError("use a tuple default for sequences so params stay frozen")
    return dataclasses.field(default=default, metadata=meta)
