"""The named colours of scene objects, the robot's hand marker and the demonstrator's hand.

A leaf module (no devstages imports): the simulator paints with it, perception and the stages
look for these colours, the log draws beliefs in them; none of them needs another's code for it.
"""

from __future__ import annotations

# Named colours (RGB 0-255). Objects use OBJECT_COLOURS; the robot's hand marker is magenta and
# the demonstrator's hand is "skin", so neither is confused with an object.
COLOURS: dict[str, tuple[int, int, int]] = {
    "red": (220, 30, 30),
    "green": (30, 180, 50),
    "blue": (30, 70, 220),
    "yellow": (235, 215, 30),
    "orange": (245, 130, 20),
    "purple": (130, 40, 170),
    "cyan": (30, 200, 210),
    "white": (235, 235, 235),
    "magenta": (255, 0, 255),
    "skin": (225, 175, 140),
    "table": (140, 105, 75),
    "shirt": (51, 77, 115),
    "grey": (120, 120, 120),
}
OBJECT_COLOURS: tuple[str, ...] = ("red", "green", "blue", "yellow", "orange", "purple", "cyan",
                                   "white")
HAND_MARKER_COLOUR = "magenta"
DEMONSTRATOR_HAND_COLOUR = "skin"
DEMONSTRATOR_SHIRT_COLOUR = "shirt"  # its torso and long sleeves
