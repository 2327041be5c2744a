"""A stage's `topics` table is the schema of what it logs: checked with the stage contract, and
a signal it does not declare cannot be logged."""

import pytest

from devstages.core.context import RunContext
from devstages.record.reader import read_log
from devstages.record.validate import validate_log
from devstages.record.writer import Recorder
from devstages.testing import contract_problems
from fake_stages import LearnerStage


class _Log:
    image_hz = 0.0
    scene_hz = 0.0


def _context(tmp_path, recorder):
    ctx = RunContext(world_opener=lambda: None, recorder=recorder, log_config=_Log(),
                     products={}, out_dir=tmp_path, progress=None, run_seed=0)
    ctx.begin("learn", "learner", 0, 1)
    ctx.set_topics(LearnerStage.topics)
    return ctx


def test_a_declared_signal_is_logged_on_its_one_channel_and_an_undeclared_one_is_refused(
        tmp_path):
    recorder = Recorder(tmp_path / "run.mcap", flush_s=3600)
    ctx = _context(tmp_path, recorder)
    for k in range(3):
        ctx.log("trial", {"k": k, "attempt": 1})
    with pytest.raises(KeyError, match="'oops'.*does not declare"):
        ctx.log("oops", {"k": 0})
    recorder.close()
    log = read_log(tmp_path / "run.mcap")
    assert log.topics == {"/learn/trial": "devstages.learner.trial"}
    check = validate_log(tmp_path / "run.mcap")
    assert check.ok and check.channels == {"/learn/trial": 1}


def test_a_message_its_declaration_does_not_describe_is_caught(tmp_path):
    recorder = Recorder(tmp_path / "run.mcap", flush_s=3600)
    ctx = _context(tmp_path, recorder)
    ctx.log("trial", {"k": 0, "attempt": 1})
    ctx.log("trial", {"k": 1, "attempt": 1, "score": 0.5})  # a field the table lacks
    ctx.log("trial", {"k": 2})  # attempt is not optional
    recorder.close()
    check = validate_log(tmp_path / "run.mcap")
    assert check.violations == {"/learn/trial": 2}, check.problems


def test_the_contract_checks_the_topics_table():
    class Bad(LearnerStage):
        topics = {"trial": {"k": "float"}, "/abs": {"k": "integer"},
                  "pairs": {"xy": [["number"]]}}

    problems = contract_problems(Bad)
    assert any("'trial'" in p and "not one of" in p for p in problems), problems
    assert any("'/abs'" in p for p in problems), problems
    assert any("'pairs'" in p and "list of lists" in p for p in problems), problems
    assert contract_problems(LearnerStage) == []
