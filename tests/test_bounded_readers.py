"""Readers do not trust their input: a chunk that declares more than it can hold is corrupt (exit
2, one line, at once); stray files, metadata that is not JSON and events of another shape are
reported in one warning line and skipped; --resume loads only registered product types."""

import json
import struct
import sys
import time

from devstages.cli import main
from devstages.record.reader import LogReadError, read_log
from devstages.record.schemas import EVENT_SCHEMA
from devstages.record.writer import Recorder

CONFIG = """
name: bounded
robot: hoap2_arm
scene: {table: false, objects: []}
log: {state_hz: 0, tf_hz: 0, image_hz: 0}
stages:
  - stage: learner
    params: {rate: 0.6}
  - stage: consumer
"""
CHUNK_OPCODE = 0x06


def make_run(write_config, tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(write_config(CONFIG)), "--out", str(out), "--quiet"]) == 0
    return out


def declare_huge_chunk(path, size_bytes: int) -> None:
    """Rewrite the first chunk's declared uncompressed size (opcode, length, start and end
    times, then the size)."""
    data = bytearray(path.read_bytes())
    at = 8
    while data[at] != CHUNK_OPCODE:
        at += 9 + struct.unpack_from("<Q", data, at + 1)[0]
    struct.pack_into("<Q", data, at + 9 + 16, size_bytes)
    path.write_bytes(bytes(data))


def test_a_chunk_declaring_400_mib_is_corrupt_at_once(write_config, fake_registry, tmp_path,
                                                      capsys):
    out = make_run(write_config, tmp_path)
    log = out / "run.mcap"
    declare_huge_chunk(log, 400 * 2**20)
    assert log.stat().st_size < 200_000
    started = time.monotonic()
    capsys.readouterr()
    assert main(["replay", str(log)]) == 2
    assert time.monotonic() - started < 5.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "chunk 1 is corrupt: it declares 419430400 bytes" in err[0]
    assert str(log) in err[0] and "Traceback" not in err[0]
    # the report is still written from the summary, the log's problem noted in one line
    assert main(["report", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("devstages: warning: ") and "corrupt" in err[0]


def test_a_stray_log_in_the_run_folder_is_reported_and_skipped(write_config, fake_registry,
                                                               tmp_path, capsys):
    out = make_run(write_config, tmp_path)
    (out / "run-resume-x.mcap").write_bytes((out / "run.mcap").read_bytes())
    capsys.readouterr()
    assert main(["replay", str(out)]) == 0
    captured = capsys.readouterr()
    assert "run: PASSED" in captured.out
    [line] = captured.err.strip().splitlines()
    assert "run-resume-x.mcap: not a log of this run" in line and "skipped" in line
    assert main(["report", str(out)]) == 0
    [line] = capsys.readouterr().err.strip().splitlines()
    assert "run-resume-x.mcap: not a log of this run" in line


def odd_log(path):
    """A log whose metadata is not JSON, with an event of another shape, a message that is not
    JSON, and one good event."""
    rec = Recorder(path)
    rec.metadata("devstages.run", {"config_name": "odd", "seed": "3", "versions": "{not json"})
    rec.write("/run/events", {"event": "stage_start", "stage": "a", "stage_name": "learner"},
              0, schema_name="devstages.Event", schema=EVENT_SCHEMA)
    rec.write("/run/events", {"event": "gate", "stage": "a", "metrics": "oops"}, 1)
    rec.write("/run/events", {"event": "stage_start", "stage": ["a", "list"]}, 1)
    rec._writer.add_message(rec._channels["/run/events"], log_time=2, publish_time=2,
                            sequence=9, data=b"\xff not json")
    rec.write("/run/events", {"event": "run_end", "passed": False,
                              "detail_json": json.dumps({"status": "interrupted"})}, 3)
    rec.close()


def test_odd_metadata_and_events_are_reported_and_skipped(tmp_path, capsys):
    path = tmp_path / "odd.mcap"
    odd_log(path)
    assert main(["replay", str(path)]) == 0
    captured = capsys.readouterr()
    assert "config: odd  seed: 3" in captured.out and "run: INTERRUPTED" in captured.out
    err = captured.err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("devstages: warning: ") for line in err)
    assert "1 message(s) on /run/events are not JSON objects: skipped" in err[0]
    assert "metadata 'versions' is not a JSON object: skipped" in err[1]
    assert "2 event(s) on /run/events of another shape: skipped" in err[2]
    assert main(["replay", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "interrupted"


def test_the_report_skips_events_of_another_shape(write_config, fake_registry, tmp_path,
                                                  capsys):
    out = make_run(write_config, tmp_path)
    odd_log(out / "run-resume-1.mcap")
    capsys.readouterr()
    assert main(["report", str(out)]) == 0
    err = capsys.readouterr().err
    assert "2 event(s) on /run/events of another shape: skipped" in err
    assert "learner" in (out / "report.html").read_text()


def test_resume_imports_no_module_a_summary_names(write_config, fake_registry, tmp_path,
                                                  capsys):
    out = make_run(write_config, tmp_path)
    module = tmp_path / "planted_module.py"
    marker = tmp_path / "imported"
    module.write_text(f"open({str(marker)!r}, 'w').close()\nclass Product:\n"
                      "    @classmethod\n    def load(cls, path): return cls()\n")
    sys.path.insert(0, str(tmp_path))
    try:
        summary = json.loads((out / "summary.json").read_text())
        summary["stages"][0]["product_types"]["counter_product"] = "planted_module:Product"
        (out / "summary.json").write_text(json.dumps(summary))
        capsys.readouterr()
        code = main(["run", str(write_config(CONFIG)), "--resume", str(out), "--quiet"])
    finally:
        sys.path.remove(str(tmp_path))
    assert code == 2 and not marker.exists() and "planted_module" not in sys.modules
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"devstages: {out / 'summary.json'}: ")
    assert "stages[0].product_types.counter_product: 'planted_module:Product' is not a " \
           "registered " \
           "product type of 'counter_product'" in line


def test_a_registered_product_type_still_resumes(write_config, fake_registry, tmp_path):
    out = make_run(write_config, tmp_path)
    assert main(["run", str(write_config(CONFIG)), "--resume", str(out), "--quiet"]) == 0


def test_read_log_bound_is_a_log_read_error(write_config, fake_registry, tmp_path):
    out = make_run(write_config, tmp_path)
    declare_huge_chunk(out / "run.mcap", 2**40)
    try:
        read_log(out / "run.mcap")
    except LogReadError as exc:
        assert "chunk 1 is corrupt" in str(exc)
    else:
        raise AssertionError("a chunk declaring 1 TiB was read")


def test_every_compression_reads_back_within_the_bound(tmp_path):
    for compression in ("zstd", "lz4", "none"):
        path = tmp_path / f"{compression}.mcap"
        rec = Recorder(path, compression=compression, chunk_kib=1)  # many small chunks
        for i in range(300):
            rec.write("/run/events", {"event": "tick", "attempt": i}, i,
                      schema_name="devstages.Event", schema=EVENT_SCHEMA)
        rec.close()
        log = read_log(path)
        assert log.complete and log.problem is None and not log.warnings
        assert [m.data["attempt"] for m in log.messages] == list(range(300))
