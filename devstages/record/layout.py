"""A Foxglove layout for a curriculum's logs: the 3-D scene (robot, table, objects, the eyes as
cameras, the robot's beliefs) beside one tab per stage with its two eyes and its gate metrics,
and /run/log. Every run writes its own, from the topics its log has, as foxglove_layout.json
beside run.mcap; layouts/devstages.json is the one the topics of configs/pathway.yaml's stages
give (the topics a stage is expected to log: its eyes when it needs a world, its beliefs from
BELIEF_NAMESPACES):

    python -m devstages.record.layout configs/pathway.yaml > layouts/devstages.json

The format is Foxglove's exported layout JSON (configById + a mosaic `layout` tree), importable
with Layouts -> Import from file.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Iterable

SCENE_TOPICS = ("/scene/robot", "/scene/demonstrator", "/scene/table", "/scene/objects")
# the namespaces stages draw their beliefs in (RunContext.log_beliefs), by registered stage name
BELIEF_NAMESPACES = {"near_space_map": ("near_space_map",),
                     "visual_grasp": ("servo_target",),
                     "imitate_task": ("servo_target",),
                     "imitate_reach": ("predicted_goal_nearest", "predicted_goal_direction",
                                       "predicted_goal_lookahead")}
EYES = ("left", "right")
LAYOUT_FILE = "foxglove_layout.json"  # in every run folder, beside run.mcap


def _id(kind: str, *parts: str) -> str:
    return kind + "!" + "_".join(re.sub(r"[^A-Za-z0-9]+", "_", p) for p in parts)


def _split(first, second, direction: str, percent: float) -> dict:
    return {"first": first, "second": second, "direction": direction,
            "splitPercentage": percent}


def expected_topics(cfg) -> list[str]:
    """The topics a run of `cfg` is expected to log that a layout shows, without running it."""
    from devstages.stages.registry import stage_class

    topics = ["/robot/tf", "/run/log", *SCENE_TOPICS]
    for entry in cfg.stages:
        if getattr(stage_class(entry.stage, cfg.stage_table), "needs_world", True):
            for eye in EYES:
                topics += [f"/{entry.label}/eyes/{eye}", f"/{entry.label}/eyes/{eye}/calibration"]
        topics += [f"/{entry.label}/beliefs/{ns}" for ns in BELIEF_NAMESPACES.get(entry.stage, ())]
        topics.append(f"/{entry.label}/metrics")
    return topics


def foxglove_layout(cfg, topics: Iterable[str] | None = None) -> dict:
    """The layout dict for a loaded RunConfig and the topics its log has (by default the ones
    expected_topics foresees)."""
    topics = list(expected_topics(cfg) if topics is None else topics)
    present = set(topics)
    panels: dict[str, dict] = {}
    tabs = [_stage_tab(entry, present, panels) for entry in cfg.stages]
    belief_topics = [t for entry in cfg.stages for t in topics
                     if t.startswith(f"/{entry.label}/beliefs/")]
    cameras = [t for t in topics if t.endswith("/calibration") and "/eyes/" in t]
    scene = [t for t in ("/robot/tf", *SCENE_TOPICS) if t in present]
    panels["Tab!stages"] = {"activeTabIdx": 0, "tabs": tabs}
    panels["3D!scene"] = _scene_panel((*scene, *belief_topics, *cameras))
    panels["RosOut!run_log"] = {"foxglovePanelTitle": "/run/log", "topicToRender": "/run/log",
                                "searchTerms": [], "minLogLevel": 1}
    return {
        "configById": panels, "globalVariables": {}, "userNodes": {},
        "playbackConfig": {"speed": 1},
        "layout": _split("3D!scene", _split("Tab!stages", "RosOut!run_log", "column", 72),
                         "row", 50),
    }


def _stage_tab(entry, present: set[str], panels: dict[str, dict]) -> dict:
    """A stage's tab: its two eyes (as cameras where the log has their calibration) over a plot
    of its gate metrics per attempt; the panels go into `panels`."""
    label = entry.label
    plot_id = _id("Plot", label, "gate")
    panels[plot_id] = {
        "foxglovePanelTitle": f"{label}: gate metrics per attempt",
        "paths": [{"value": f"/{label}/metrics.{metric}", "enabled": True,
                   "timestampMethod": "receiveTime", "label": metric}
                  for metric in entry.gate],
        "showXAxisLabels": True, "showYAxisLabels": True, "showLegend": True,
        "legendDisplay": "floating", "showPlotValuesInLegend": True, "isSynced": True,
        "xAxisVal": "timestamp", "sidebarDimension": 240}
    tab_layout = plot_id
    eye_ids = []
    for eye in EYES:
        image_topic = f"/{label}/eyes/{eye}"
        if image_topic not in present:
            continue
        image_id = _id("Image", label, eye)
        mode = {"imageTopic": image_topic}
        if f"{image_topic}/calibration" in present:
            mode["calibrationTopic"] = f"{image_topic}/calibration"
        panels[image_id] = {"foxglovePanelTitle": f"{label}: {eye} eye", "imageMode": mode}
        eye_ids.append(image_id)
    if eye_ids:
        eyes = eye_ids[0] if len(eye_ids) == 1 else _split(eye_ids[0], eye_ids[1], "row", 50)
        tab_layout = _split(eyes, plot_id, "column", 55)
    return {"title": label, "layout": tab_layout}


def _scene_panel(topics) -> dict:
    """The 3-D panel: the truth, the robot's beliefs and its eyes as cameras."""
    return {
        "foxglovePanelTitle": "scene: truth (solid) and the robot's beliefs (translucent)",
        "cameraState": {"distance": 1.6, "perspective": True, "phi": 55, "thetaOffset": 200,
                        "target": [0, 0, 0], "targetOffset": [0.35, 0.0, 0.65],
                        "targetOrientation": [0, 0, 0, 1], "fovy": 45, "near": 0.01,
                        "far": 50},
        "followMode": "follow-none", "followTf": "world",
        "scene": {"transforms": {"showLabel": False, "axisScale": 0.3}},
        "transforms": {},
        "topics": {topic: {"visible": True} for topic in topics},
        "layers": {"grid": {"visible": True, "frameLocked": True, "label": "Grid",
                            "instanceId": "grid", "layerId": "foxglove.Grid", "size": 2,
                            "divisions": 20, "lineWidth": 1, "color": "#248eff40",
                            "position": [0, 0, 0], "rotation": [0, 0, 0]}}}


def layout_text(cfg, topics: Iterable[str] | None = None) -> str:
    return json.dumps(foxglove_layout(cfg, topics), indent=2) + "\n"


if __name__ == "__main__":
    from devstages.config.loader import load_config

    sys.stdout.write(layout_text(load_config(Path(sys.argv[1]))))
