"""Read one YAML file as a config reads it: duplicate keys refused, aliases expanded but
bounded (no alias bomb, no cycle), no shared objects; every problem an InputError with the line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from devstages.config.errors import InputError


class _UniqueKeyLoader(yaml.SafeLoader):
    """A SafeLoader that refuses duplicate keys (PyYAML silently keeps the last one)."""


def _construct_mapping(loader, node, deep=False):
    """Duplicate keys written in this mapping are an error; keys a merge (`<<: *base`) brings
    in may be overridden, as YAML means them to be."""
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            mark = key_node.start_mark
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key '{key}' (line {mark.line + 1})", mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _construct_mapping)


# A config is a few hundred nodes; aliases that expand past this are an alias bomb ("billion
# laughs"): the loader and the checks after it walk the expanded tree.
MAX_EXPANDED_NODES = 100_000


def read_yaml(path: Path, shown: str) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(shown, "", "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(shown, "", f"cannot read: {exc}") from None
    try:
        loader = _UniqueKeyLoader(text)  # refuses control characters (a NUL) at once
    except yaml.YAMLError as exc:
        raise InputError(shown, "", f"YAML syntax error: {str(exc).splitlines()[0]}") from None
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_expansion(node, shown)
        return _unshared(loader.construct_document(node))
    except RecursionError:
        raise InputError(shown, "", "YAML is nested too deeply (a recursive anchor?)") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(shown, where, f"YAML syntax error: {problem}") from None
    finally:
        loader.dispose()


def _unshared(data: Any) -> Any:
    """A copy in which no two places share an object, so `--set` on one alias's place does not
    change the others (aliases are expanded here; _check_expansion bounds the size)."""
    if isinstance(data, dict):
        return {k: _unshared(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_unshared(v) for v in data]
    return data


def _check_expansion(root: yaml.Node, shown: str) -> None:
    """Refuse a node graph that aliases make cyclic (an anchor containing its own alias) or that
    expands to more than MAX_EXPANDED_NODES: sizes are counted per distinct node, so the check
    itself costs only the size of the file, not of its expansion. Aliases for small reuse (an
    object spec, `<<: *defaults`) stay allowed."""
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()

    def size(node: yaml.Node) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in open_nodes:
            raise InputError(shown, "", "YAML is nested too deeply (a recursive anchor?)")
        open_nodes.add(key)
        total = 1
        if isinstance(node, yaml.SequenceNode):
            total += sum(size(child) for child in node.value)
        elif isinstance(node, yaml.MappingNode):
            total += sum(size(k) + size(v) for k, v in node.value)
        open_nodes.discard(key)
        if total > MAX_EXPANDED_NODES:
            mark = node.start_mark
            raise InputError(shown, f"line {mark.line + 1}", (
                f"YAML aliases expand this to more than {MAX_EXPANDED_NODES:,} values (an "
                "alias bomb?); a config needs a few hundred: write it out or nest fewer "
                "aliases"))
        sizes[key] = total
        return total

    size(root)
