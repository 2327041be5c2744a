"""The run log writer: JSON messages with JSON Schemas in a chunked, regularly flushed MCAP file.

This module and reader.py are the only places that import mcap.
"""

from __future__ import annotations

import base64
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer

from devstages.record import images, schemas

COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
               "none": CompressionType.NONE}


def stamp(t_ns: int) -> dict:
    return {"sec": int(t_ns) // 1_000_000_000, "nsec": int(t_ns) % 1_000_000_000}


def _json_default(value: Any):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _finite_or_none(value: Any) -> Any:
    """NaN/inf are not JSON, and a declared field has one JSON type: in a mapping such a value
    (or None) is left out, as is a list of numbers holding one (a vector not computed), so the
    field is absent, which its topic's schema allows where it declares the field optional."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        cleaned = {k: _finite_or_none(v) for k, v in value.items()}
        return {k: v for k, v in cleaned.items() if v is not None}
    if isinstance(value, (list, tuple)):
        cleaned = [_finite_or_none(v) for v in value]
        return None if any(v is None for v in cleaned) else cleaned
    if isinstance(value, np.ndarray):
        return _finite_or_none(value.tolist())
    if isinstance(value, np.generic):
        return _finite_or_none(value.item())
    return value


def encode_json(message: Any) -> bytes:
    """The message as compact JSON, non-finite numbers and None left out (`_finite_or_none`).
    Most messages hold neither: they are encoded as they are, which gives the same bytes
    without the cleaning pass over every value; one that raises on a non-finite number or
    shows a null (or the word inside a string) is cleaned first."""
    if message:
        try:
            text = json.dumps(message, default=_json_default, separators=(",", ":"),
                              allow_nan=False)
        except ValueError:
            text = None
        if text is not None and "null" not in text:
            return text.encode()
    return json.dumps(_finite_or_none(message) or {}, default=_json_default,
                      separators=(",", ":"), allow_nan=False).encode()


class UndeclaredTopic(KeyError):
    """A message on a topic whose schema was never declared."""


class Recorder:
    """Writes one MCAP log. Timestamps are simulated time in nanoseconds."""

    def __init__(self, path: Path, *, compression: str = "zstd", chunk_kib: int = 1024,
                 flush_s: float = 2.0, library: str = "devstages",
                 image_format: str = "png") -> None:
        if image_format not in images.FORMATS:
            raise ValueError(f"image_format must be one of {images.FORMATS}, got {image_format!r}")
        self.path = Path(path)
        self.image_format = image_format
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_kib * 1024,
                              compression=COMPRESSION[compression])
        self._writer.start(profile="", library=library)
        self._channels: dict[str, int] = {}  # topic -> channel id
        self._declared: dict[str, tuple[str, bytes]] = {}  # topic -> (schema name, text)
        self._sequence: dict[str, int] = {}
        self._flush_s = flush_s
        self._last_flush = time.monotonic()
        self.last_t_ns = 0
        self.message_count = 0
        self.closed = False

    # -- declaration ----------------------------------------------------------------------------
    def declare(self, topic: str, schema: dict | bytes, schema_name: str | None = None) -> None:
        """A topic's one channel and JSON Schema, before its first message. Declaring it again
        with the same schema does nothing; with another schema it is an error (viewers keep one
        definition per topic)."""
        text = schema if isinstance(schema, bytes) else schemas.schema_bytes(schema)
        name = schema_name or (json.loads(text).get("title") if isinstance(schema, bytes)
                               else schema.get("title")) or "devstages" + topic.replace("/", ".")
        known = self._declared.get(topic)
        if known is not None:
            if known != (name, text):
                raise ValueError(f"topic {topic} is declared already, with another schema "
                                 f"({known[0]})")
            return
        sid = self._writer.register_schema(name, SchemaEncoding.JSONSchema, text)
        self._channels[topic] = self._writer.register_channel(topic, MessageEncoding.JSON, sid)
        self._declared[topic] = (name, text)

    def declared(self, topic: str) -> bool:
        return topic in self._declared

    @property
    def topics(self) -> dict[str, str]:
        """Every declared topic and its schema name, in declaration order."""
        return {topic: name for topic, (name, _) in self._declared.items()}

    # -- messages -----------------------------------------------------------------------------
    def write(self, topic: str, message: dict, t_ns: int, *, schema_name: str | None = None,
              schema: dict | bytes | None = None, plain: bool = False) -> None:
        """One JSON message on a declared topic (`schema` given here declares it, with its first
        message; `declare` checks a second declaration). `plain`: the message is built of JSON
        types only, without None (Foxglove messages we compose), so the cleaning pass is skipped
        unless a non-finite number turns up."""
        if schema is not None and topic not in self._declared:
            self.declare(topic, schema, schema_name)
        channel = self._channels.get(topic)
        if channel is None:
            raise UndeclaredTopic(f"no schema is declared for topic {topic}: a stage declares "
                                  "each signal it logs in its `topics` table")
        seq = self._sequence.get(topic, 0)
        self._sequence[topic] = seq + 1
        t_ns = int(t_ns)
        data = None
        if plain:
            try:
                data = json.dumps(message, default=_json_default, separators=(",", ":"),
                                  allow_nan=False).encode()
            except ValueError:  # NaN or inf in a plain message: clean it after all
                data = None
        if data is None:
            data = encode_json(message)
        self._writer.add_message(channel, log_time=t_ns, publish_time=t_ns, sequence=seq,
                                 data=data)
        self.last_t_ns = max(self.last_t_ns, t_ns)
        self.message_count += 1
        self._maybe_flush()

    def write_foxglove(self, topic: str, type_name: str, message: dict, t_ns: int) -> None:
        self.write(topic, message, t_ns, schema_name=type_name,
                   schema=schemas.foxglove_schema(type_name), plain=True)

    def camera_calibration(self, topic: str, t_ns: int, frame_id: str, width_px: int,
                           height_px: int, fx_px: float, fy_px: float, cx_px: float,
                           cy_px: float) -> None:
        """foxglove.CameraCalibration of an undistorted pinhole camera, so the 3-D panel draws
        the eye as a camera in `frame_id` (+z forward, +x right, +y down) and the Image panel
        can project the scene into it."""
        fx, fy, cx, cy = float(fx_px), float(fy_px), float(cx_px), float(cy_px)
        self.write_foxglove(topic, "foxglove.CameraCalibration", {
            "timestamp": stamp(t_ns), "frame_id": frame_id, "width": int(width_px),
            "height": int(height_px), "distortion_model": "plumb_bob",
            "D": [0.0, 0.0, 0.0, 0.0, 0.0],
            "K": [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
            "R": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            "P": [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]}, t_ns)

    def image(self, topic: str, rgb: np.ndarray, t_ns: int, frame_id: str) -> None:
        """An (H, W, 3) uint8 image: foxglove.CompressedImage (PNG, lossless) by default,
        foxglove.RawImage (rgb8) with image_format="raw"."""
        rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
        h, w = rgb.shape[:2]
        if self.image_format == "png":
            self.write_foxglove(topic, "foxglove.CompressedImage", {
                "timestamp": stamp(t_ns), "frame_id": frame_id, "format": "png",
                "data": base64.b64encode(images.encode_png(rgb)).decode("ascii")}, t_ns)
            return
        self.write_foxglove(topic, "foxglove.RawImage", {
            "timestamp": stamp(t_ns), "frame_id": frame_id, "width": int(w), "height": int(h),
            "encoding": "rgb8", "step": int(w * 3),
            "data": base64.b64encode(rgb.tobytes()).decode("ascii")}, t_ns)

    def log_line(self, level: str, text: str, t_ns: int, name: str = "devstages") -> None:
        levels = {"debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}
        self.write_foxglove("/run/log", "foxglove.Log", {
            "timestamp": stamp(t_ns), "level": levels.get(level, 2), "message": text,
            "name": name, "file": "", "line": 0}, t_ns)

    # -- records outside channels ---------------------------------------------------------------
    def metadata(self, name: str, values: dict[str, str]) -> None:
        self._writer.add_metadata(name, {k: str(v) for k, v in values.items()})
        self.flush()

    def attach(self, name: str, data: bytes, media_type: str, t_ns: int) -> None:
        self._writer.add_attachment(create_time=int(t_ns), log_time=int(t_ns), name=name,
                                    media_type=media_type, data=data)
        self.flush()

    # -- durability -----------------------------------------------------------------------------
    def _maybe_flush(self) -> None:
        if time.monotonic() - self._last_flush >= self._flush_s:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and push it to disk, so a killed run keeps what it logged."""
        self._writer.flush()
        self._file.flush()
        self._last_flush = time.monotonic()

    def close(self) -> None:
        if self.closed:
            return
        self._writer.finish()
        self._file.close()
        self.closed = True
