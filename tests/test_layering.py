"""The layers of docs/ARCHITECTURE.md, enforced: every module of devstages imports only what the
"may import" column of its row allows (devstages layers and third-party packages; the standard
library always), and the layers' import graph has no cycle. The table is read from the doc, so
the doc and this test cannot drift apart.

A row's first cell names its paths (`devstages/<folder>/` or `devstages/<module>.py`, several
allowed); a module belongs to the row with the longest path that contains it. A row is named by
its first path without `devstages/`, a trailing `/` or `.py` (`config`, `core/scheduler`). The
"may import" cell lists row names and third-party top-level packages, comma-separated, or `-`.
Every import counts, also one inside a function; imports under `if TYPE_CHECKING:` do not (no
run-time dependency).
"""

import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "devstages"
DOC = ROOT / "docs" / "ARCHITECTURE.md"
STDLIB = set(sys.stdlib_module_names)


# -- reading the table ----------------------------------------------------------------------------
def parse_layer_table(text: str) -> dict[str, dict]:
    """row name -> {"paths": [...], "may": set of names} from the doc's `| folder | job | may
    import |` table."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines)
                 if re.match(r"^\|\s*folder\s*\|.*\|\s*may import\s*\|\s*$", line))
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        paths = re.findall(r"`(devstages/[^`]*)`", cells[0])
        if not paths:
            continue  # layouts/, robots/: not Python
        may = {m.strip().strip("`") for m in cells[-1].split(",")} - {"-", "–", ""}
        rows[row_name(paths[0])] = {"paths": paths, "may": may}
    return rows


def row_name(path: str) -> str:
    name = path[len("devstages/"):]
    return name[:-3] if name.endswith(".py") else name.rstrip("/")


def row_of(rel_path: str, rows: dict[str, dict]) -> str | None:
    """The row whose path is the longest one holding `rel_path` ('devstages/...')."""
    best, best_len = None, -1
    for name, row in rows.items():
        for p in row["paths"]:
            hit = rel_path == p if p.endswith(".py") else rel_path.startswith(p)
            if hit and len(p) > best_len:
                best, best_len = name, len(p)
    return best


# -- reading the code -----------------------------------------------------------------------------
def _type_checking_only(tree: ast.AST) -> set[int]:
    """ids of the nodes inside `if TYPE_CHECKING:` blocks."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", getattr(node.test, "attr", "")) \
                == "TYPE_CHECKING":
            for child in node.body:
                skip |= {id(n) for n in ast.walk(child)}
    return skip


def imported_modules(source: str, package_root: Path) -> set[str]:
    """Every module a source imports, as dotted names; `from devstages.x import y` is
    `devstages.x.y` when y is a module, else `devstages.x`."""
    tree = ast.parse(source)
    skip = _type_checking_only(tree)
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] != package_root.name:
                out.add(node.module)
                continue
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                out.add(sub if module_file(sub, package_root) else node.module)
    return out


def module_file(dotted: str, package_root: Path) -> str | None:
    """'devstages/...' path of a devstages module (its file, or its package's __init__.py)."""
    parts = dotted.split(".")[1:]
    base = package_root.joinpath(*parts) if parts else package_root
    if base.with_suffix(".py").is_file():
        return str(base.with_suffix(".py").relative_to(package_root.parent))
    if (base / "__init__.py").is_file():
        return str((base / "__init__.py").relative_to(package_root.parent))
    return None


def import_edges(package_root: Path, rows: dict[str, dict]):
    """(module path, its row, imported thing, 'row'|'third', name) for every import."""
    moved = _moved_modules()
    for path in sorted(package_root.rglob("*.py")):
        rel = str(path.relative_to(package_root.parent))
        row = row_of(rel, rows)
        for mod in imported_modules(path.read_text(), package_root):
            top = mod.split(".")[0]
            if top == package_root.name:
                target = module_file(moved.get(mod, mod), package_root)
                yield rel, row, mod, "row", row_of(target, rows) if target else None
            elif top not in STDLIB:
                yield rel, row, mod, "third", top


def _moved_modules() -> dict[str, str]:
    from devstages.moved_modules import MOVED
    import devstages.stages  # noqa: F401  (registers its moved modules)

    return dict(MOVED)


