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


def _broken_robot(tmp_path, file: str, old: str, new: str) -> Path:
    """A copy of baltazar with `old` replaced by `new` in `file` (several pairs: '|' apart)."""
    robot = tmp_path / "my_robot"
    shutil.copytree(BALTAZAR, robot)
    text = (robot / file).read_text()
    for before, after in zip(old.split("|"), new.split("|")):
        assert before in text, before
        text = text.replace(before, after, 1)
    (robot / file).write_text(text)
    return robot


EYES_GROUP = ("  eyes:\n    joints: [eye_tilt, left_eye_pan, right_eye_pan]\n"
              "    max_velocity_rad_s: 6.0\n    max_force: 2.0\n")


# what a run relies on (robot.yaml's shape, the URDF's links, numbers and meshes, the groups a
# stage uses): each refused by validate and by run before anything is written
@pytest.mark.parametrize("file, old, new, key, message", [
    ("robot.yaml", EYES_GROUP + "|  eyes: [0.0, -0.08, 0.08]\n", "|", "robot.yaml: groups.eyes",
     "is missing (groups of this robot: arm, hand, head); stage 'vergence'"),
    ("robot.yaml", "left: {link: left_eye_optical, width_px: 128",
     "left: {link: left_eye_optical, width_px: 0", "robot.yaml: cameras.left.width_px",
     "expected an int from 1 to 1024, got 0"),
    ("robot.yaml", "height_px: 96, fov_y_deg: 55.0}", "height_px: 96, fov_y_deg: .nan}",
     "robot.yaml: cameras.left.fov_y_deg", "expected a number above 0"),
    ("robot.yaml", "max_velocity_rad_s: 2.0", "max_velocity_rad_s: -2.0",
     "robot.yaml: groups.head.max_velocity_rad_s", "expected a positive number"),
    ("robot.yaml", "head: [-0.1, 0.75]", "head: [-0.1, abc]", "robot.yaml: home.head",
     "expected a number (or one per joint), got 'abc'"),
    ("robot.yaml", "joints: [neck_pan, neck_tilt]", "joints: [neck_pan, hand_marker_joint]",
     "robot.yaml: groups.head.joints", "fixed joints cannot be driven: hand_marker_joint"),
    ("robot.yaml", "joints: [neck_pan, neck_tilt]", "joints: [neck_pan, neck_pan]",
     "robot.yaml: groups.head.joints", "listed twice: neck_pan"),
    ("robot.urdf", '<child link="hand_marker"/>', '<child link="hand_mark"/>',
     "robot.urdf: joint[hand_marker_joint].child",
     "link 'hand_mark' is not a <link> of the URDF"),
    ("robot.urdf", '<parent link="torso"/>', '<parent link="torsoo"/>',
     "robot.urdf: joint[neck_pan].parent", "link 'torsoo' is not a <link> of the URDF"),
    ("robot.urdf", '<sphere radius="0.016"/>', '<mesh filename="meshes/eye.stl"/>',
     "robot.urdf: link[left_eye].visual[0].geometry.mesh.filename",
     "no such mesh file: meshes/eye.stl"),
    ("robot.urdf", '<origin xyz="0 0 0" rpy="0 0 0"/>', '<origin xyz="0 zero 0" rpy="0 0 0"/>',
     ".origin.xyz", "expected 3 finite numbers, got '0 zero 0'"),
    ("robot.urdf", 'rpy="0 0 0"', 'rpy="0 0 nan"', ".rpy", "expected 3 finite numbers"),
    ("robot.urdf", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', ".axis.xyz",
     "the axis is zero"),
])
def test_validate_and_run_refuse_what_would_crash_the_run(tmp_path, capsys, file, old, new,
                                                          key, message):
    robot = _broken_robot(tmp_path, file, old, new)
    config = tmp_path / "c.yaml"
    config.write_text(CONFIG.format(robot=robot))
    for argv in (["validate", str(config)], ["run", str(config), "--out",
                                               str(tmp_path / "out"), "--quiet"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"devstages: {robot}/"), err
        assert key in err and message in err, err
        assert err.count("\n") == 1
    assert not (tmp_path / "out").exists()  # nothing was written


def test_a_stage_names_what_it_needs_of_the_robot():
    """Every built-in stage declares the robot names it uses, from the names docs/robots.md
    lists, so a robot without them is refused before it runs."""
    from devstages.stages.registry import STAGES, stage_class

    known = {"groups": {"head", "eyes", "arm", "hand"}, "cameras": {"left", "right"},
             "tips": {"left_eye", "right_eye", "hand", "hand_marker"},
             "touch": {"palm", "fingers", "thumb"}}
    for name in STAGES:
        needs = stage_class(name).robot_needs
        assert needs, name
        for section, names in needs.items():
            assert set(names) <= known[section], (name, section)


def test_the_shipped_robots_pass_every_check():
    from devstages.config.robot_check import check_robot_folder

    for robot in sorted((BALTAZAR.parent).glob("*/robot.yaml")):
        check_robot_folder(robot.parent)


@pytest.mark.parametrize("needs", [{"groups": "eyes"}, {"joints": ("eyes",)}, ["eyes"],
                                   {"tips": ("hand", 3)}])
def test_a_malformed_robot_needs_breaks_the_stage_contract(needs):
    from devstages.core.contract import stage_contract_problems
    from devstages.stages.registry import stage_class

    base = stage_class("vergence")
    broken = type("Broken", (base,), {"robot_needs": needs})
    assert any("'robot_needs' must map groups, tips, cameras, touch" in p
               for p in stage_contract_problems(broken))
    assert stage_contract_problems(base) == []
