"""A run's log draws the world for Foxglove: SceneUpdate entities for the robot, table and
objects on their TF frames, beliefs in their own namespaces, TF as the URDF's tree, eye images
as lossless PNG CompressedImage (RawImage on request), all accepted by the reference reader."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from devstages.cli import main
from devstages.record.images import decode_image
from devstages.record.reader import read_log
from fake_stages import WiggleStage, registered_stages

MCAPCHECK = Path(__file__).resolve().parents[3] / "shared" / "tools" / "mcapcheck" / "mcapcheck"
CONFIG = """
name: scene
seed: 3
robot: baltazar
scene:
  image: {width_px: 64, height_px: 48}
  objects:
    - {name: ball, shape: sphere, colour: red, size_m: 0.05, position_m: [0.3, -0.1, 0.0]}
    - {name: block, shape: box, colour: green, size_m: 0.04, position_m: [0.38, 0.05, 0.0]}
    - {name: parked, shape: box, colour: blue, size_m: 0.04, kinematic: true, on_table: false,
       position_m: [0.0, -2.0, -5.0]}
log: {image_hz: 5, state_hz: 10, tf_hz: 5, scene_hz: 2}
stages:
  - stage: believer
    params: {steps: 40}
"""


class BelieverStage(WiggleStage):
    """Wiggles, then logs what it 'believes' about the ball (a fixed guess, for the test)."""

    name = "believer"

    def run(self, ctx, attempt):
        metrics = super().run(ctx, attempt)
        ctx.log_beliefs("guess", [{"id": "ball", "position_m": [0.31, -0.1, 0.66],
                                   "colour": "red", "shape": "sphere", "size_m": 0.05,
                                   "label": "I think: red ball"},
                                  {"id": "lost", "position_m": [float("nan"), 0, 0]}])
        return metrics


@pytest.fixture(scope="module")
def scene_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("scene")
    (tmp / "c.yaml").write_text(CONFIG)
    with registered_stages({"believer": BelieverStage}):
        assert main(["run", str(tmp / "c.yaml"), "--out", str(tmp / "run"), "--quiet"]) == 0
        assert main(["run", str(tmp / "c.yaml"), "--out", str(tmp / "raw"), "--quiet",
                     "--set", "log.image_format=raw"]) == 0
    return tmp


def test_scene_entities_hang_on_tf_frames(scene_run):
    log = read_log(scene_run / "run" / "run.mcap")
    for topic in ("/scene/robot", "/scene/objects", "/scene/table", "/believer/beliefs/guess"):
        assert log.topics[topic] == "foxglove.SceneUpdate", topic
    frames = set()
    for tf in log.on("/robot/tf"):
        parents = {t["child_frame_id"]: t["parent_frame_id"] for t in tf.data["transforms"]}
        assert len(parents) == len(tf.data["transforms"])
        frames |= set(parents) | {"world"}
    assert parents["neck"] == "torso" and parents["torso"] == "world"
    assert sum(p == "world" for p in parents.values()) < len(parents) / 2  # a tree, not a fan
    robot = log.on("/scene/robot")[-1].data
    assert robot["deletions"][0]["type"] == 1  # a full snapshot: the topic's old ones go first
    ids = {e["id"] for e in robot["entities"]}
    assert {"link/torso", "link/upper_arm", "link/hand_marker"} <= ids
    assert all(e["frame_id"] in frames and e["frame_locked"] for e in robot["entities"])
    cubes = sum(len(e["cubes"]) for e in robot["entities"])
    assert cubes >= 5
    objects = {e["id"]: e for e in log.on("/scene/objects")[-1].data["entities"]}
    assert set(objects) == {"object/ball", "object/block"}  # the parked one is not shown
    ball = objects["object/ball"]
    assert ball["frame_id"] == "ball" and len(ball["spheres"]) == 1
    assert ball["spheres"][0]["size"]["x"] == pytest.approx(0.05)
    assert ball["spheres"][0]["color"]["r"] == pytest.approx(220 / 255)
    assert len(log.on("/scene/objects")) >= 2  # re-sent over time at scene_hz


def test_beliefs_in_their_namespace(scene_run):
    log = read_log(scene_run / "run" / "run.mcap")
    (message,) = log.on("/believer/beliefs/guess")
    (belief,) = message.data["entities"]  # the non-finite one is left out
    assert belief["id"] == "guess/ball" and belief["frame_id"] == "world"
    assert not belief["frame_locked"]
    assert belief["spheres"][0]["pose"]["position"]["x"] == pytest.approx(0.31)
    assert belief["spheres"][0]["color"]["a"] < 1.0  # translucent beside the true object
    assert belief["texts"][0]["text"] == "I think: red ball"


def test_images_png_by_default_raw_on_request_same_pixels(scene_run):
    png = read_log(scene_run / "run" / "run.mcap")
    raw = read_log(scene_run / "raw" / "run.mcap")
    assert png.topics["/believer/eyes/left"] == "foxglove.CompressedImage"
    assert raw.topics["/believer/eyes/left"] == "foxglove.RawImage"
    a = [decode_image(m.data) for m in png.on("/believer/eyes/left")]
    b = [decode_image(m.data) for m in raw.on("/believer/eyes/left")]
    assert len(a) == len(b) >= 2 and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert png.on("/believer/eyes/left")[0].data["frame_id"] == "left_eye_optical"
    assert (scene_run / "run" / "run.mcap").stat().st_size < \
        (scene_run / "raw" / "run.mcap").stat().st_size


def test_every_message_keeps_its_topics_declared_schema(scene_run):
    from devstages.record.validate import validate_log

    for run in ("run", "raw"):
        check = validate_log(scene_run / run / "run.mcap")
        assert check.ok, check.problems
        assert set(check.channels.values()) == {1}  # one channel a topic
        assert check.messages["/believer/step"] == 40 and check.messages["/robot/tf"] > 0


def test_bad_image_format_is_one_line_exit_2(scene_run, capsys):
    code = main(["validate", str(scene_run / "c.yaml"), "--set", "log.image_format=jpeg"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "log.image_format" in err[0]


@pytest.mark.skipif(not MCAPCHECK.exists() or shutil.which("npm") is None,
                    reason="the shared mcapcheck tool (node + npm) is not available")
def test_reference_reader_accepts_scene_and_images(scene_run):
    done = subprocess.run([str(MCAPCHECK), str(scene_run / "run" / "run.mcap"), "--all"],
                          capture_output=True, text=True, timeout=300, env={**os.environ})
    if done.returncode == 2 and "npm ci failed" in done.stderr:
        pytest.skip("mcapcheck could not install its npm packages here")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "RESULT: OK" in done.stdout
    for topic in ("/scene/robot", "/scene/objects", "/believer/beliefs/guess",
                  "/believer/eyes/left"):
        line = next(l for l in done.stdout.splitlines() if f"topic={topic} " in l)
        assert "check=foxglove" in line and "validated=0" not in line, line


def test_layout_names_topics_the_log_has(scene_run):
    """The run folder's foxglove_layout.json shows the topics its log has, the eyes as cameras
    (their calibrations) among them."""
    from devstages.record.layout import LAYOUT_FILE

    layout = json.loads((scene_run / "run" / LAYOUT_FILE).read_text())
    log = read_log(scene_run / "run" / "run.mcap")
    panels = layout["configById"]
    named = {p["imageMode"]["imageTopic"] for p in panels.values() if "imageMode" in p}
    named |= {p["imageMode"]["calibrationTopic"] for p in panels.values() if "imageMode" in p}
    named |= {path["value"].split(".")[0] for p in panels.values() for path in p.get("paths", [])}
    named |= {panels["RosOut!run_log"]["topicToRender"]}
    named |= set(panels["3D!scene"]["topics"])
    assert named and named <= set(log.topics), named - set(log.topics)
    assert {"/believer/beliefs/guess", "/believer/eyes/left/calibration",
            "/believer/eyes/right/calibration"} <= set(panels["3D!scene"]["topics"])
    metrics = log.on("/believer/metrics")[0].data
    assert all(path["value"].split(".")[1] in metrics
               for path in panels["Plot!believer_gate"]["paths"])


def test_eyes_are_logged_as_cameras_in_their_image_frames(scene_run):
    log = read_log(scene_run / "run" / "run.mcap")
    frames = {t["child_frame_id"] for tf in log.on("/robot/tf") for t in tf.data["transforms"]}
    for eye in ("left", "right"):
        topic = f"/believer/eyes/{eye}/calibration"
        assert log.topics[topic] == "foxglove.CameraCalibration"
        calibrations = log.on(topic)
        images = log.on(f"/believer/eyes/{eye}")
        assert len(calibrations) == len(images) >= 2  # one with every image
        calib, image = calibrations[0].data, decode_image(images[0].data)
        assert calib["frame_id"] == images[0].data["frame_id"] == f"{eye}_eye_optical"
        assert calib["frame_id"] in frames
        assert (calib["height"], calib["width"]) == image.shape[:2] == (48, 64)
        fx, cx, fy, cy = calib["K"][0], calib["K"][2], calib["K"][4], calib["K"][5]
        assert fx == fy > 0 and (cx, cy) == (32.0, 24.0)
        assert calib["P"][:3] == [fx, 0.0, cx] and len(calib["R"]) == 9


def test_shipped_layout_is_the_generated_one_for_the_pathway():
    """layouts/devstages.json is what the generator makes of configs/pathway.yaml (regenerate:
    python -m devstages.record.layout configs/pathway.yaml > layouts/devstages.json)."""
    from devstages.config.loader import load_config
    from devstages.record.layout import layout_text

    root = Path(__file__).resolve().parents[2]
    shipped = (root / "layouts" / "devstages.json").read_text()
    assert shipped == layout_text(load_config(root / "configs" / "pathway.yaml")), \
        "layouts/devstages.json is stale: regenerate it"
    panels = json.loads(shipped)["configById"]
    assert {t["title"] for t in panels["Tab!stages"]["tabs"]} >= {"vergence", "imitate_task"}
    assert "/imitate_task/beliefs/servo_target" in panels["3D!scene"]["topics"]
