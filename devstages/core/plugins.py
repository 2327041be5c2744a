"""Finding classes by name, for the stage and the product registries (both a `Registry`): a
built-in table, installed packages' entry points, and "package.module:Class" strings
(Gymnasium's `entry_point`, pytest's plugins). Each name carries where it came from, so
`devstages stages` can say, and every failure is one line (a PluginError) that the config loader
turns into bad input naming the file and key.
"""

from __future__ import annotations

import importlib
import re
import traceback
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Callable, Mapping

STAGE_GROUP = "devstages.stages"
PRODUCT_GROUP = "devstages.products"

_TARGET = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


class PluginError(ValueError):
    """A name that does not resolve to a usable class: one line, shown as bad input."""


@dataclass(frozen=True)
class Source:
    """One name in a registry: what it points at and where that came from."""

    name: str
    target: Any          # "module:Class", or the class itself (registered at run time)
    origin: str          # "built-in", "entry point of <dist> <version>", "module path", ...
    shadowed_by: str = ""  # set when another source owns the name (the entry point is unused)

    @property
    def target_text(self) -> str:
        return class_path(self.target) if not isinstance(self.target, str) else self.target


def is_class_path(text: str) -> bool:
    """'package.module:Class' (what a config may name instead of a registered name)."""
    return isinstance(text, str) and ":" in text


def class_path(obj: Any) -> str:
    return f"{obj.__module__}:{obj.__qualname__}"


def import_target(target: str) -> Any:
    """Import "package.module:Attr.Path" and return the object; PluginError (one line) if not."""
    if not _TARGET.match(target or ""):
        raise PluginError(f"'{target}' is not 'package.module:Class'")
    module_name, _, attr_path = target.partition(":")
    try:
        obj = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and (module_name == exc.name or module_name.startswith(exc.name + ".")):
            raise PluginError(f"cannot import '{target}': no module named '{exc.name}' (is its "
                              "package installed, or its folder on PYTHONPATH?)") from None
        raise PluginError(f"cannot import '{target}': {_raised(exc)}") from None
    except SyntaxError as exc:
        raise PluginError(f"cannot import '{target}': SyntaxError: {exc.msg} "
                          f"({exc.filename}:{exc.lineno})") from None
    except Exception as exc:  # noqa: BLE001 - whatever a plugin's import raises is its bug
        raise PluginError(f"cannot import '{target}': {_raised(exc)}") from None
    for part in attr_path.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise PluginError(f"cannot import '{target}': module '{module_name}' has no "
                              f"attribute '{attr_path}'") from None
    return obj


def _raised(exc: BaseException) -> str:
    """'TypeError: ... (file.py:12)': the exception and the innermost frame that raised it."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" ({frames[-1].filename}:{frames[-1].lineno})" if frames else ""
    text = str(exc).strip().splitlines()
    return f"importing it raised {type(exc).__name__}: {text[0] if text else ''}{where}"


def entry_point_sources(group: str) -> list[Source]:
    """Every installed entry point of `group`, with the distribution that declares it."""
    found = []
    for ep in metadata.entry_points(group=group):
        dist = getattr(ep, "dist", None)
        origin = "entry point"
        if dist is not None:
            origin = f"entry point of {dist.metadata['Name']} {dist.version}"
        found.append(Source(ep.name, ep.value, origin))
    return sorted(found, key=lambda s: (s.name, s.origin))


def merged_sources(builtins: Mapping[str, Any], group: str,
                   builtin_origin: Callable[[Any], str]) -> dict[str, list[Source]]:
    """name -> its sources, the one in use first: the built-in table (with names registered at
    run time) wins over entry points (an entry point that loses is kept, marked shadowed);
    a name several packages register keeps them all, and resolving it is refused."""
    out: dict[str, list[Source]] = {}
    for name, target in builtins.items():
        out[name] = [Source(name, target, builtin_origin(target))]
    for source in entry_point_sources(group):
        if source.name in builtins:
            owner = out[source.name][0]
            out[source.name].append(Source(source.name, source.target, source.origin,
                                           shadowed_by=owner.origin))
        else:  # two packages registering one name: refused when used (resolve says why)
            out.setdefault(source.name, []).append(source)
    return out


def resolve(name: str, sources: Mapping[str, list[Source]], what: str,
            contract: Callable[[Any], list[str]]) -> tuple[Any, Source]:
    """The class a name means (a registered name or 'module:Class'), checked by `contract`."""
    if is_class_path(name):
        source = Source(name, name, "module path")
    elif name in sources:
        candidates = [s for s in sources[name] if not s.shadowed_by]
        if len(candidates) > 1:
            raise PluginError(f"{what} '{name}' is registered by several packages ("
                              + ", ".join(s.origin for s in candidates)
                              + "); name one by its 'package.module:Class'")
        source = candidates[0]
    else:
        raise KeyError(name)
    cls = import_target(source.target) if isinstance(source.target, str) else source.target
    problems = contract(cls)
    if problems:
        shown = name if source.origin in ("built-in", "module path") else \
            f"{name} ({source.origin}: {source.target_text})"
        raise PluginError(f"{what} '{shown}' breaks the {what} contract: " + "; ".join(problems))
    return cls, source


def builtin_origin(builtin_table: Mapping[str, Any]) -> Callable[[Any], str]:
    """'built-in' for the targets of the shipped table, 'registered at run time' otherwise."""
    shipped = {v for v in builtin_table.values() if isinstance(v, str)}

    def origin(target: Any) -> str:
        return "built-in" if isinstance(target, str) and target in shipped \
            else "registered at run time"
    return origin


class Registry:
    """Classes by name: a built-in table (name -> "module:Class", or a class registered at run
    time by `table[name] = cls`), then the installed entry points of `group`; each class that is
    resolved is checked by `contract(cls) -> [problem, ...]`."""

    def __init__(self, what: str, group: str, table: dict[str, Any],
                 contract: Callable[[Any], list[str]]) -> None:
        self.what = what
        self.group = group
        self.table = table  # mutated in place by whoever registers at run time
        self._origin = builtin_origin(dict(table))  # the shipped entries are "built-in"
        self._contract = contract

    def sources(self) -> dict[str, list[Source]]:
        """name -> [Source, ...], the one in use first (merged_sources)."""
        return merged_sources(self.table, self.group, self._origin)

    def in_use(self) -> dict[str, Any]:
        """name -> "module:Class" or class, for every name that resolves to one source."""
        return {name: sources[0].target for name, sources in self.sources().items()
                if not sources[0].shadowed_by}

    def resolve(self, name: str, table: Mapping[str, Any] | None = None) -> tuple[Any, Source]:
        """(class, Source) for a registered name (in `table` when given) or 'module:Class',
        checked against the contract; KeyError when unknown, PluginError when unusable."""
        if table is not None:
            sources = {n: [Source(n, t, "given table")] for n, t in table.items()}
        else:
            sources = self.sources()
        return resolve(name, sources, self.what, self._contract)

    def load(self, name: str, table: Mapping[str, Any] | None = None) -> Any:
        """The class for `name` from `table` (default: the built-in table) without the contract
        check, else a 'module:Class' path, else resolved among every source."""
        target = (table if table is not None else self.table).get(name)
        if target is None:
            if is_class_path(name):
                return import_target(name)
            return self.resolve(name)[0]
        return load_target(target)


def load_target(target: Any) -> Any:
    """A table entry's class: imported when it is a "module:Class" string."""
    return import_target(target) if isinstance(target, str) else target
