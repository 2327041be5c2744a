"""A robot folder from anywhere is checked by `validate` against its own URDF (docs/robots.md):
a misnamed joint or link, or a home posture outside the limits, is one line naming robot.yaml
and the key, exit 2, before a simulator opens (it used to crash the run when the world loaded)."""

import shutil
from pathlib import Path

import pytest

from devstages.cli import main

BALTAZAR = Path(__file__).resolve().parents[1] / "robots" / "baltazar"
CONFIG = "name: r\nrobot: {robot}\nscene:\n  objects:\n    - {{name: target, shape: sphere, " \
         "colour: orange, size_m: 0.03, kinematic: true, on_table: false, position_m: " \
         "[0.45, 0.0, 0.85]}}\nstages:\n  - stage: vergence\n"


@pytest.mark.parametrize("old, new, message", [
    ("joints: [neck_pan, neck_tilt]", "joints: [neck_pan, neck_tild]",
     "groups.head.joints: not joints of the URDF: neck_tild; did you mean 'neck_tilt'?"),
    ("hand_marker: hand_marker", "hand_marker: hand_mark",
     "tips.hand_marker: 'hand_mark' is not a link of the URDF; did you mean 'hand_marker'?"),
    ("left: {link: left_eye_optical,", "left: {link: left_eye_opticl,",
     "cameras.left: 'left_eye_opticl' is not a link of the URDF"),
    ("head: [-0.1, 0.75]", "head: [-0.1, 7.5]",
     "home.head: neck_tilt = 7.5 is outside its URDF limits"),
])
def test_validate_checks_robot_yaml_against_its_urdf(tmp_path, capsys, old, new, message):
    robot = tmp_path / "my_robot"
    shutil.copytree(BALTAZAR, robot)
    text = (robot / "robot.yaml").read_text()
    assert old in text
    (robot / "robot.yaml").write_text(text.replace(old, new))
    config = tmp_path / "c.yaml"
    config.write_text(CONFIG.format(robot=robot))
    assert main(["validate", str(config)]) == 2
    err = capsys.readouterr().err
    assert err == f"devstages: {robot / 'robot.yaml'}: {message}" + err[err.index(message)
                                                                       + len(message):]
    assert err.count("\n") == 1


def test_a_copied_robot_folder_validates(tmp_path, capsys):
    shutil.copytree(BALTAZAR, tmp_path / "my_robot")
    config = tmp_path / "c.yaml"
    config.write_text(CONFIG.format(robot=tmp_path / "my_robot"))
    assert main(["validate", str(config)]) == 0