def violations(package_root: Path, rows: dict[str, dict]) -> list[str]:
    out = []
    for rel, row, mod, kind, target in import_edges(package_root, rows):
        if row is None:
            out.append(f"{rel}: in no row of the layer table")
        elif kind == "row" and target is None:
            out.append(f"{rel} imports {mod}, which is in no row of the layer table")
        elif target != row and target not in rows[row]["may"]:
            what = "the layer" if kind == "row" else "the package"
            out.append(f"{rel} ({row}) imports {mod}: {what} '{target}' is not in its "
                       "'may import' column")
    return out


def layer_graph(package_root: Path, rows: dict[str, dict]) -> dict[str, set[str]]:
    graph = {name: set() for name in rows}
    for _, row, _, kind, target in import_edges(package_root, rows):
        if kind == "row" and row and target and target != row:
            graph[row].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the graph as [a, b, ..., a], or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


# -- the tests ------------------------------------------------------------------------------------
ROWS = parse_layer_table(DOC.read_text())


def test_the_doc_table_is_read():
    assert {"config", "core", "sim", "record", "stages", "param", "palette"} <= set(ROWS)
    assert "pybullet" in ROWS["sim"]["may"] and "mcap" in ROWS["record"]["may"]
    for name, row in ROWS.items():  # every name a row may import is a row or a package
        for m in row["may"]:
            assert m in ROWS or "/" not in m, f"{name}: '{m}' names no row"


def test_every_module_imports_only_what_its_row_may():
    problems = violations(PACKAGE, ROWS)
    assert not problems, "\n".join(problems)


def test_pybullet_and_mcap_stay_in_their_layer():
    for lib, layer in (("pybullet", "sim"), ("pybullet_data", "sim"),
                       ("pybullet_utils", "sim"), ("mcap", "record")):
        assert [n for n, row in ROWS.items() if lib in row["may"]] in ([layer], []), lib


def test_the_layers_import_graph_has_no_cycle():
    assert find_cycle(layer_graph(PACKAGE, ROWS)) is None, find_cycle(layer_graph(PACKAGE, ROWS))
    declared = {name: {m for m in row["may"] if m in ROWS} for name, row in ROWS.items()}
    assert find_cycle(declared) is None, f"the doc's table has a cycle: {find_cycle(declared)}"


# -- the checks see a violation -------------------------------------------------------------------
SYNTHETIC_TABLE = """
| folder | job | may import |
|---|---|---|
| `devstages/low/` | the bottom | numpy |
| `devstages/high/` | on top | low |
| `devstages/high/tool.py` | a tool | high, low, yaml |
"""


@pytest.fixture
def synthetic(tmp_path):
    def make(files: dict[str, str]):
        root = tmp_path / "devstages"
        for rel, text in {"__init__.py": "", "low/__init__.py": "", "high/__init__.py": "",
                          **files}.items():
            (root / rel).parent.mkdir(parents=True, exist_ok=True)
            (root / rel).write_text(text)
        rows = parse_layer_table(SYNTHETIC_TABLE)
        rows["__init__"] = {"paths": ["devstages/__init__.py"], "may": set()}
        return root, rows
    return make


def test_a_module_of_a_row_with_its_own_path_gets_that_rows_column(synthetic):
    root, rows = synthetic({"low/a.py": "import numpy\n",
                            "high/b.py": "from devstages.low import a\n",
                            "high/tool.py": "import yaml\nfrom devstages.high import b\n"})
    assert row_of("devstages/high/tool.py", rows) == "high/tool"
    assert row_of("devstages/high/b.py", rows) == "high"
    assert violations(root, rows) == []
    assert find_cycle(layer_graph(root, rows)) is None


def test_a_forbidden_import_is_a_violation(synthetic):
    root, rows = synthetic({
        "low/a.py": "def f():\n    from devstages.high import b\n    import yaml\n",
        "high/b.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                     "    from devstages.high import tool\n"})
    problems = violations(root, rows)
    assert any("devstages/low/a.py (low) imports devstages.high.b: the layer 'high'" in p
               for p in problems), problems
    assert any("imports yaml: the package 'yaml'" in p for p in problems), problems
    assert not any("high/b.py" in p for p in problems)  # TYPE_CHECKING only: no dependency


def test_a_cycle_between_layers_is_found(synthetic):
    root, rows = synthetic({"low/a.py": "import devstages.high.b\n",
                            "high/b.py": "from devstages.low import a\n"})
    assert find_cycle(layer_graph(root, rows)) in (["high", "low", "high"],
                                                   ["low", "high", "low"])
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
