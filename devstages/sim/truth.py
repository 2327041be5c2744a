"""GROUND TRUTH: true positions and projections, for metrics and tests only.

A stage that uses `world.truth` to decide what to do is cheating; the name says so.
"""

from __future__ import annotations

import numpy as np

from devstages.perception import camera


class Truth:
    def __init__(self, world) -> None:
        self._world = world
        self._without_demonstrator: dict = {}  # eye -> (scene key, segmentation)
        self.wants_eye_segmentation = False  # set by the first occlusion query
        self._eye_segmentation: dict = {}  # eye -> (scene key, body ids of the last eye image)

    def stop_eye_segmentation(self) -> None:
        """Eye renders stop keeping body ids until an occlusion query asks again."""
        self.wants_eye_segmentation = False
        self._eye_segmentation.clear()

    def remember_eye_segmentation(self, eye: str, ids: np.ndarray) -> None:
        self._eye_segmentation[eye] = (self._scene_key(eye), ids)

    def _scene_key(self, eye: str) -> np.ndarray:
        """What a segmentation depends on: the eye's pose, every object's and the demonstrator's
        links' poses (an image of this state shows the same body ids)."""
        w, c = self._world, self._world._client
        parts = [self.eye_pose(eye).ravel()]
        parts += [np.array(c.getBasePositionAndOrientation(b)[0]) for b in w._objects.values()]
        if w.demonstrator is not None:
            parts += [np.asarray(p[0], float) for p in w.demonstrator.link_poses().values()]
        return np.concatenate(parts)

    def _segmentation_with_demonstrator(self, eye: str, intr) -> np.ndarray:
        remembered = self._eye_segmentation.get(eye)
        if remembered is not None:
            key = self._scene_key(eye)
            if remembered[0].shape == key.shape and np.max(np.abs(remembered[0] - key)) < 1e-9:
                return remembered[1]
        return _segmentation(self._world, eye, intr)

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

    def demonstrator_yaw_rad(self) -> float | None:
        """Which way the demonstrator faces (yaw about +z in the world frame; pi: across the
        table), None without one: the true viewpoint its relations are scored from."""
        d = self._world.demonstrator
        return None if d is None else d.facing_yaw_rad()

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

    def demonstrator_occlusion(self, eyes=None) -> dict[str, float]:
        """Fraction of each object's image the demonstrator's body covers, the larger over the
        eyes (0 without a demonstrator): two segmentation renders per eye, one with the
        demonstrator moved out of the way. Expensive: for scoring task points only."""
        w = self._world
        names = {body: name for name, body in w._objects.items()}
        out = {name: 0.0 for name in w._objects}
        demo = w.demonstrator
        if demo is None:
            return out
        self.wants_eye_segmentation = True
        c = w._client
        arm = _demonstrator_arm_points(demo)
        for eye in eyes or w.eyes:
            if not _may_cover(self.eye_pose(eye)[:3, 3], arm, w, names):
                continue  # no part of the arm is between this eye and any object: no renders
            intr = self.camera_intrinsics(eye) if hasattr(self, "camera_intrinsics") else \
                w.camera_intrinsics(eye)
            seg_with = self._segmentation_with_demonstrator(eye, intr)
            # the scene without the demonstrator changes only when an object or the eye moves
            key = np.concatenate([self.eye_pose(eye).ravel()] + [
                np.array(c.getBasePositionAndOrientation(b)[0]) for b in names])
            cached = self._without_demonstrator.get(eye)
            if cached is not None and cached[0].shape == key.shape and \
                    np.max(np.abs(cached[0] - key)) < 1e-6:
                seg_without = cached[1]
            else:
                pos, orn = c.getBasePositionAndOrientation(demo._body)
                c.resetBasePositionAndOrientation(demo._body, [pos[0], pos[1], pos[2] - 50.0],
                                                  orn)
                try:
                    seg_without = _segmentation(w, eye, intr)
                finally:
                    c.resetBasePositionAndOrientation(demo._body, pos, orn)
                self._without_demonstrator[eye] = (key, seg_without)
            for body, name in names.items():
                own = seg_without == body
                n = int(own.sum())
                if n:
                    covered = int((own & (seg_with == demo._body)).sum())
                    out[name] = max(out[name], covered / n)
        return out


def _segmentation(world, eye: str, intr) -> np.ndarray:
    """(H, W) body id per pixel (-1 background) seen from the eye's true pose."""
    from devstages.sim import rendering
    c = world._client
    proj = rendering.projection_matrix(intr, c)
    _, _, _, _, seg = c.getCameraImage(
        intr.width_px, intr.height_px, viewMatrix=rendering.view_matrix(world._true_eye_pose(eye)),
        projectionMatrix=proj, shadow=0, renderer=c.ER_TINY_RENDERER)
    return np.asarray(seg, dtype=np.int64).reshape(intr.height_px, intr.width_px)


_ARM_RADIUS_M = 0.07  # generous: forearm radius 3 cm, hand box 8 cm with fingers


def _demonstrator_arm_points(demo) -> np.ndarray:
    """Points every ~3 cm along shoulder-elbow-wrist-hand (and past the hand centre)."""
    poses = demo.link_poses()
    joints = [poses[f"demonstrator/{n}"][0] for n in
              ("demo_upper_arm", "demo_forearm", "demo_hand", "demo_hand_centre")]
    joints.append(joints[-1] + 0.6 * (joints[-1] - joints[-2]))
    points = []
    for a, b in zip(joints[:-1], joints[1:]):
        n = max(2, int(np.linalg.norm(b - a) / 0.03) + 1)
        points.extend(a + t * (b - a) for t in np.linspace(0.0, 1.0, n))
    return np.array(points)


def _may_cover(eye_m: np.ndarray, arm: np.ndarray, world, names: dict) -> bool:
    """Whether some arm point's bounding sphere is nearer than an object and overlaps it as
    seen from the eye (a cheap, conservative test before the exact segmentation renders)."""
    c = world._client
    to_arm = arm - eye_m
    arm_d = np.linalg.norm(to_arm, axis=1)
    arm_dir = to_arm / arm_d[:, None]
    arm_ang = np.arcsin(np.clip(_ARM_RADIUS_M / arm_d, 0.0, 1.0))
    for body, name in names.items():
        spec = world._object_specs[name]
        radius = 0.75 * max(spec.size_m, spec.height_m or spec.size_m)
        to_obj = np.array(c.getBasePositionAndOrientation(body)[0]) - eye_m
        d = float(np.linalg.norm(to_obj))
        ang = np.arccos(np.clip(arm_dir @ (to_obj / d), -1.0, 1.0))
        near = arm_d - _ARM_RADIUS_M < d + radius
        if np.any(near & (ang < arm_ang + np.arcsin(min(radius / d, 1.0)))):
            return True
    return False
