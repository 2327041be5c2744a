"""Each class of bad input gives one line naming the file and key path (and exit code 2)."""

import pytest

from devstages.cli import main
from devstages.config.errors import InputError
from devstages.config.loader import load_config

GOOD = """
name: t
seed: 1
robot: hoap2_arm
scene: {table: false, objects: []}
stages:
  - stage: learner
    params: {rate: 0.3}
    max_attempts: 2
  - stage: consumer
    gate: {seen: {min: 0.1}}
"""


def error_of(path, fake_registry, overrides=()):
    with pytest.raises(InputError) as info:
        load_config(path, overrides)
    return info.value.line()


def test_good_config_loads_with_defaults_filled(write_config, fake_registry):
    cfg = load_config(write_config(GOOD))
    assert [s.label for s in cfg.stages] == ["learner", "consumer"]
    assert cfg.stages[0].params.rate == 0.3 and cfg.stages[0].params.noise == 0.0
    assert cfg.stages[0].gate["score"].min == 0.5  # the stage's default gate
    assert cfg.log.image_hz == 2.0
    plain = cfg.plain()
    assert plain["stages"][0]["params"] == {"rate": 0.3, "noise": 0.0, "label_list": ["a"]}


@pytest.mark.parametrize("text, expected", [
    ("name: t\nstages: [\n  - stage: learner\n", "YAML syntax error"),
    (GOOD + "seeds: 3\n", "seeds: unknown key; did you mean 'seed'?"),
    (GOOD.replace("stage: consumer", "stage: consumr"),
     "stages[1].stage: unknown stage 'consumr'; did you mean 'consumer'?"),
    (GOOD.replace("rate: 0.3", "rat: 0.3"),
     "stages[0].params.rat: unknown key; did you mean 'rate'?"),
    (GOOD.replace("rate: 0.3", "rate: fast"),
     "stages[0].params.rate: expected number, got string 'fast'"),
    (GOOD.replace("rate: 0.3", "rate: -1"), "stages[0].params.rate: -1 is below the minimum 0"),
    (GOOD.replace("seen: {min: 0.1}", "sen: {min: 0.1}"),
     "stages[1].gate.sen: stage 'consumer' produces no metric 'sen'; did you mean 'seen'?"),
    (GOOD.replace("seen: {min: 0.1}", "seen: {minimum: 0.1}"),
     "stages[1].gate.seen.minimum: unknown key; did you mean 'min'?"),
    (GOOD.replace("max_attempts: 2", "max_attempts: 0"),
     "stages[0].max_attempts: expected an int from 1 to 100, got 0"),
    (GOOD.replace("robot: hoap2_arm", "robot: hoap3_arm"),
     "robot: no robot folder with a robot.yaml for 'hoap3_arm'; did you mean 'hoap2_arm'?"),
    (GOOD.replace("seed: 1", "seed: one"), "seed: expected an int from 0 to 4294967295"),
    (GOOD.replace("scene: {table: false", "scene: {table: 3"),
     "scene.table: expected bool (true/false), got int 3"),
    (GOOD.replace("seed: 1", "seed: 1\nseed: 2"), "duplicate key 'seed'"),
    (GOOD.replace("  - stage: consumer", "  - stage: learner\n  - stage: consumer"),
     "stages[1].name: label 'learner' is used twice"),
    (GOOD.replace("  - stage: consumer", "  - stage: consumer\n    name: '..'"),
     "stages[1].name: expected a label: 1 to 64 letters"),
    ("name: t\nrobot: hoap2_arm\nstages:\n  - stage: consumer\n",
     "stages[0].stage: stage 'consumer' requires product 'counter_product', which no earlier "
     "stage (or --resume folder) provides"),
    ("- just\n- a list\n", "the top level must be a mapping"),
    ("extends: nowhere.yaml\n", "extends: no such file"),
    ("extends: " + "a" * 300 + ".yaml\n", "extends: no such file"),  # a name the OS refuses
    (GOOD.replace("robot: hoap2_arm", "robot: " + "r" * 300),
     "robot: no robot folder with a robot.yaml for 'rrrr"),
    (GOOD.replace("seed: 1", "seed: 1\x00"), "YAML syntax error: unacceptable character #x0000"),
    (GOOD.replace("gate: {seen: {min: 0.1}}", "gate: {}"),
     "stages[1].gate: stage 'consumer' needs a gate: at least one metric with min or max"),
    ("a: &x [*x]\n", "YAML is nested too deeply"),
    (GOOD.replace("objects: []", "objects: [{name: b, position_m: [0.1, 0.2, 0.3, 0.4]}]"),
     "scene.objects[0].position_m: needs (x, y) or (x, y, z), got 4 values"),
    (GOOD.replace("objects: []", "objects: [{name: b}, {name: b}]"),
     "scene.objects[1].name: object name 'b' is used twice"),
])
def test_each_bad_input_names_file_and_key(write_config, fake_registry, text, expected):
    path = write_config(text)
    line = error_of(path, fake_registry)
    assert line.startswith(str(path) + ": ")
    assert expected in line
    assert "\n" not in line


