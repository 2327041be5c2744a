"""Load a curriculum: YAML with `extends`, `--set` overrides, then complete validation.

Everything a run checks before it starts is checked here, before pybullet is opened, and every
problem is an InputError naming the file and the key path.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from devstages.config import dataclass_io
from devstages.config.errors import InputError, did_you_mean, format_path
from devstages.config.model import GateBound, LogConfig, RunConfig, StageEntry

TOP_LEVEL_KEYS = ("extends", "name", "seed", "robot", "scene", "log", "stages")
STAGE_KEYS = ("stage", "name", "params", "gate", "max_attempts")
GATE_KEYS = ("min", "max")
REPO_ROOT = Path(__file__).resolve().parents[2]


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
    loader = _UniqueKeyLoader(text)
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


class _Tree:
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


def _stage_label(item: Any, index: int) -> Any:
    if isinstance(item, Mapping):
        return item.get("name") or item.get("stage") or index
    return index


def _merge(base: _Tree, over: _Tree) -> _Tree:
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
            else:
                dst[key] = copy.deepcopy(value)
                _drop_origins(origin, sub)
                origin.update({p: s for p, s in src_origin.items() if p[:len(sub)] == sub})

    def merge_stages(dst_list, src_list):
        labels = [_stage_label(item, i) for i, item in enumerate(dst_list)]
        for j, item in enumerate(src_list):
            label = _stage_label(item, j)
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

    if not isinstance(data, dict):
        return over
    merge_into(data, over.data, (), over.origin)
    return _Tree(data, origin)


def _drop_origins(origin: dict, prefix: tuple) -> None:
    for p in [p for p in origin if p[:len(prefix)] == prefix]:
        del origin[p]


def _load_tree(path: Path, shown: str, chain: tuple = ()) -> _Tree:
    resolved = path.resolve()
    if resolved in chain:
        raise InputError(shown, "extends", "circular 'extends'")
    data = read_yaml(path, shown)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(shown, "", "the top level must be a mapping of keys "
                         f"({', '.join(TOP_LEVEL_KEYS)})")
    tree = _Tree(data, _origins(data, shown))
    parent = data.get("extends")
    if parent is None:
        return tree
    if not isinstance(parent, str):
        raise InputError(shown, "extends", "expected a file name (string)")
    parent_path = (path.parent / parent)
    parent_shown = str(Path(shown).parent / parent) if shown else parent
    if not parent_path.is_file():
        raise InputError(shown, "extends", f"no such file: {parent_shown}")
    base = _load_tree(parent_path, parent_shown, chain + (resolved,))
    base.data.pop("extends", None)
    tree.data = {k: v for k, v in tree.data.items() if k != "extends"}
    return _merge(base, tree)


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


def _apply_override(tree: _Tree, text: str) -> None:
    parts, value = parse_override(text)
    node = tree.data
    path: list = []
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, list):
            index = _find_stage(node, part) if path == ["stages"] else None
            if index is None and part.isdigit() and int(part) < len(node):
                index = int(part)
            if index is None:
                labels = [str(_stage_label(s, i)) for i, s in enumerate(node)]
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
                node = node[part]
        else:
            raise InputError("--set", format_path(path), "is not a mapping")
    tree.origin[tuple(path)] = "--set"
    for p in [p for p in tree.origin if p[:len(path)] == tuple(path) and len(p) > len(path)]:
        tree.origin[p] = "--set"


def _find_stage(stages: list, key: str) -> int | None:
    for i, item in enumerate(stages):
        if isinstance(item, Mapping) and str(_stage_label(item, i)) == key:
            return i
    return None


def resolve_robot(name: Any, config_path: Path, where: tuple[str, str]) -> Path:
    """A robot folder (with robot.yaml) by name (robots/<name>) or by path."""
    if not isinstance(name, str) or not name:
        raise InputError(*where, "expected a robot name (a folder in robots/) or a path")
    candidates = []
    as_path = Path(name)
    if "/" in name or as_path.is_absolute():
        candidates += [config_path.parent / as_path, Path.cwd() / as_path]
    else:
        candidates += [config_path.parent.parent / "robots" / name,
                       config_path.parent / "robots" / name,
                       Path.cwd() / "robots" / name, REPO_ROOT / "robots" / name]
    for folder in candidates:
        if (folder / "robot.yaml").is_file():
            return folder.resolve()
    known = sorted({p.parent.name for root in {REPO_ROOT / "robots", Path.cwd() / "robots"}
                    if root.is_dir() for p in root.glob("*/robot.yaml")})
    raise InputError(*where, f"no robot folder with a robot.yaml for '{name}'"
                     + did_you_mean(name, known))


def check_robot_folder(robot_dir: Path):
    """The robot's YAML parses and names a URDF that exists (before any simulator opens)."""
    from devstages.sim.robot_spec import load_robot_spec

    shown = str(robot_dir / "robot.yaml")
    read_yaml(robot_dir / "robot.yaml", shown)  # syntax errors with line numbers
    try:
        spec = load_robot_spec(robot_dir)
    except (KeyError, ValueError, TypeError, AttributeError) as exc:
        raise InputError(shown, "", f"invalid robot description: {exc}") from None
    if not spec.urdf_path.is_file():
        raise InputError(shown, "urdf", f"no such file: {spec.urdf_path}")
    for key, message in _robot_urdf_problems(spec):
        raise InputError(shown, key, message)
    return spec


