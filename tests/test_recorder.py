"""The recorder writes what the reader reads back, a killed run's log is still readable, and
each topic has one channel with the schema declared for it."""

from pathlib import Path

import numpy as np
import pytest

from devstages.record.images import decode_image
from devstages.record.reader import read_log
from devstages.record.schemas import message_schema
from devstages.record.validate import validate_log
from devstages.record.writer import Recorder, UndeclaredTopic

TRIAL = message_schema("test.trial", {"i": "integer", "error_px": "number", "bad?": "number"})


def write_sample(path, n=50, flush_every=None):
    rec = Recorder(path, chunk_kib=16, flush_s=3600)
    rec.declare("/s/trial", TRIAL)
    rec.metadata("devstages.run", {"config_name": "x", "seed": "1"})
    rec.attach("config.yaml", b"name: x\n", "application/yaml", 0)
    for i in range(n):
        rec.write("/s/trial", {"i": i, "error_px": 0.5 * i, "bad": float("nan")}, i * 10**7)
        if i % 10 == 0:
            rec.image("/s/images/left", np.full((6, 8, 3), i, np.uint8), i * 10**7, "left_eye")
        if flush_every and i % flush_every == flush_every - 1:
            rec.flush()
    return rec


def test_round_trip(tmp_path):
    path = tmp_path / "a.mcap"
    write_sample(path).close()
    log = read_log(path)
    assert log.complete and log.problem is None
    trials = log.on("/s/trial")
    assert [m.data["i"] for m in trials] == list(range(50))
    assert "bad" not in trials[3].data  # a NaN field is left out
    assert trials[3].log_time_ns == 3 * 10**7
    assert log.metadata["devstages.run"]["seed"] == "1"
    assert log.attachments["config.yaml"][1] == b"name: x\n"
    assert log.topics["/s/images/left"] == "foxglove.CompressedImage"
    img = log.on("/s/images/left")[1].data
    assert img["format"] == "png"
    assert (decode_image(img) == 10).all() and decode_image(img).shape == (6, 8, 3)


def test_raw_images_on_request_and_png_is_lossless(tmp_path):
    rng = np.random.default_rng(0)
    noisy = rng.integers(0, 256, (48, 64, 3), dtype=np.uint8)  # pixel noise: nothing to blur
    for fmt, schema in (("raw", "foxglove.RawImage"), ("png", "foxglove.CompressedImage")):
        rec = Recorder(tmp_path / f"{fmt}.mcap", image_format=fmt)
        rec.image("/s/eyes/left", noisy, 0, "left_eye_optical")
        rec.close()
        log = read_log(tmp_path / f"{fmt}.mcap")
        assert log.topics["/s/eyes/left"] == schema
        message = log.on("/s/eyes/left")[0].data
        assert message["frame_id"] == "left_eye_optical"
        assert np.array_equal(decode_image(message), noisy)


def test_truncated_log_reads_to_last_complete_chunk(tmp_path):
    path = tmp_path / "a.mcap"
    rec = write_sample(path, n=60, flush_every=20)
    size_after_flushes = path.stat().st_size
    rec.close()
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: size_after_flushes + 40])  # a half-written record after the flush
    log = read_log(cut)
    assert not log.complete and log.problem
    indices = [m.data["i"] for m in log.on("/s/trial")]
    assert indices == list(range(60))[: len(indices)] and len(indices) == 60


def test_killed_writer_without_close_keeps_flushed_messages(tmp_path):
    path = tmp_path / "a.mcap"
    rec = write_sample(path, n=30, flush_every=10)
    # simulate a kill: the file is left as flushed, never finished
    rec._file.flush()
    copy = tmp_path / "killed.mcap"
    copy.write_bytes(path.read_bytes())
    log = read_log(copy)
    assert not log.complete
    assert len(log.on("/s/trial")) == 30


def test_log_cut_mid_chunk_keeps_a_prefix(tmp_path):
    path = tmp_path / "a.mcap"
    write_sample(path, n=200, flush_every=20).close()
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.3)])
    log = read_log(cut)
    indices = [m.data["i"] for m in log.on("/s/trial")]
    assert not log.complete
    assert 0 < len(indices) < 200 and indices == list(range(len(indices)))


