"""What the robot learns of its own body in the reaching game: where its arm gets blocked.

The arm model knows the joint limits, not the body: a reach across to the robot's left side may
press the upper arm against its own torso, and the model, integrating its commands, believes the
hand arrived. Proprioception tells otherwise: the joints lag their command by far more than a
servo does (a free arm ends within a few hundredths of a radian of its command). The robot then
takes the most lagging joint's reading as a limit of its body on that side (a little short of
it, to clear the contact) and reaches again with an arm model bounded there; the learnt limits
stay for the rest of the game.
"""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class BlockedJoint:
    joint: int
    command_rad: float
    reading_rad: float

    @property
    def lag_rad(self) -> float:
        return abs(self.command_rad - self.reading_rad)


def blocked_joint(commanded_rad, read_rad, lag_rad: float) -> BlockedJoint | None:
    """The joint lagging its command most, when by more than `lag_rad` (None: the arm is free)."""
    commanded, read = np.asarray(commanded_rad, float), np.asarray(read_rad, float)
    lag = np.abs(commanded - read)
    j = int(np.argmax(lag))
    if lag[j] <= lag_rad:
        return None
    return BlockedJoint(j, float(commanded[j]), float(read[j]))


def bounded_at(chain, blocked: BlockedJoint, margin_rad: float):
    """The chain with the blocked joint's range ending `margin_rad` short of where it stopped,
    on the side it was pushed towards (never narrower than a tenth of a radian)."""
    lower, upper = np.array(chain.lower, float), np.array(chain.upper, float)
    j = blocked.joint
    if blocked.command_rad < blocked.reading_rad:
        lower[j] = min(max(lower[j], blocked.reading_rad + margin_rad), upper[j] - 0.1)
    else:
        upper[j] = max(min(upper[j], blocked.reading_rad - margin_rad), lower[j] + 0.1)
    return dataclasses.replace(chain, lower=lower, upper=upper)