def _robot_urdf_problems(spec) -> list[tuple[str, str]]:
    """What robot.yaml names must exist in its URDF (joints of each group, links of tips,
    cameras and touch sensors) and the home posture within the URDF limits: checked here so a
    misnamed joint is bad input before a simulator opens, not a crash when the world loads."""
    import xml.etree.ElementTree as ET

    from devstages.sim.urdf_chain import parse_joints

    try:
        joints = parse_joints(spec.urdf_path)
    except (ET.ParseError, AttributeError, ValueError) as exc:
        return [("urdf", f"cannot read the URDF {spec.urdf_path.name}: {exc}")]
    by_name = {j.name: j for j in joints.values()}
    links = set(joints) | {j.parent for j in joints.values()}
    problems = []
    for group in spec.groups.values():
        unknown = [j for j in group.joints if j not in by_name]
        if unknown:
            problems.append((f"groups.{group.name}.joints", "not joints of the URDF: "
                             + ", ".join(unknown) + did_you_mean(unknown[0], by_name)))
            continue
        for joint, q in zip(group.joints, spec.home.get(group.name, ())):
            j = by_name[joint]
            if j.kind != "continuous" and not j.lower - 1e-9 <= q <= j.upper + 1e-9:
                problems.append((f"home.{group.name}", f"{joint} = {q:g} is outside its URDF "
                                 f"limits [{j.lower:g}, {j.upper:g}]"))
    for section, names in (("tips", spec.tips),
                           ("cameras", {n: c.link for n, c in spec.cameras.items()}),
                           ("touch", spec.touch)):
        for name, link in names.items():
            if link not in links:
                problems.append((f"{section}.{name}", f"'{link}' is not a link of the URDF"
                                 + did_you_mean(link, links)))
    return problems


def robot_fingerprint(robot_dir: Path) -> str:
    """sha256 over robot.yaml and the URDF it names, so a changed robot is noticed."""
    import hashlib

    from devstages.sim.robot_spec import load_robot_spec

    digest = hashlib.sha256()
    for path in (robot_dir / "robot.yaml", load_robot_spec(robot_dir).urdf_path):
        digest.update(path.read_bytes())
    return digest.hexdigest()


def load_config(path: str | Path, overrides: Iterable[str] = (),
                stage_table: Mapping[str, Any] | None = None,
                available_products: Iterable[str] = ()) -> RunConfig:
    """Load, merge, override and validate a curriculum completely (no simulation)."""
    from devstages.sim.scene_config import SceneConfig, scene_problems
    from devstages.stages.registry import stage_table as registered_stages

    path = Path(path)
    shown = str(path)
    tree = _load_tree(path, shown)
    for text in overrides:
        _apply_override(tree, text)
    data = tree.data
    src = tree.source
    # registered names (built-in, entry points); a 'module:Class' a config names is added as
    # it resolves, so the scheduler (and a sweep's worker) find the same class
    table = dict(stage_table if stage_table is not None else registered_stages())

    for key in data:
        if key not in TOP_LEVEL_KEYS:
            raise InputError(src((key,)), str(key), "unknown key" + did_you_mean(str(key),
                                                                                 TOP_LEVEL_KEYS))
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        raise InputError(src(("name",)), "name", "expected a non-empty string")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(src(("seed",)), "seed", f"expected a non-negative int, got {seed!r}")
    robot_name = data.get("robot", "baltazar")
    robot_dir = resolve_robot(robot_name, path, (src(("robot",)), "robot"))
    robot_spec = check_robot_folder(robot_dir)
    scene = dataclass_io.build(SceneConfig, data.get("scene"), ("scene",), src)
    for key, message in scene_problems(scene):
        raise InputError(src(("scene",) + key), format_path(("scene",) + key), message)
    log = dataclass_io.build(LogConfig, data.get("log"), ("log",), src)

    raw_stages = data.get("stages")
    if not isinstance(raw_stages, list) or not raw_stages:
        raise InputError(src(("stages",)), "stages", "expected a non-empty list of stages")
    entries = []
    provided = set(available_products)
    provider: dict[str, str] = {}
    warnings: list[str] = []
    for i, item in enumerate(raw_stages):
        entry = _stage_entry(item, i, src, table, scene, robot_spec,
                             registered=stage_table is None)
        if entry.label in {e.label for e in entries}:
            raise InputError(src(("stages", i, "name")), format_path(("stages", i, "name")),
                             f"label '{entry.label}' is used twice; give each stage a unique "
                             "'name'")
        cls = _stage_cls(table, entry.stage)
        for need in cls.requires:
            if need not in provided:
                raise InputError(src(("stages", i)), format_path(("stages", i, "stage")),
                                 f"stage '{entry.stage}' requires product '{need}', which no "
                                 "earlier stage (or --resume folder) provides")
        for product in cls.provides:
            if product in provider:
                raise InputError(src(("stages", i)), format_path(("stages", i, "stage")),
                                 f"product '{product}' is already provided by stage "
                                 f"'{provider[product]}'")
            provider[product] = entry.label
            provided.add(product)
        entries.append(entry)
        if entry.max_attempts > 1 and not cls.retry_keeps_learning:
            where = ("stages", i, "max_attempts")
            warnings.append(InputError(src(where), format_path(where), (
                f"stage '{entry.stage}' learns nothing between attempts, so its "
                f"{entry.max_attempts} attempts only re-measure: a second draw at the gate, "
                "not more learning (devstages stages shows which stages keep learning)")).line())
    return RunConfig(name=name, seed=seed, robot=robot_name, robot_dir=robot_dir, scene=scene,
                     log=log, stages=tuple(entries), source=path,
                     robot_sha256=robot_fingerprint(robot_dir), stage_table=table,
                     warnings=tuple(warnings))


