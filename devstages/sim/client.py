"""pybullet's BulletClient with its bound functions kept: the stock one builds a new
functools.partial (after an inspect.isbuiltin check) on every call, a few percent of a run
spent in the look-up alone. Same functions, same arguments: nothing else changes."""

from __future__ import annotations

from devstages.sim.quiet import c_output_silenced

with c_output_silenced():
    from pybullet_utils.bullet_client import BulletClient


class CachedClient(BulletClient):
    def __getattr__(self, name):
        attribute = super().__getattr__(name)
        if name != "disconnect":  # disconnect marks the client closed: keep it uncached
            self.__dict__[name] = attribute  # found as an instance attribute from now on
        return attribute