def test_missing_file_is_one_line(tmp_path, fake_registry):
    line = error_of(tmp_path / "absent.yaml", fake_registry)
    assert line == f"{tmp_path / 'absent.yaml'}: no such file"


def test_extends_merges_stage_lists_by_label(write_config, fake_registry):
    write_config(GOOD, "base.yaml")
    child = write_config("extends: base.yaml\nname: child\nstages:\n"
                         "  - stage: learner\n    params: {noise: 0.5}\n")
    cfg = load_config(child)
    assert cfg.name == "child" and cfg.seed == 1
    assert [s.label for s in cfg.stages] == ["learner", "consumer"]
    assert cfg.stages[0].params.rate == 0.3 and cfg.stages[0].params.noise == 0.5
    assert cfg.stages[0].max_attempts == 2


def test_extends_drops_a_parents_gate_metric_given_null(write_config, fake_registry):
    write_config(GOOD.replace("gate: {seen: {min: 0.1}}", "gate: {seen: {min: 0.1}, "
                              "seen_twice: {max: 3}}"), "base.yaml")
    child = write_config("extends: base.yaml\nname: child\nstages:\n"
                         "  - stage: consumer\n    gate: {seen_twice: null}\n", "child.yaml")
    # the fake consumer names no metric seen_twice: the parent alone would be refused
    with pytest.raises(InputError, match="seen_twice"):
        load_config(write_config(GOOD.replace("{seen: {min: 0.1}}", "{seen_twice: {max: 3}}"),
                                 "alone.yaml"))
    assert list(load_config(child).stages[1].gate) == ["seen"]
    # null drops only a gate metric: anywhere else it is the value it says
    other = write_config("extends: base.yaml\nname: other\nstages:\n"
                         "  - stage: consumer\n    gate: {seen: null}\n", "other.yaml")
    with pytest.raises(InputError, match="gate"):
        load_config(other)


def test_extends_keeps_the_order_the_extending_file_lists(write_config, fake_registry):
    write_config("name: base\nseed: 1\nrobot: hoap2_arm\nscene: {table: false, objects: []}\n"
                 "stages:\n  - stage: sleeper\n    name: a\n  - stage: sleeper\n    name: b\n"
                 "  - stage: sleeper\n    name: c\n  - stage: sleeper\n    name: d\n",
                 "base.yaml")

    def labels(stages_text):
        child = write_config("extends: base.yaml\nstages:\n" + stages_text)
        return [s.label for s in load_config(child).stages]

    # a new stage listed between two of the parent's runs there (quick.yaml's `reaching`)
    assert labels("  - {name: a}\n  - {name: b}\n  - {stage: sleeper, name: x}\n  - {name: c}\n"
                  "  - {name: d}\n") == ["a", "b", "x", "c", "d"]
    # a parent's stage the child lists elsewhere goes where the child lists it; the parent's
    # stages it leaves out stay right after the parent's stage before them
    assert labels("  - {name: d}\n  - {stage: sleeper, name: x}\n  - {name: b}\n") == \
        ["a", "d", "x", "b", "c"]
    # listing only new stages, or one of the parent's, changes no order: new ones go last
    assert labels("  - {stage: sleeper, name: x}\n") == ["a", "b", "c", "d", "x"]
    assert labels("  - {name: c, params: {messages: 9}}\n") == ["a", "b", "c", "d"]


def test_extends_reordered_stage_keeps_its_values_and_error_sources(write_config,
                                                                      fake_registry):
    base = write_config("name: base\nseed: 1\nrobot: hoap2_arm\n"
                        "scene: {table: false, objects: []}\nstages:\n"
                        "  - stage: sleeper\n    name: a\n    params: {messages: many}\n"
                        "  - stage: sleeper\n    name: b\n", "base.yaml")
    child = write_config("extends: base.yaml\nstages:\n  - {name: b, params: {messages: 7}}\n"
                         "  - {name: a, params: {messages: 3, pause_s: fuzzy}}\n")
    # each value's error names the file it came from, at the place the stage runs now
    assert error_of(child, fake_registry).startswith(f"{child}: stages[1].params.pause_s:")
    fixed = write_config("extends: base.yaml\nstages:\n  - {name: b, params: {messages: 7}}\n"
                         "  - {name: a, params: {messages: 2}}\n", "fixed.yaml")
    cfg = load_config(fixed)
    assert [(s.label, s.params.messages) for s in cfg.stages] == [("b", 7), ("a", 2)]
    broken = write_config("extends: base.yaml\nstages:\n  - {name: b}\n  - {name: a}\n",
                          "broken.yaml")
    assert error_of(broken, fake_registry).startswith(f"{base}: stages[1].params.messages:")


def test_quick_runs_the_reaching_study_where_it_lists_it():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "configs"
    quick = [s.label for s in load_config(root / "quick.yaml").stages]
    assert quick[:5] == ["vergence", "arm_head_map", "near_space_map", "reaching", "reach"]
    pathway = [s.label for s in load_config(root / "pathway.yaml").stages]
    assert [label for label in quick if label != "reaching"] == pathway


