"""What reach logs: one message per trial (where it saw the object and how far the hand ended
from it, when it saw it), beside the grasping code's signals."""

from __future__ import annotations

from devstages.grasping.topics import TOPICS as GRASP_TOPICS

TOPICS = {
    **GRASP_TOPICS,
    "trial": {"trial": "integer", "object?": "string", "found": "boolean", "mapped": "boolean",
              "head_coords?": ["number"], "stereo_m?": ["number"], "target_m?": ["number"],
              "error_cm?": "number"},
}
