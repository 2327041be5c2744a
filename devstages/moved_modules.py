"""Old import paths of modules that moved: `import old.path` gives the module now at the new
one (the same object, so monkeypatching either name patches both). A lab's code written against
an old path keeps working; new code imports the new paths."""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

# old module path -> where that module lives now (devstages/__init__.py and
# devstages/stages/__init__.py register theirs)
MOVED: dict[str, str] = {}


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def find_spec(self, fullname, path=None, target=None):
        if fullname in MOVED:
            return importlib.util.spec_from_loader(fullname, self)
        return None

    def create_module(self, spec):
        return importlib.import_module(MOVED[spec.name])

    def exec_module(self, module):
        pass


def register(moves: dict[str, str]) -> None:
    """Answer each old path of `moves` with the module at its new path."""
    MOVED.update(moves)
    if not any(isinstance(f, _MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _MovedModuleFinder())