def _stage_cls(table, name):
    from devstages.stages.registry import stage_class

    return stage_class(name, table)


def _resolve_stage(stage: str, table: dict, src, base: tuple, registered: bool):
    """The class `stage` names (registered or 'package.module:Class'), checked against the
    stage contract; bad input (file: stages[i].stage: why) if it is unknown, does not import or
    breaks the contract. The resolved class goes into `table`. `registered`: `table` is the
    registry's (so a name two packages register is refused), not one a caller gave."""
    from devstages.core.plugins import PluginError, is_class_path
    from devstages.stages.registry import resolve_stage

    where = base + ("stage",)
    try:
        cls, _ = resolve_stage(stage, None if registered else table)
    except KeyError:
        hint = did_you_mean(stage, table)
        raise InputError(src(where), format_path(where), f"unknown stage '{stage}'" + hint
                         + ("" if "did you mean" in hint else
                            " (or name a class as 'package.module:Class')")) from None
    except PluginError as exc:
        raise InputError(src(where), format_path(where), str(exc)) from None
    if is_class_path(stage):
        table[stage] = cls
    return cls


def _stage_entry(item: Any, i: int, src, table: dict, scene, robot, *,
                 registered: bool = True) -> StageEntry:
    base = ("stages", i)
    if not isinstance(item, Mapping):
        raise InputError(src(base), format_path(base),
                         "expected a mapping with 'stage' (and optional name, params, gate, "
                         "max_attempts)")
    for key in item:
        if key not in STAGE_KEYS:
            raise InputError(src(base + (key,)), format_path(base + (key,)),
                             "unknown key" + did_you_mean(str(key), STAGE_KEYS))
    stage = item.get("stage")
    if not isinstance(stage, str):
        raise InputError(src(base), format_path(base + ("stage",)),
                         "required: a registered stage name (devstages stages) or "
                         "'package.module:Class'")
    cls = _resolve_stage(stage, table, src, base, registered)
    # a stage named by its class path is labelled by the class's name unless given one
    label = item.get("name", cls.name if ":" in stage else stage)
    if not isinstance(label, str) or not label or "/" in label or " " in label:
        raise InputError(src(base + ("name",)), format_path(base + ("name",)),
                         "expected a label without spaces or '/'")
    params = dataclass_io.build(cls.Params, item.get("params"), base + ("params",), src)
    for key, message in cls.check_params(params, scene, robot):
        where = base + ("params", key)
        raise InputError(src(where), format_path(where), message)
    metrics = set(cls.metric_names(params))
    raw_gate = item.get("gate")
    if raw_gate is None:
        raw_gate = {m: dict(b) for m, b in cls.default_gate.items()}
    if not isinstance(raw_gate, Mapping):
        raise InputError(src(base + ("gate",)), format_path(base + ("gate",)),
                         "expected a mapping of metric: {min: x} or {max: x}")
    if not raw_gate:
        raise InputError(src(base + ("gate",)), format_path(base + ("gate",)),
                         f"stage '{stage}' needs a gate: at least one metric with min or max "
                         f"(metrics: {', '.join(sorted(metrics))})")
    gate = {}
    for metric, bound in raw_gate.items():
        gpath = base + ("gate", metric)
        if metric not in metrics:
            raise InputError(src(gpath), format_path(gpath),
                             f"stage '{stage}' produces no metric '{metric}'"
                             + did_you_mean(str(metric), metrics))
        built = dataclass_io.build(GateBound, bound, gpath, src)
        if built.min is None and built.max is None:
            raise InputError(src(gpath), format_path(gpath), "give min, max or both")
        gate[metric] = built
    attempts = item.get("max_attempts", 1)
    if isinstance(attempts, bool) or not isinstance(attempts, int) or attempts < 1:
        raise InputError(src(base + ("max_attempts",)), format_path(base + ("max_attempts",)),
                         f"expected an int >= 1, got {attempts!r}")
    return StageEntry(stage=stage, label=label, params=params, gate=gate, max_attempts=attempts)
