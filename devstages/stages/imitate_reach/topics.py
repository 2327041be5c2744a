"""What imitate_reach logs: the tracks and each predictor's goal scores every control step, its
decisions, turns and reaches, and one message per round (the script, then its scores with one
item per predictor)."""

from __future__ import annotations

from devstages.perception.head_calibration import FixationCorrection
from devstages.topic_schema import named
from devstages.stages.imitate_reach.scoring import NO_DECISION_FRAC, PREDICTOR_NAMES

_PER_PREDICTOR = ("goal", "right", "frac", "decisions")

TOPICS = {
    "tracks": {"tracks": [{
        "name": "string", "seen": "boolean", "occluded": "boolean", "active": "boolean",
        "position_m?": ["number"], "velocity_m_s?": ["number"], "speed_m_s?": "number",
        "misses?": "integer", "left_centroid_px?": ["number"],
        "right_centroid_px?": ["number"]}]},
    "goal": {"predictors": [{"name": "string", "goal?": "string", "engaged": "boolean",
                             "scores": [{"name": "string", "score": "number"}]}]},
    "decision": {"predictor": "string", "goal": "string", "t_s": "number",
                 "acting": "boolean"},
    "turn": {"event": "string", "who": "string", "t_s": "number", "goal?": "string"},
    "reach": {"goal": "string", "target_m": ["number"], "model_hand_m": ["number"],
              "error_m": "number"},
    "reach_blocked": {"t_s": "number", "joint": "string", "command_rad": "number",
                      "reading_rad": "number", "lower_rad": ["number"],
                      "upper_rad": ["number"]},
    "fixation_correction": FixationCorrection.fields(),
    "round": {
        "round": "integer", "attempt": "integer",
        "layout": [{"name": "string", "position_m": ["number"]}],
        "goal": "string", "switch_to?": "string", "peak_speed_m_s": "number",
        "lateral_curvature": "number", "switch_at_frac": "number",
        "onset_s?": "number", "arrival_s?": "number", "partner_rest_s?": "number",
        # frac: when in the partner's movement the last decision came (absent: none came)
        "predictors": [{"name": "string", "goal?": "string", "right": "boolean",
                        "frac?": "number",
                        "decisions": [{"time_s": "number", "goal": "string"}]}],
        "switch": "boolean", "arm_lag_rad?": "number", "blocked": "integer",
        "vite_goals": ["string"], "followed": "boolean", "overlap_s?": "number",
        "palm_onset_s?": "number", "latency_s?": "number", "start_frac?": "number",
        "targets": "integer", "robot_start_s?": "number", "anticipated": "boolean",
        "reach_error_m?": "number", "success": "boolean", "target_error_m?": "number",
        "palm_to_own_target_m?": "number", "hand_track_error_m?": "number"},
}


def loggable_tracks(tracks: dict) -> dict:
    return {"tracks": named({name: tr.message() for name, tr in tracks.items()})}


def loggable_goals(estimates: dict) -> dict:
    return {"predictors": [{"name": name, "goal": e.goal, "engaged": e.engaged,
                            "scores": [{"name": k, "score": round(v, 4)}
                                       for k, v in e.scores.items()]}
                           for name, e in estimates.items()]}


def loggable_round(head: dict, scores: dict) -> dict:
    """A round as logged: the per-predictor scores (goal_<name>, ...) as one item per
    predictor, without the stand-in fraction of a predictor that never decided."""
    out = {**head, **{k: v for k, v in scores.items()
                      if not any(k == f"{f}_{n}" for f in _PER_PREDICTOR
                                 for n in PREDICTOR_NAMES)}}
    out["predictors"] = []
    for name in PREDICTOR_NAMES:
        item = {"name": name, **{f: scores.get(f"{f}_{name}") for f in _PER_PREDICTOR}}
        if item["goal"] is None or item["frac"] == NO_DECISION_FRAC:
            item.pop("frac")
        out["predictors"].append(item)
    return out
