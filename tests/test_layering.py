"""pybullet lives only in devstages/sim, mcap only in devstages/record."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "devstages"
LAYERS = {"pybullet": "sim", "pybullet_data": "sim", "pybullet_utils": "sim", "mcap": "record"}


def imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots


def test_simulator_and_log_libraries_stay_in_their_layer():
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        layer = path.relative_to(PACKAGE).parts[0]
        for module in imported_roots(path) & set(LAYERS):
            if layer != LAYERS[module]:
                offenders.append(f"{path.relative_to(PACKAGE.parent)} imports {module}")
    assert not offenders, "\n".join(offenders)


def test_layering_check_sees_imports():
    assert "pybullet" in imported_roots(PACKAGE / "sim" / "world.py")
