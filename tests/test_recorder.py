"""The recorder writes what the reader reads back, and a killed run's log is still readable."""

import numpy as np

from devstages.record.images import decode_image
from devstages.record.reader import read_log
from devstages.record.writer import Recorder


def write_sample(path, n=50, flush_every=None):
    rec = Recorder(path, chunk_kib=16, flush_s=3600)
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


def test_a_message_whose_shape_changes_gets_a_channel_whose_schema_it_matches(tmp_path):
    """A list empty at first and a field that turns from number to string: each message is
    written on a channel (same topic) whose inferred schema describes it, so Foxglove's parser
    and a schema validator accept every message, and a reader still sees one topic in order."""
    import json

    from mcap.reader import make_reader

    path = tmp_path / "shapes.mcap"
    rec = Recorder(path, flush_s=3600)
    rec.write("/s/trial", {"trial": 0, "missed": []}, 1)
    rec.write("/s/trial", {"trial": 1, "missed": ["red"]}, 2)
    rec.write("/s/trial", {"trial": "configured", "missed": ["red"]}, 3)
    rec.write("/s/trial", {"trial": 2, "missed": []}, 4)
    rec.close()
    with open(path, "rb") as f:
        seen = []
        for schema, channel, message in make_reader(f).iter_messages():
            props = json.loads(schema.data)["properties"]
            data = json.loads(message.data)
            item_type = props["missed"]["items"]["type"]
            assert {"number": (int, float), "string": str}[props["trial"]["type"]] \
                and isinstance(data["trial"], {"number": (int, float),
                                               "string": str}[props["trial"]["type"]])
            assert all(isinstance(v, {"number": (int, float), "string": str}[item_type])
                       for v in data["missed"])
            seen.append((channel.topic, data["trial"], channel.id))
    assert [t for _, t, _ in seen] == [0, 1, "configured", 2]
    assert {topic for topic, _, _ in seen} == {"/s/trial"}
    assert len({cid for _, _, cid in seen}) == 3  # the 4th message reuses the 1st's channel
    assert [m.data["trial"] for m in read_log(path).on("/s/trial")] == [0, 1, "configured", 2]
