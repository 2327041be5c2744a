"""report.html is the command's: `devstages run` writes it after the run, also when the run was
interrupted or crashed; the scheduler itself writes none (it does not import the report)."""

from devstages.cli import main
from devstages.core.stage import Stage, param
from dataclasses import dataclass

CONFIG = """
name: stopping
seed: 0
robot: hoap2_arm
scene: {table: false, objects: []}
stages:
  - stage: learner
    params: {rate: 0.6}
  - stage: stopper
    params: {how: %s}
"""


@dataclass(frozen=True)
class StopperParams:
    how: str = param("interrupt", choices=("interrupt", "crash"), help="how the run ends")


class StopperStage(Stage):
    """Ends the run inside a stage: Ctrl-C or a bug."""

    name = "stopper"
    Params = StopperParams
    needs_world = False
    default_gate = {"done": {"min": 1.0}}

    @classmethod
    def metric_names(cls, params):
        return ("done",)

    def run(self, ctx, attempt):
        if self.params.how == "interrupt":
            raise KeyboardInterrupt
        raise RuntimeError("stopper crashed on purpose")


def _run(tmp_path, monkeypatch, fake_registry, how):
    monkeypatch.setitem(fake_registry, "stopper", StopperStage)
    (tmp_path / "c.yaml").write_text(CONFIG % how)
    return main(["run", str(tmp_path / "c.yaml"), "--out", str(tmp_path / "run"), "--quiet"])


def test_an_interrupted_run_still_gets_its_report(tmp_path, monkeypatch, fake_registry):
    assert _run(tmp_path, monkeypatch, fake_registry, "interrupt") == 130
    page = (tmp_path / "run" / "report.html").read_text()
    assert "interrupted" in page and "stopper" in page


def test_a_crashed_run_still_gets_its_report(tmp_path, monkeypatch, fake_registry):
    assert _run(tmp_path, monkeypatch, fake_registry, "crash") == 3
    page = (tmp_path / "run" / "report.html").read_text()
    assert "error" in page and "stopper crashed on purpose" in page


def test_the_scheduler_writes_no_report(tmp_path, fake_registry):
    from devstages.config.loader import load_config
    from devstages.core.scheduler import Scheduler

    (tmp_path / "c.yaml").write_text(CONFIG.split("  - stage: stopper")[0])
    summary = Scheduler(load_config(tmp_path / "c.yaml"), tmp_path / "run").run()
    assert summary["status"] in ("passed", "failed")
    assert (tmp_path / "run" / "summary.json").is_file()
    assert not (tmp_path / "run" / "report.html").exists()
