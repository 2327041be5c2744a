"""Read a run log, finished or not: a killed writer leaves no summary and no footer, so the log is
read record by record in file order and everything up to the last complete chunk is returned.

What the file declares is bounded before it is read: no record may be longer than the file, and
a chunk may declare at most MAX_CHUNK_RATIO times its compressed size uncompressed (and always
up to MIN_CHUNK_BOUND_BYTES); a chunk over that is corrupt (LogReadError), so a small damaged
file cannot make the reader allocate or decompress hundreds of megabytes."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from mcap.records import Attachment, Channel, Chunk, Footer, Message, Metadata, Schema
from mcap import stream_reader
from mcap.stream_reader import StreamReader, breakup_chunk

# the logs this project writes compress about 15:1 (JSON samples; images much less)
MAX_CHUNK_RATIO = 256
MIN_CHUNK_BOUND_BYTES = 16 * 2**20


class LogReadError(Exception):
    """The file is not an MCAP log at all (bad magic, empty), or declares sizes it cannot hold."""


@dataclass
class LoggedMessage:
    topic: str
    log_time_ns: int
    data: dict


@dataclass
class LogContents:
    path: Path
    complete: bool  # the footer was reached: the writer closed the log
    problem: str | None  # why reading stopped early, if it did
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    attachments: dict[str, tuple[str, bytes]] = field(default_factory=dict)  # name -> (type, data)
    topics: dict[str, str] = field(default_factory=dict)  # topic -> schema name
    schemas: dict[str, bytes] = field(default_factory=dict)  # topic -> its JSON Schema text
    counts: dict[str, int] = field(default_factory=dict)  # topic -> messages read
    messages: list[LoggedMessage] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)  # what was skipped (one line each)

    def on(self, topic: str) -> list[LoggedMessage]:
        return [m for m in self.messages if m.topic == topic]


def read_log(path: Path, keep: Callable[[str], bool] = lambda topic: True) -> LogContents:
    """Everything readable in `path`; messages on topics for which `keep(topic)` is true (a
    message that is not a JSON object is skipped and counted in `warnings`). LogReadError for a
    file that is no MCAP log or whose chunk declares more than the bound above."""
    path = Path(path)
    contents = LogContents(path=path, complete=False, problem=None)
    try:
        handle = open(path, "rb")
    except OSError as exc:
        raise LogReadError(f"cannot open: {exc.strerror or exc}") from None
    with handle:
        if handle.read(8) != b"\x89MCAP0\r\n":
            raise LogReadError("not an MCAP file (bad magic bytes)")
        size = handle.seek(0, 2)
        handle.seek(0)
        skipped: dict[str, int] = {}
        try:
            _read_records(StreamReader(handle, emit_chunks=True, record_size_limit=size),
                          contents, keep, skipped)
        except LogReadError:
            raise
        except Exception as exc:  # noqa: BLE001 - any decoding failure means "truncated here"
            contents.problem = f"{type(exc).__name__}: {exc}".strip()
        contents.warnings += [f"{n} message(s) on {topic} are not JSON objects: skipped"
                              for topic, n in skipped.items()]
    if not contents.complete and contents.problem is None:
        contents.problem = "the log ends before its footer"
    return contents


def _checked_chunk(chunk: Chunk, index: int) -> list:
    """The records of a chunk whose declared uncompressed size is within the bound."""
    bound = max(MIN_CHUNK_BOUND_BYTES, MAX_CHUNK_RATIO * len(chunk.data))
    if chunk.uncompressed_size > bound:
        raise LogReadError(f"chunk {index} is corrupt: it declares {chunk.uncompressed_size} "
                           f"bytes uncompressed from {len(chunk.data)} compressed (at most "
                           f"{MAX_CHUNK_RATIO}x, or {MIN_CHUNK_BOUND_BYTES // 2**20} MiB, is "
                           "read)")
    lz4_frame = getattr(stream_reader, "lz4", None)  # mcap's own optional lz4.frame
    if chunk.compression == "lz4" and lz4_frame is not None:
        # its frame may declare a size of its own: read only what the chunk declares
        data = lz4_frame.LZ4FrameDecompressor().decompress(chunk.data,
                                                           max_length=chunk.uncompressed_size)
        chunk = dataclasses.replace(chunk, compression="", data=data)
    return breakup_chunk(chunk)


def _read_records(reader: StreamReader, contents: LogContents, keep, skipped: dict) -> None:
    schemas: dict[int, Schema] = {}
    channels: dict[int, str] = {}
    chunks = 0

    def records():
        nonlocal chunks
        for record in reader.records:
            if isinstance(record, Chunk):
                chunks += 1
                yield from _checked_chunk(record, chunks)
            else:
                yield record

    for record in records():
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record.topic
            schema = schemas.get(record.schema_id)
            contents.topics[record.topic] = schema.name if schema else ""
            contents.schemas[record.topic] = schema.data if schema else b""
        elif isinstance(record, Message):
            topic = channels.get(record.channel_id, f"<channel {record.channel_id}>")
            contents.counts[topic] = contents.counts.get(topic, 0) + 1
            if keep(topic):
                data = _json_object(record.data)
                if data is None:
                    skipped[topic] = skipped.get(topic, 0) + 1
                else:
                    contents.messages.append(LoggedMessage(topic, record.log_time, data))
        elif isinstance(record, Metadata):
            contents.metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Attachment):
            contents.attachments[record.name] = (record.media_type, record.data)
        elif isinstance(record, Footer):
            contents.complete = True


def _json_object(data: bytes) -> dict | None:
    try:
        value = json.loads(data)
    except ValueError:  # also UnicodeDecodeError
        return None
    return value if isinstance(value, dict) else None
