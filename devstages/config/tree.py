"""A curriculum file and the files it `extends`, merged into one tree that remembers, for every
key path, the file it came from (so an error names the right file)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping

from devstages.config.errors import InputError
from devstages.config.yaml_io import read_yaml

TOP_LEVEL_KEYS = ("extends", "name", "seed", "robot", "scene", "log", "stages")


class Tree:
    """A YAML tree plus, for every key path, the file it came from."""

    def __init__(self, data: Any, origin: dict[tuple, str]) -> None:
        self.data = data
        self.origin = origin

    def source(self, path: tuple) -> str:
        for n in range(len(path), -1, -1):
            if path[:n] in self.origin:
                return self.origin[path[:n]]
        return next(iter(self.origin.values()), "<config>")


def _origins(data: Any, shown: str, prefix: tuple = ()) -> dict[tuple, str]:
    out = {prefix: shown}
    if isinstance(data, Mapping):
        for k, v in data.items():
            out.update(_origins(v, shown, prefix + (k,)))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.update(_origins(v, shown, prefix + (i,)))
    return out


def stage_label(item: Any, index: int) -> Any:
    if isinstance(item, Mapping):
        return item.get("name") or item.get("stage") or index
    return index


def _merge(base: Tree, over: Tree) -> Tree:
    """`over` on top of `base`: mappings merge deeply, stage lists merge item by label."""
    data = copy.deepcopy(base.data)
    origin = dict(base.origin)

    def merge_into(dst, src, path, src_origin):
        """Merge mapping `src` (whose key paths came from `src_origin`) into `dst` at `path`."""
        for key, value in src.items():
            sub = path + (key,)
            if path == () and key == "stages" and isinstance(value, list) \
                    and isinstance(dst.get("stages"), list):
                merge_stages(dst["stages"], value)
            elif isinstance(value, Mapping) and isinstance(dst.get(key), Mapping):
                merge_into(dst[key], value, sub, src_origin)
            elif value is None and _is_gate_metric(sub) and key in dst:
                # `metric: null` in an extending file drops the parent's gate on that metric
                del dst[key]
                _drop_origins(origin, sub)
            else:
                dst[key] = copy.deepcopy(value)
                _drop_origins(origin, sub)
                origin.update({p: s for p, s in src_origin.items() if p[:len(sub)] == sub})

    def merge_stages(dst_list, src_list):
        labels = [stage_label(item, i) for i, item in enumerate(dst_list)]
        n_parent = len(dst_list)
        placed = []  # where each item of the extending file landed, in its order
        for j, item in enumerate(src_list):
            label = stage_label(item, j)
            src_prefix = ("stages", j)
            i = labels.index(label) if label in labels and isinstance(item, Mapping) \
                else len(dst_list)
            # the extending file's paths for this item, renumbered to where it lands
            item_origin = {("stages", i) + p[2:]: s for p, s in over.origin.items()
                           if p[:2] == src_prefix}
            if i < len(dst_list):
                merge_into(dst_list[i], item, ("stages", i), item_origin)
            else:
                dst_list.append(copy.deepcopy(item))
                labels.append(label)
                origin.update(item_origin)
            if i not in placed:
                placed.append(i)
        _reorder_stages(dst_list, origin, stage_order(n_parent, placed))

    if not isinstance(data, dict):
        return over
    merge_into(data, over.data, (), over.origin)
    return Tree(data, origin)


def _is_gate_metric(path: tuple) -> bool:
    """stages[i].gate.<metric>"""
    return len(path) == 4 and path[0] == "stages" and path[2] == "gate"


def stage_order(n_parent: int, placed: list[int]) -> list[int]:
    """The merged stage list's order: the extending file's stages in the order it lists them
    (`placed`: their indices, a parent's stage at its own index, a new one after the parent's),
    each parent stage it does not list right after the parent stage before it (first when none
    is), so a file that lists a parent's stage places it where it lists it."""
    order = list(placed)
    for k in range(n_parent):
        if k not in order:
            order.insert(order.index(k - 1) + 1 if k > 0 else 0, k)
    return order


def _reorder_stages(stages: list, origin: dict, order: list[int]) -> None:
    """Put `stages` in `order` (old indices), renumbering the key paths' origins with them."""
    new_index = {old: new for new, old in enumerate(order)}
    moved = {("stages", new_index[p[1]]) + p[2:]: s for p, s in origin.items()
             if len(p) > 1 and p[0] == "stages" and isinstance(p[1], int)}
    for p in [p for p in origin if len(p) > 1 and p[0] == "stages" and isinstance(p[1], int)]:
        del origin[p]
    origin.update(moved)
    stages[:] = [stages[i] for i in order]


def _drop_origins(origin: dict, prefix: tuple) -> None:
    for p in [p for p in origin if p[:len(prefix)] == prefix]:
        del origin[p]


def is_file(path: Path) -> bool:
    """Path.is_file, also False for a name the OS refuses (too long, a NUL byte)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def load_tree(path: Path, shown: str, chain: tuple = ()) -> Tree:
    resolved = path.resolve()
    if resolved in chain:
        raise InputError(shown, "extends", "circular 'extends'")
    data = read_yaml(path, shown)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(shown, "", "the top level must be a mapping of keys "
                         f"({', '.join(TOP_LEVEL_KEYS)})")
    tree = Tree(data, _origins(data, shown))
    parent = data.get("extends")
    if parent is None:
        return tree
    if not isinstance(parent, str):
        raise InputError(shown, "extends", "expected a file name (string)")
    parent_path = (path.parent / parent)
    parent_shown = str(Path(shown).parent / parent) if shown else parent
    if not is_file(parent_path):
        raise InputError(shown, "extends", f"no such file: {parent_shown}")
    base = load_tree(parent_path, parent_shown, chain + (resolved,))
    base.data.pop("extends", None)
    tree.data = {k: v for k, v in tree.data.items() if k != "extends"}
    return _merge(base, tree)