def test_error_in_extended_file_names_that_file(write_config, fake_registry):
    base = write_config(GOOD.replace("rate: 0.3", "rate: high"), "base.yaml")
    child = write_config("extends: base.yaml\nname: child\n")
    line = error_of(child, fake_registry)
    assert line.startswith(f"{base}: stages[0].params.rate: expected number")


def test_set_overrides_by_label_and_index(write_config, fake_registry):
    path = write_config(GOOD)
    cfg = load_config(path, ["stages.learner.params.rate=0.9", "stages.1.max_attempts=4",
                             "seed=7"])
    assert cfg.stages[0].params.rate == 0.9 and cfg.stages[1].max_attempts == 4
    assert cfg.seed == 7


def test_set_errors_name_the_override(write_config, fake_registry):
    path = write_config(GOOD)
    assert "--set: stages.learnr: no such stage (by label or index); did you mean 'learner'?" \
        in error_of(path, fake_registry, ["stages.learnr.params.rate=1"])
    assert error_of(path, fake_registry, ["stages.learner.params.rate=x"]).startswith(
        "--set: stages[0].params.rate: expected number")
    assert "expected KEY.PATH=VALUE" in error_of(path, fake_registry, ["seed"])


def test_cli_bad_input_exit_2_one_line_no_traceback(write_config, fake_registry, capsys):
    path = write_config(GOOD.replace("rate: 0.3", "rate: [1, 2]"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{path}: stages[0].params.rate: expected number, got a list" in err
    assert main(["run", str(path), "--quiet"]) == 2
    assert main(["frobnicate"]) == 2


def test_validate_ok(write_config, fake_registry, capsys):
    assert main(["validate", str(write_config(GOOD))]) == 0
    assert "ok" in capsys.readouterr().out


def test_missing_robot_urdf_is_one_line(write_config, fake_registry, tmp_path):
    import shutil

    from devstages.config.loader import REPO_ROOT

    robot = tmp_path / "robots" / "broken_arm"
    shutil.copytree(REPO_ROOT / "robots" / "hoap2_arm", robot)
    (robot / "robot.urdf").unlink()
    line = error_of(write_config(GOOD.replace("robot: hoap2_arm", "robot: broken_arm")),
                    fake_registry)
    assert line == f"{robot.resolve() / 'robot.yaml'}: urdf: no such file: " \
                   f"{robot.resolve() / 'robot.urdf'}"
    (robot / "robot.yaml").write_text("groups: [\n")
    line = error_of(write_config(GOOD.replace("robot: hoap2_arm", "robot: broken_arm")),
                    fake_registry)
    assert line.startswith(f"{robot.resolve() / 'robot.yaml'}: line 2, column 1: YAML syntax")


def test_cross_field_checks_of_a_stage_are_bad_input(write_config):
    path = write_config("name: r\nrobot: hoap2_arm\nstages:\n  - stage: reaching_study\n"
                        "    params: {centre_set: middle}\n")
    with pytest.raises(InputError) as info:
        load_config(path)
    assert info.value.line() == f"{path}: stages[0].params.centre_set: no movement set named " \
                                "'middle' (sets: centre, boundary)"


def alias_bomb(levels: int = 8, repeats: int = 9) -> str:
    """A few hundred bytes whose aliases expand to repeats**levels values (the billion laughs)."""
    lines = ["a0: &a0 [" + ", ".join(["x"] * repeats) + "]"]
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * repeats) + "]")
    return "\n".join(lines) + "\nname: bomb\nstages: [*a%d]\n" % levels


def test_yaml_alias_bomb_is_one_line_exit_2(write_config, fake_registry, capsys):
    text = alias_bomb()
    assert len(text) < 600
    path = write_config(text)
    assert main(["validate", str(path)]) == 2  # it would walk 9**8 = 43 million values
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"devstages: {path}: line ") and "an alias bomb?" in err


def test_yaml_anchors_for_small_reuse_still_work(write_config, fake_registry):
    path = write_config(GOOD.replace("objects: []", "objects: [{<<: &ball {shape: sphere, "
                                     "size_m: 0.04}, name: b1}, {<<: *ball, name: b2}]")
                        .replace("max_attempts: 2", "max_attempts: 2\n    gate: {score: &low "
                                 "{min: 0.2}}")
                        .replace("gate: {seen: {min: 0.1}}", "gate: {seen: *low}"))
    cfg = load_config(path)
    assert [o.name for o in cfg.scene.objects] == ["b1", "b2"]
    assert cfg.scene.objects[1].size_m == 0.04 and cfg.scene.objects[1].shape == "sphere"
    assert cfg.stages[0].gate["score"].min == cfg.stages[1].gate["seen"].min == 0.2
    # --set on one alias's place leaves the other places alone
    cfg = load_config(path, ["stages.consumer.gate.seen.min=0.3"])
    assert cfg.stages[0].gate["score"].min == 0.2 and cfg.stages[1].gate["seen"].min == 0.3
