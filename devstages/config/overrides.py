"""`--set KEY.PATH=VALUE` (and a sweep's `--grid` keys): parse one override and apply it to a
merged tree, a stage addressed by its label or index; the tree records "--set" as the source."""

from __future__ import annotations

from typing import Any, Mapping

import yaml

from devstages.config.errors import InputError, did_you_mean, format_path
from devstages.config.tree import Tree, stage_label


def parse_override(text: str) -> tuple[list[str], Any]:
    """'stages.vergence.params.trials=5' -> (['stages', 'vergence', 'params', 'trials'], 5)."""
    if "=" not in text:
        raise InputError("--set", text, "expected KEY.PATH=VALUE")
    key, _, raw = text.partition("=")
    parts = [p for p in key.strip().split(".")]
    if not key.strip() or any(not p for p in parts):
        raise InputError("--set", text, "expected KEY.PATH=VALUE")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        raise InputError("--set", key, f"cannot parse value {raw!r} as YAML") from None
    return parts, value


def apply_override(tree: Tree, text: str) -> None:
    parts, value = parse_override(text)
    node = tree.data
    path: list = []
    created: list[tuple] = []
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            index = _find_stage(node, part) if path == ["stages"] else None
            if index is None and part.isdigit() and int(part) < len(node):
                index = int(part)
            if index is None:
                labels = [str(stage_label(s, i)) for i, s in enumerate(node)]
                raise InputError("--set", format_path(path + [part]),
                                 "no such stage (by label or index)" + did_you_mean(part, labels))
            path.append(index)
            if last:
                node[index] = value
            else:
                node = node[index]
        elif isinstance(node, dict):
            path.append(part)
            if last:
                node[part] = value
            else:
                if not isinstance(node.get(part), (dict, list)):
                    node[part] = {}
                    created.append(tuple(path))
                node = node[part]
        else:
            raise InputError("--set", format_path(path), "is not a mapping")
    for made in created:  # a mapping --set created is --set's, whoever holds its parent
        tree.origin[made] = "--set"
    tree.origin[tuple(path)] = "--set"
    for p in [p for p in tree.origin if p[:len(path)] == tuple(path) and len(p) > len(path)]:
        tree.origin[p] = "--set"


def _find_stage(stages: list, key: str) -> int | None:
    for i, item in enumerate(stages):
        if isinstance(item, Mapping) and str(stage_label(item, i)) == key:
            return i
    return None
