"""What each metric of stage `visual_grasp` means (`devstages stages` and the docs show it)."""

from __future__ import annotations


def _baseline_help(key: str, aim: str) -> dict[str, str]:
    return {
        f"{key}_success_rate": f"the same placements and restarts, open loop aimed {aim}, "
                               "reflex grasp",
        f"grasp_gain_over_{key}": f"grasp_success_rate - {key}_success_rate (paired)",
        f"{key}_first_attempt_success_rate": f"placements the first open-loop grasp aimed "
                                             f"{aim} lifted",
        f"{key}_attempts_mean": "grasps per placement of that baseline (cap grasp_attempts)",
        f"{key}_reach_error_cm": f"median palm-to-object distance (truth) after the first "
                                 f"open-loop reach aimed {aim}",
        f"{key}_reach_error_max_cm": "largest such miss",
    }


def metric_help() -> dict[str, str]:
    out = {
        "grasp_success_rate": "trials whose object rose >= success_rise_m and stayed up for "
                              "hold_s (truth) after at most grasp_attempts visually servoed "
                              "grasps",
        "grasp_first_attempt_success_rate": "trials lifted by the first visually servoed grasp "
                                            "(no restart)",
        "grasp_attempts_mean": "grasps per placement (restarts after a grasp the hand felt "
                               "fail; cap grasp_attempts)",
        "open_loop_reach_success_rate": "arm-head-map reaches within success_tolerance_m",
        "object_belief_error_cm": "median distance of the robot's self-calibrated 3-D point of "
                                  "the object (the servo's and the model baseline's target) "
                                  "from its centre",
        "servo_steps_median": "servo steps (exploratory probes included) to align at the "
                              "pre-grasp point, training trials",
        "servo_probes_mean": "exploratory probes per training trial (3 where no stored "
                             "Jacobian was near)",
        "servo_steps_explored_median": "servo steps of training trials that had to explore",
        "servo_steps_recalled_median": "servo steps of training trials that started from a "
                                       "stored Jacobian",
        "final_alignment_px": "median image error (largest coordinate) when aligned",
        "touch_to_close_steps": "median physics steps from first touch to both jaws squeezing",
        "aligned_rate": "trials that aligned within max_servo_steps",
        "found_rate": "objects the eyes found", "jacobians_stored": "image_jacobian size",
        "trials": "training placements", "images_rendered": "stereo pairs rendered",
        "physics_steps": "physics steps run (the held-out evaluation's included)",
        "heldout_physics_steps": "physics steps of the held-out evaluation (its cost)",
        "heldout_images_rendered": "stereo pairs rendered by the held-out evaluation",
        "learning_gain": "1 - (mean servo steps to align on the held-out placements, probes "
                         "excluded, with the memory frozen after the last checkpoint) / (the "
                         "same with no memory): > 0, the memory steers better than a fresh "
                         "exploration",
    }
    out.update(_baseline_help("open_loop", "through the arm-head map"))
    out.update(_baseline_help("model_open_loop", "at the self-calibrated stereo point through "
                                                 "the robot's own arm model"))
    for what, text in (("servo_steps", "mean servo steps to align (probes excluded; the cap "
                                       "if never aligned)"),
                       ("probes", "mean exploratory probes"),
                       ("final_alignment_px", "median image error when the alignment ended"),
                       ("first_attempt_success", "placements lifted by the one grasp")):
        out[f"heldout_{what}_after_N"] = (f"held-out placements, memory frozen after N training "
                                          f"grasps (N in learning_checkpoints): {text}")
    return out
