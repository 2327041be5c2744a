"""Load a curriculum: YAML with `extends`, `--set` overrides, then complete validation.

Everything a run checks before it starts is checked here, before pybullet is opened, and every
problem is an InputError naming the file and the key path. Each step is its own module:
yaml_io (one file: duplicate keys, alias bound), tree (`extends`, merged, with each key path's
source file), overrides (`--set`), robot_check (the robot folder), validate (keys, types,
stages, gates, products -> RunConfig). This module is their public face: import from here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Mapping

from devstages.config.model import RunConfig
from devstages.config.overrides import apply_override, parse_override
from devstages.config.robot_check import (REPO_ROOT, check_robot_folder, resolve_robot,
                                          robot_fingerprint)
from devstages.config.tree import TOP_LEVEL_KEYS, load_tree
from devstages.config.validate import GATE_KEYS, STAGE_KEYS, validate_tree
from devstages.config.yaml_io import MAX_EXPANDED_NODES, read_yaml

__all__ = ["GATE_KEYS", "MAX_EXPANDED_NODES", "REPO_ROOT", "STAGE_KEYS", "TOP_LEVEL_KEYS",
           "check_robot_folder", "load_config", "parse_override", "read_yaml", "resolve_robot",
           "robot_fingerprint"]


def load_config(path: str | Path, overrides: Iterable[str] = (),
                stage_table: Mapping[str, Any] | None = None,
                available_products: Iterable[str] = ()) -> RunConfig:
    """Load, merge, override and validate a curriculum completely (no simulation)."""
    path = Path(path)
    tree = load_tree(path, str(path))
    for text in overrides:
        apply_override(tree, text)
    return validate_tree(tree, path, stage_table, available_products)
