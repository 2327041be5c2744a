import os
import sys
from pathlib import Path

# the same BLAS pinning as the CLI (devstages/__init__.py), before anything imports numpy
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "BLIS_NUM_THREADS",
              "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import fake_stages  # noqa: E402


@pytest.fixture
def fake_registry(monkeypatch):
    """Register the test stages beside the built-in ones (the CLI and replay use the registry)."""
    from devstages.stages import registry

    for name, cls in fake_stages.TABLE.items():
        monkeypatch.setitem(registry.STAGES, name, cls)
    return registry.STAGES


@pytest.fixture
def write_config(tmp_path):
    """Write a YAML text into tmp_path/configs/<name> and return its path."""

    def write(text: str, name: str = "c.yaml") -> Path:
        folder = tmp_path / "configs"
        folder.mkdir(exist_ok=True)
        path = folder / name
        path.write_text(text)
        return path

    return write
