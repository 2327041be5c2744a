"""Checks of a stage's parameters against the scene config, shared by the stages that need them."""

from __future__ import annotations

from devstages.config.errors import did_you_mean


def held_target_problems(scene, name: str, field: str = "target") -> list[tuple[str, str]]:
    """The named object must exist and be kinematic (the experimenter holds it in the air)."""
    objects = {o.name: o for o in scene.objects}
    if name not in objects:
        return [(field, f"the scene has no object '{name}'" + did_you_mean(name, objects)
                 + "; add a kinematic sphere to scene.objects")]
    if not objects[name].kinematic:
        return [(field, f"scene object '{name}' must be kinematic: true (the experimenter "
                        "holds it in the air)")]
    return []
