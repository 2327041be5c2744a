"""GROUND TRUTH: true positions and projections, for metrics and tests only.

A stage that uses `world.truth` to decide what to do is cheating; the name says so.
"""

from __future__ import annotations

import numpy as np

from devstages.perception import camera


class Truth:
    def __init__(self, world) -> None:
        self._world = world

    def object_position(self, name: str) -> np.ndarray:
        w = self._world
        body = w._objects[w.experimenter._check(name)]
        return np.array(w._client.getBasePositionAndOrientation(body)[0])

    def object_pose(self, name: str) -> np.ndarray:
        """4x4 world <- object."""
        from devstages.sim.rendering import pose_matrix
        w = self._world
        body = w._objects[w.experimenter._check(name)]
        pos, orn = w._client.getBasePositionAndOrientation(body)
        return pose_matrix(pos, orn, w._client)

    def link_position(self, name: str) -> np.ndarray:
        """World position of a robot tip (robot.yaml `tips`) or URDF link frame."""
        w = self._world
        link = w.robot.tips.get(name, name)
        return w._link_pose(link)[:3, 3].copy()

    def hand_position(self) -> np.ndarray:
        return self.link_position("hand")

    def hand_marker_position(self) -> np.ndarray:
        return self.link_position("hand_marker")

    def eye_pose(self, eye: str) -> np.ndarray:
        """True 4x4 world <- camera (OpenCV convention) of an eye."""
        return self._world._true_eye_pose(eye)

    def camera_intrinsics(self, eye: str):
        """The intrinsics images are rendered with (the robot's own may be erred)."""
        return self._world._intrinsics[eye]

    def chain(self, tip: str):
        """The simulated body's kinematic chain (`world.chain` is the robot's erred model)."""
        return self._world._true_chain(tip)

    def project(self, eye: str, point_m, inside_only: bool = True):
        """(u, v) px where a world point appears in the eye's image, with the TRUE eye pose
        and intrinsics.

        None if the point is behind the camera, or (inside_only) outside the image.
        """
        intr = self.camera_intrinsics(eye)
        uv, depth = camera.project(np.asarray(point_m, dtype=float), self.eye_pose(eye), intr)
        if depth[0] <= 0:
            return None
        if inside_only and not camera.in_image(uv[0], intr):
            return None
        return float(uv[0, 0]), float(uv[0, 1])

    def joint_state(self) -> dict[str, np.ndarray]:
        return self._world.joint_state()

    def demonstrator_hand_position(self) -> np.ndarray | None:
        d = self._world.demonstrator
        return None if d is None else d.hand_position()

    def touching(self, object_name: str) -> dict[str, float]:
        """Normal force (N) each robot link exerts on the object (for grasp metrics)."""
        w = self._world
        body = w._objects[w.experimenter._check(object_name)]
        names = {i: n for n, i in w._link_index.items()}
        out: dict[str, float] = {}
        for cp in w._client.getContactPoints(bodyA=w._body, bodyB=body):
            link = names.get(cp[3], str(cp[3]))
            out[link] = out.get(link, 0.0) + float(cp[9])
        return out
