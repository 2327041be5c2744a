"""What the reaching study logs: each movement's scores, the claims against D5.2, the figure 4
grid (one item per controller row: a list of lists has no schema viewers read) and the
switched-target trials."""

from __future__ import annotations

import dataclasses

from devstages.stages.reaching_study.experiment import MovementScore

_SCORES = {f"{f.name}?": "number" for f in dataclasses.fields(MovementScore)}

TOPICS = {
    "movement": {"set": "string", "controller": "string", "index": "integer", **_SCORES},
    "claim": {"id": "string", "holds": "boolean", "gated": "boolean", "value?": "number",
              "interval?": ["number"], "claim": "string", "seed_words": "string",
              "measure": "string"},
    "fig4": {"kappa": ["number"], "rows": [{"name": "string", "isj_geomean_m2_s5?": ["number"],
                                           "path_ratio_median?": ["number"]}],
             "movements": "integer"},
    "switch": {"velocity_jump?": ["number"], "final_error_mm?": ["number"]},
}
