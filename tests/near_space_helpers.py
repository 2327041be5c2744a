"""A synthetic arm-head map for the near-space map tests (no babbling run needed): arm postures
on a small synergy around the home posture, each paired with the fixation coordinates of where
the hand marker really is (exact self-observation)."""

from pathlib import Path

import numpy as np

from devstages.learning.arm_head_map import ArmHeadMap, ArmSynergy, FixationFrame

ROBOT_DIR = Path(__file__).resolve().parents[1] / "robots" / "baltazar"
SYNERGY_JOINTS = ("shoulder_flexion", "shoulder_rotation", "elbow")


def synthetic_arm_head_map(samples: int = 150, seed: int = 0) -> ArmHeadMap:
    from devstages.sim.scene_config import SceneConfig
    from devstages.sim.world import World

    with World.open(SceneConfig(objects=()), ROBOT_DIR, seed=0) as world:
        arm = world.groups["arm"]
        names = tuple(arm.joint_names)
        centre = np.asarray(world.home()["arm"], float)
        matrix = np.zeros((len(names), 3))
        for k, joint in enumerate(SYNERGY_JOINTS):
            matrix[names.index(joint), k] = 0.25
        synergy = ArmSynergy(names, centre, matrix, np.asarray(arm.lower_rad, float),
                             np.asarray(arm.upper_rad, float))
        poses = world.eye_poses(world.home())
        origin = 0.5 * (poses["left"][:3, 3] + poses["right"][:3, 3])
        frame = FixationFrame(tuple(float(v) for v in origin),
                              float(np.linalg.norm(poses["left"][:3, 3] - poses["right"][:3, 3])))
        out = ArmHeadMap(synergy, frame)
        marker = world.chain("hand_marker")
        z = np.random.default_rng(seed).uniform(-1.0, 1.0, (samples, 3))
        q = synergy.posture(z)
        index = [names.index(j) for j in marker.joint_names]
        points = np.array([marker.position(qi[index]) for qi in q])
        out.add(frame.coords(points), q)
        palm = world.chain("hand")
        out.palm_points_m = np.array([palm.position(qi[[names.index(j) for j in palm.joint_names]])
                                      for qi in q])
    return out
