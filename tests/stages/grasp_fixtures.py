"""A kinematic arm-head map for the reach / grasp stage tests (no babbling: seconds, not minutes).

Built from the robot's own chains exactly as babbling would fill it (marker fixated from the home
eye midpoint), over a synergy that covers the right half of the table top.
"""

from pathlib import Path

import numpy as np

from devstages.learning.arm_head_map import ArmHeadMap, ArmSynergy, FixationFrame
from devstages.sim.scene_config import SceneConfig
from devstages.sim.world import World

BALTAZAR = Path(__file__).resolve().parents[2] / "robots" / "baltazar"
# shoulder_flexion, shoulder_rotation, elbow ranges; abduction held; wrist keeps the palm pitch
SYNERGY = {"lower": (0.3, -0.9, 0.8), "upper": (1.3, 0.3, 1.9), "abduction": 0.3, "pitch": 1.9}


def kinematic_arm_head_map(samples: int = 400, seed: int = 0) -> ArmHeadMap:
    with World.open(SceneConfig(), BALTAZAR, seed=0) as world:
        arm = world.groups["arm"]
        names = arm.joint_names
        centre = np.zeros(len(names))
        matrix = np.zeros((len(names), 3))
        centre[names.index("shoulder_abduction")] = SYNERGY["abduction"]
        for k, joint in enumerate(("shoulder_flexion", "shoulder_rotation", "elbow")):
            i = names.index(joint)
            lo, hi = SYNERGY["lower"][k], SYNERGY["upper"][k]
            centre[i], matrix[i, k] = 0.5 * (lo + hi), 0.5 * (hi - lo)
        w = names.index("wrist_flexion")
        centre[w] = SYNERGY["pitch"] - centre[names.index("shoulder_flexion")] - centre[
            names.index("elbow")]
        matrix[w] = -(matrix[names.index("shoulder_flexion")] + matrix[names.index("elbow")])
        synergy = ArmSynergy(names, centre, matrix, np.asarray(arm.lower_rad),
                             np.asarray(arm.upper_rad))
        eyes = world.eye_poses()
        left, right = eyes["left"][:3, 3], eyes["right"][:3, 3]
        frame = FixationFrame(tuple(0.5 * (left + right)), float(np.linalg.norm(left - right)))
        out = ArmHeadMap(synergy, frame)
        marker = world.chain("hand_marker")
        z = np.random.default_rng(seed).uniform(-1, 1, (samples, 3))
        q = synergy.posture(z)
        out.add(frame.coords(np.array([marker.position(qi) for qi in q])), q)
    return out
