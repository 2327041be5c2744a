"""The 3-D scene in the log: foxglove.SceneUpdate entities and the frame tree (FrameTransforms).

Topics (each message a full snapshot of its topic: it deletes the topic's entities, then draws
them again, so a viewer that jumps to a time shows the right scene from that one message):
- `/scene/robot`, `/scene/demonstrator`: URDF visual primitives, locked to their link frames;
- `/scene/objects`: each visible object in its current colour, locked to its frame;
- `/scene/table`: the table in `world`;
- `/<stage label>/beliefs/<namespace>`: what a stage believes (translucent, labelled, in `world`),
  written by `RunContext.log_beliefs`.
Poses move with `/robot/tf` (parent links as in the URDFs), so the scene is sent at `log.scene_hz`.
"""

from __future__ import annotations

from typing import Any, Iterable, Sequence

import numpy as np

from devstages.record.writer import Recorder, stamp

FOREVER = {"sec": 0, "nsec": 0}
DELETE_ALL = 1  # foxglove.SceneEntityDeletion type ALL (0 is MATCHING_ID)
BELIEF_ALPHA = 0.45
_KIND_FIELD = {"box": "cubes", "cube": "cubes", "sphere": "spheres", "cylinder": "cylinders"}


def _vec3(v) -> dict:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quat(q) -> dict:
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def _colour(rgba) -> dict:
    return {"r": float(rgba[0]), "g": float(rgba[1]), "b": float(rgba[2]),
            "a": float(rgba[3]) if len(rgba) > 3 else 1.0}


def entity(entity_id: str, frame_id: str, t_ns: int, primitives: Iterable[Any] = (), *,
           frame_locked: bool = True, texts: Sequence[dict] = (),
           metadata: dict[str, str] | None = None) -> dict:
    """A foxglove.SceneEntity from primitives with `kind`, `size_m`, `position_m`,
    `quat_xyzw`, `rgba` (devstages.sim.scene_snapshot.Primitive or alike)."""
    fields = {name: [] for name in ("arrows", "cubes", "spheres", "cylinders", "lines",
                                    "triangles", "texts", "models")}
    for p in primitives:
        shape = {"pose": {"position": _vec3(p.position_m), "orientation": _quat(p.quat_xyzw)},
                 "size": _vec3(p.size_m), "color": _colour(p.rgba)}
        if p.kind == "cylinder":
            shape.update(bottom_scale=1.0, top_scale=1.0)
        fields[_KIND_FIELD[p.kind]].append(shape)
    fields["texts"] = list(texts)
    return {"timestamp": stamp(t_ns), "frame_id": frame_id, "id": entity_id,
            "lifetime": FOREVER, "frame_locked": bool(frame_locked),
            "metadata": [{"key": str(k), "value": str(v)} for k, v in (metadata or {}).items()],
            **fields}


def text(label: str, position_m, rgba=(1.0, 1.0, 1.0, 1.0), font_size_px: float = 14.0) -> dict:
    return {"pose": {"position": _vec3(position_m), "orientation": _quat((0, 0, 0, 1))},
            "billboard": True, "font_size": float(font_size_px), "scale_invariant": True,
            "color": _colour(rgba), "text": str(label)}


def write_scene(recorder: Recorder, topic: str, entities: list[dict], t_ns: int) -> None:
    """A full snapshot of a topic's entities (earlier ones deleted first)."""
    recorder.write_foxglove(topic, "foxglove.SceneUpdate", {
        "deletions": [{"timestamp": stamp(t_ns), "type": DELETE_ALL, "id": ""}],
        "entities": entities}, t_ns)


def write_frame_tree(recorder: Recorder, topic: str, links: Iterable[Any], t_ns: int) -> None:
    """foxglove.FrameTransforms from links with `parent`, `child`, `position_m`, `quat_xyzw`."""
    recorder.write_foxglove(topic, "foxglove.FrameTransforms", {"transforms": [
        {"timestamp": stamp(t_ns), "parent_frame_id": link.parent,
         "child_frame_id": link.child, "translation": _vec3(link.position_m),
         "rotation": _quat(link.quat_xyzw)} for link in links]}, t_ns)


