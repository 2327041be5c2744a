"""A stage's `topics` table is the schema of what it logs: checked with the stage contract; a
signal it does not declare is logged with an open schema, a warning, and flagged by the check."""

import pytest

from devstages.core.context import RunContext
from devstages.record.reader import read_log
from devstages.record.validate import validate_log
from devstages.record.writer import Recorder
from devstages.testing import check_stage, contract_problems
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


def test_a_declared_signal_is_logged_on_its_one_channel(tmp_path):
    recorder = Recorder(tmp_path / "run.mcap", flush_s=3600)
    ctx = _context(tmp_path, recorder)
    for k in range(3):
        ctx.log("trial", {"k": k, "attempt": 1})
    recorder.close()
    log = read_log(tmp_path / "run.mcap")
    assert log.topics == {"/learn/trial": "devstages.learner.trial"}
    check = validate_log(tmp_path / "run.mcap")
    assert check.ok and check.channels == {"/learn/trial": 1} and check.undeclared == []


def test_an_undeclared_signal_still_logs_with_an_open_schema_and_is_flagged(tmp_path):
    """A stage written before stages declared their topics keeps running: its signal gets one
    channel with an open schema, /run/log says so, and the log check names the topic."""
    recorder = Recorder(tmp_path / "run.mcap", flush_s=3600)
    ctx = _context(tmp_path, recorder)
    ctx.log("trial", {"k": 0, "attempt": 1})
    ctx.log("oops", {"k": 0, "anything": [1, 2]})
    ctx.log("oops", {"other": "shape"})
    recorder.close()
    check = validate_log(tmp_path / "run.mcap")
    assert check.ok, check.problems
    assert check.channels["/learn/oops"] == 1 and check.messages["/learn/oops"] == 2
    assert check.undeclared == ["/learn/oops"]
    log = read_log(tmp_path / "run.mcap")
    warnings = [m.data for m in log.on("/run/log") if "'oops'" in m.data["message"]]
    assert len(warnings) == 1 and warnings[0]["level"] == 3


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


class OldStage(LearnerStage):
    """A stage as written before stages declared their topics."""

    topics = {}


class PartialStage(LearnerStage):
    topics = {"other": {"k": "integer"}}


def test_check_stage_warns_a_stage_without_a_topics_table_and_fails_a_partial_one(tmp_path):
    """A stage from before topics were declared keeps passing its own check_stage tests (with a
    warning); a stage that has a table but logs a signal it lacks breaks the contract."""
    with pytest.warns(UserWarning, match="declares no `topics`"):
        check_stage(OldStage, tmp_path / "old", gate={"score": {"min": 0}})
    with pytest.raises(AssertionError, match="not declared in `topics`"):
        check_stage(PartialStage, tmp_path / "partial", gate={"score": {"min": 0}})