def test_a_topic_has_one_channel_and_an_undeclared_one_is_refused(tmp_path):
    path = tmp_path / "a.mcap"
    rec = Recorder(path, flush_s=3600)
    with pytest.raises(UndeclaredTopic):
        rec.write("/s/nothing", {"i": 0}, 0)
    rec.declare("/s/trial", TRIAL)
    rec.declare("/s/trial", TRIAL)  # the same declaration again: nothing changes
    with pytest.raises(ValueError, match="declared already"):
        rec.declare("/s/trial", message_schema("test.trial", {"i": "string"}))
    for i in range(5):  # fields present or absent (NaN) alike stay on the one channel
        rec.write("/s/trial", {"i": i, "error_px": 0.5, "bad": float("nan") if i % 2 else 1.0},
                  i)
    rec.close()
    check = validate_log(path)
    assert check.ok, check.problems
    assert check.channels == {"/s/trial": 1} and check.messages == {"/s/trial": 5}


def test_validation_catches_a_message_its_schema_does_not_describe(tmp_path):
    """A missing required field, a field the declaration lacks, a wrong type: each is caught."""
    path = tmp_path / "a.mcap"
    rec = Recorder(path, flush_s=3600)
    rec.declare("/s/trial", TRIAL)
    rec.write("/s/trial", {"i": 0, "error_px": 0.5}, 0)  # valid
    rec.write("/s/trial", {"i": 1}, 1)  # error_px is required
    rec.write("/s/trial", {"i": 2, "error_px": 0.5, "extra": True}, 2)  # not declared
    rec.write("/s/trial", {"i": "three", "error_px": 0.5}, 3)  # i is an integer
    rec.close()
    check = validate_log(path)
    assert not check.ok
    assert check.messages == {"/s/trial": 4} and check.violations == {"/s/trial": 3}
    assert any("error_px" in p for p in check.problems)
    assert any("extra" in p for p in check.problems)


def test_a_vector_with_a_non_finite_value_is_absent(tmp_path):
    """JSON has no NaN and a declared array holds numbers: the field is left out."""
    path = tmp_path / "a.mcap"
    rec = Recorder(path, flush_s=3600)
    rec.declare("/s/gaze", message_schema("test.gaze", {"k": "integer",
                                                         "target_m?": ["number"]}))
    rec.write("/s/gaze", {"k": 0, "target_m": [0.1, float("nan"), 0.3]}, 0)
    rec.write("/s/gaze", {"k": 1, "target_m": np.array([0.1, 0.2, 0.3])}, 1)
    rec.close()
    messages = [m.data for m in read_log(path).on("/s/gaze")]
    assert messages == [{"k": 0}, {"k": 1, "target_m": [0.1, 0.2, 0.3]}]
    assert validate_log(path).ok


def test_declarations_are_checked_when_the_schema_is_built():
    with pytest.raises(ValueError, match="not one of"):
        message_schema("t", {"x": "float"})
    with pytest.raises(TypeError, match="list of lists"):
        message_schema("t", {"xy": [["number"]]})
    schema = message_schema("t", {"a": "number", "b?": {"c": ["string"]}})
    assert schema["required"] == ["a"] and schema["additionalProperties"] is False
    assert schema["properties"]["b"]["properties"]["c"] == {"type": "array",
                                                             "items": {"type": "string"}}


def test_a_message_is_encoded_as_the_cleaning_pass_would_encode_it():
    """encode_json skips the cleaning pass when nothing needs cleaning: the same bytes."""
    import json

    from devstages.record.writer import _finite_or_none, _json_default, encode_json

    messages = [{"a": 1.0, "b": float("nan")}, {"a": None, "b": 2}, {"v": [1.0, None]},
                {"x": np.array([1.0, np.inf]), "y": np.arange(4.0).reshape(2, 2)},
                {"s": "nullable", "t": (1, 2.5)}, {"f": np.float32(1.5), "i": np.int64(3),
                                                   "b": np.bool_(True), "d": np.float64(0.1)},
                {"n": {"m": [float("-inf")], "k": 1}}, {1: 2.0}, {"z": -0.0}, {"e": [], "o": {}},
                {}, None, [1, 2], {"p": Path("a/b")}]
    for m in messages:
        cleaned = json.dumps(_finite_or_none(m) or {}, default=_json_default,
                             separators=(",", ":"), allow_nan=False).encode()
        assert encode_json(m) == cleaned, m