class _Belief:
    """A belief entity's primitive (see RunContext.log_beliefs for the dict it comes from)."""

    def __init__(self, kind: str, size_m, position_m, rgba) -> None:
        self.kind, self.size_m, self.position_m = kind, size_m, position_m
        self.quat_xyzw, self.rgba = (0.0, 0.0, 0.0, 1.0), rgba


def belief_entities(namespace: str, beliefs: Iterable[dict], t_ns: int,
                    colours: dict[str, tuple[int, int, int]] | None = None) -> list[dict]:
    """Entities from plain belief dicts: `id`, `position_m` (3,), optional `shape` (sphere |
    box | cylinder | marker; default sphere), `size_m` (default 0.03), `colour` (a palette
    name or rgba 0-1), `label` (text drawn above it)."""
    if colours is None:
        from devstages.palette import COLOURS as colours
    out = []
    for i, b in enumerate(beliefs):
        pos = np.asarray(b["position_m"], dtype=float).reshape(3)
        if not np.all(np.isfinite(pos)):
            continue
        size = float(b.get("size_m") or 0.03)
        if not np.isfinite(size) or size <= 0:
            size = 0.03
        colour = b.get("colour", (1.0, 1.0, 1.0))
        if isinstance(colour, str):
            rgb = colours.get(colour, (200, 200, 200))
            colour = (rgb[0] / 255, rgb[1] / 255, rgb[2] / 255)
        rgba = (*[float(c) for c in colour[:3]], BELIEF_ALPHA)
        kind = b.get("shape", "sphere")
        kind = kind if kind in _KIND_FIELD else "sphere"
        ident = str(b.get("id", i))
        label = str(b.get("label", ident))
        out.append(entity(f"{namespace}/{ident}", "world", t_ns,
                          [_Belief(kind, (size, size, size), pos, rgba)], frame_locked=False,
                          texts=[text(label, pos + [0, 0, size / 2 + 0.02], rgba[:3] + (1.0,))],
                          metadata={"namespace": namespace, "belief": "true"}))
    return out


class SceneLogger:
    """Writes the world's frame tree and 3-D scene (called from inside world.step)."""

    def __init__(self, recorder: Recorder, world) -> None:
        from devstages.sim import scene_snapshot  # plain data; pybullet stays behind the world

        self._recorder, self._world, self._snap = recorder, world, scene_snapshot

    def tf(self, t_ns: int) -> None:
        write_frame_tree(self._recorder, "/robot/tf", self._snap.frame_tree(self._world), t_ns)

    def scene(self, t_ns: int) -> None:
        snap, rec = self._snap, self._recorder
        robot, demo = [], []
        for frame, prims in snap.robot_shapes(self._world).items():
            target = demo if frame.startswith("demonstrator/") else robot
            target.append(entity(f"link/{frame}", frame, t_ns, prims))
        write_scene(rec, "/scene/robot", robot, t_ns)
        if demo:
            write_scene(rec, "/scene/demonstrator", demo, t_ns)
        write_scene(rec, "/scene/objects", [
            entity(f"object/{name}", name, t_ns, prims, metadata={"object": name})
            for name, prims in snap.object_shapes(self._world).items()], t_ns)
        table = snap.table_shapes(self._world)
        write_scene(rec, "/scene/table", [entity("table", snap.WORLD_FRAME, t_ns, table,
                                                 frame_locked=False)] if table else [], t_ns)


def rendered_intrinsics(world) -> dict:
    """Eye -> the intrinsics its images are rendered with, for the log's camera calibrations;
    empty for a world without cameras of the simulator's kind (test doubles)."""
    from devstages.sim import scene_snapshot  # plain data; pybullet stays behind the world

    try:
        return scene_snapshot.camera_intrinsics(world)
    except AttributeError:
        return {}
