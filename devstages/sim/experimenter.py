"""The experimenter: places and hides scene objects between trials (kinematic set-up)."""

from __future__ import annotations

import numpy as np

from devstages.sim.scene_config import ObjectConfig

HIDDEN_Z_M = -5.0  # below the floor plane, outside every camera's view


class Experimenter:
    def __init__(self, world) -> None:
        self._world = world

    def object_names(self) -> tuple[str, ...]:
        return tuple(self._world._objects)

    def object_spec(self, name: str) -> ObjectConfig:
        return self._world._object_specs[self._check(name)]

    def _check(self, name: str) -> str:
        if name not in self._world._objects:
            raise KeyError(f"no object {name!r}; objects: {sorted(self._world._objects)}")
        return name

    def place(self, name: str, position_m, yaw_rad: float = 0.0) -> None:
        """Put an object's centre at position_m (at rest). Kinematic objects stay there."""
        w = self._world
        body = w._objects[self._check(name)]
        pos = np.asarray(position_m, dtype=float).reshape(3)
        orn = w._client.getQuaternionFromEuler([0.0, 0.0, float(yaw_rad)])
        w._client.resetBasePositionAndOrientation(body, pos.tolist(), orn)
        w._client.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
        if name in w._hidden:
            spec = w._object_specs[name]
            w._client.changeDynamics(body, -1, mass=0.0 if spec.kinematic else spec.mass_kg)
            w._hidden.discard(name)

    def hide(self, name: str) -> None:
        """Take an object out of the scene (parked below the floor, physics off for it)."""
        w = self._world
        body = w._objects[self._check(name)]
        index = list(w._objects).index(name)
        w._client.resetBasePositionAndOrientation(body, [50.0 + index, 0.0, HIDDEN_Z_M],
                                                  [0, 0, 0, 1])
        w._client.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
        # a dynamic object under the floor would fall forever: pin it until placed again
        w._client.changeDynamics(body, -1, mass=0.0)
        w._hidden.add(name)

    def show(self, name: str, position_m) -> None:
        self.place(name, position_m)

    def table_top_z_m(self) -> float | None:
        t = self._world.table
        return None if t is None else t.top_z_m

    def self_clearance_m(self, group: str, q, within_m: float = 0.05) -> float:
        """The least distance between two of the robot's links that the simulation lets collide
        (every pair but a link and its parent), with `group` at posture `q`: negative when they
        interpenetrate, `within_m` when no pair is closer. A trial asks only for postures the
        body can take. The group is put back as it was (position and velocity); servo targets
        and the clock are untouched."""
        w = self._world
        c = w._client
        motor = w._group(group)
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != motor.target.shape:
            raise ValueError(f"group {group!r} has {motor.target.size} joints, got {q.size}")
        saved = c.getJointStates(w._body, motor.indices)
        for i, qi in zip(motor.indices, q):
            c.resetJointState(w._body, i, float(qi), 0.0)
        least = float(within_m)
        for a, b in self._colliding_pairs(group):
            for point in c.getClosestPoints(bodyA=w._body, bodyB=w._body, distance=within_m,
                                            linkIndexA=a, linkIndexB=b):
                least = min(least, float(point[8]))
        for i, state in zip(motor.indices, saved):
            c.resetJointState(w._body, i, state[0], state[1])
        return least

    def _colliding_pairs(self, group: str) -> list[tuple[int, int]]:
        """The link pairs the group's joints move relative to each other (a joint of the group
        lies between them: a finger and the palm under the wrist do not count) that the
        simulation lets collide: both with a collision shape, not a link and its parent
        (URDF_USE_SELF_COLLISION_EXCLUDE_PARENT)."""
        cache = self.__dict__.setdefault("_pairs", {})
        if group not in cache:
            w = self._world
            c = w._client
            parent = {i: c.getJointInfo(w._body, i)[16] for i in range(c.getNumJoints(w._body))}
            joints = set(w._group(group).indices)

            def moved_by(link: int) -> frozenset:
                """The group's joints between the base and `link` (a link's index is its
                joint's)."""
                out = set()
                while link >= 0:
                    out |= {link} & joints
                    link = parent[link]
                return frozenset(out)

            solid = [i for i in [-1, *parent] if c.getCollisionShapeData(w._body, i)]
            cache[group] = [(a, b) for n, a in enumerate(solid) for b in solid[n + 1:]
                            if moved_by(a) != moved_by(b) and parent.get(a) != b
                            and parent.get(b) != a]
        return cache[group]

    def resting_position_m(self, name: str, x_m: float, y_m: float) -> np.ndarray:
        """Centre position for the object resting on the table at (x, y)."""
        from devstages.sim.scene_builder import object_half_height_m
        spec = self.object_spec(name)
        top = self.table_top_z_m() or 0.0
        return np.array([x_m, y_m, top + object_half_height_m(spec) + 1e-4])

    # ---- appended for the near-space map trials (random colours from a pool of objects) ----
    def recolour(self, name: str, colour: str) -> None:
        """Paint an object a named palette colour (scene_config.COLOURS) for a trial; the scene
        config keeps its colour (`restore_colour` or world.reset puts it back)."""
        from devstages.sim.scene_builder import rgba
        w = self._world
        body = w._objects[self._check(name)]
        w._client.changeVisualShape(body, -1, rgbaColor=list(rgba(colour)))
        w._painted[name] = colour

    def painted_colour(self, name: str) -> str:
        """The colour the object shows now (its configured one unless recoloured)."""
        return self._world._painted.get(self._check(name), self.object_spec(name).colour)

    def restore_colour(self, name: str) -> None:
        """Back to the colour the scene config gives it."""
        self.recolour(name, self.object_spec(name).colour)
        self._world._painted.pop(name, None)
