"""Wires the gaze controller to a World: render, find the blob, command eyes and neck, step.

Works on any object with the World API (duck-typed; no simulator import here). Every decision
uses rendered pixels and read joint angles only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from devstages.control.gaze import GazeCommand, GazeController, GazeGains, HeadModel, \
    fixation_error_px
from devstages.perception.blobs import Blob, find_blob
from devstages.perception.proprioception import FilteredJoints

NECK, EYES = "head", "eyes"


def head_model_from_world(world) -> HeadModel:
    """The head's kinematics from the world's URDF chains (torso -> each optical frame)."""
    neck_names = world.groups[NECK].joint_names
    eye_names = world.groups[EYES].joint_names
    chains = {eye: world.chain(f"{eye}_eye") for eye in ("left", "right")}
    position = {n: ("neck", i) for i, n in enumerate(neck_names)}
    position.update({n: ("eyes", i) for i, n in enumerate(eye_names)})
    picks = {eye: [position[j] for j in chain.joint_names] for eye, chain in chains.items()}

    def poses(q_neck, q_eyes):
        src = {"neck": np.asarray(q_neck, float), "eyes": np.asarray(q_eyes, float)}
        return tuple(chains[eye].pose(np.array([src[g][i] for g, i in picks[eye]]))
                     for eye in ("left", "right"))

    home = world.home() if hasattr(world, "home") else {
        NECK: world.read_joints(NECK), EYES: world.read_joints(EYES)}
    neck, eyes = world.groups[NECK], world.groups[EYES]
    return HeadModel(poses, world.camera_intrinsics("left"), world.camera_intrinsics("right"),
                     np.asarray(neck.lower_rad, float), np.asarray(neck.upper_rad, float),
                     np.asarray(eyes.lower_rad, float), np.asarray(eyes.upper_rad, float),
                     np.asarray(home[NECK], float), np.asarray(home[EYES], float),
                     neck_max_velocity_rad_s=np.asarray(neck.max_velocity_rad_s, float))


@dataclass
class GazeObservation:
    """One control step as seen by the robot (what a researcher scrubs through)."""

    images: dict[str, np.ndarray]
    blobs: dict[str, Blob | None]
    q_neck_rad: np.ndarray
    q_eyes_rad: np.ndarray
    command: GazeCommand

    def detected_error_px(self, head: HeadModel) -> float:
        """The fixation error the eyes can null (`gaze.fixation_error_px`); inf if not seen."""
        left, right = self.blobs.get("left"), self.blobs.get("right")
        if left is None or right is None:
            return float("inf")
        return fixation_error_px(left.centroid_px, right.centroid_px, head.intr_left,
                                 head.intr_right)

    # the fields of message(), for the topics that log it (devstages.topic_schema)
    MESSAGE_FIELDS = {"mode": "string", "neck_rad": ["number"], "eyes_rad": ["number"],
                      "left_centroid_px?": ["number"], "right_centroid_px?": ["number"],
                      "left_area_px": "number", "right_area_px": "number",
                      "target_estimate_m?": ["number"]}

    def message(self) -> dict:
        out = {"mode": self.command.mode, "neck_rad": self.q_neck_rad.tolist(),
               "eyes_rad": self.q_eyes_rad.tolist()}
        for eye, blob in self.blobs.items():
            out[f"{eye}_centroid_px"] = None if blob is None else blob.centroid_px.tolist()
            out[f"{eye}_area_px"] = 0 if blob is None else blob.area_px
        if self.command.target_m is not None:
            out["target_estimate_m"] = self.command.target_m.tolist()
        return out


@dataclass
class Fixator:
    """Runs gaze control steps against the world for a target of one colour."""

    world: object
    colour_rgb: tuple[int, int, int]
    control_period_s: float = 0.04
    gains: GazeGains = field(default_factory=GazeGains)
    min_area_px: int = 2

    def __post_init__(self) -> None:
        self.head = head_model_from_world(self.world)
        self.steps_per_control = max(1, int(round(self.control_period_s / self.world.dt_s)))
        self.controller = GazeController(self.head, self.steps_per_control * self.world.dt_s,
                                         self.gains)
        self.images_rendered = 0
        self.filtered_head = FilteredJoints(self.world, (NECK, EYES))

    def head_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """(neck, eyes) angles from a fresh encoder reading filtered with the commands sent
        (`JointEstimator`): encoder noise averages out while the head holds still."""
        return self.filtered_head.read()

    def look(self) -> tuple[dict, dict]:
        images = self.world.render_eyes()
        self.images_rendered += 1
        blobs = {eye: find_blob(img, self.colour_rgb, min_area_px=self.min_area_px)
                 for eye, img in images.items()}
        return images, blobs

    def step(self) -> GazeObservation:
        """Render, detect, command; then let the world run one control period."""
        q_neck, q_eyes = self.head_joints()
        images, blobs = self.look()
        cmd = self.controller.step(q_neck, q_eyes, *(
            None if blobs.get(e) is None else blobs[e].centroid_px for e in ("left", "right")))
        self.world.command_joints(NECK, cmd.q_neck_rad)
        self.world.command_joints(EYES, cmd.q_eyes_rad)
        self.world.step(self.steps_per_control)
        return GazeObservation(images, blobs, q_neck, q_eyes, cmd)

    def fixation_point(self):
        """Where the robot believes it fixates: the point nearest both fovea rays, from its own
        head model and the filtered head joints (the model's error is in it)."""
        return self.head.fixation(*self.head_joints())

    def reset(self) -> None:
        self.controller.reset()
