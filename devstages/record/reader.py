"""Read a run log, finished or not: a killed writer leaves no summary and no footer, so the log is
read record by record in file order and everything up to the last complete chunk is returned."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader


class LogReadError(Exception):
    """The file is not an MCAP log at all (bad magic, empty)."""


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

    def on(self, topic: str) -> list[LoggedMessage]:
        return [m for m in self.messages if m.topic == topic]


def read_log(path: Path, keep: Callable[[str], bool] = lambda topic: True) -> LogContents:
    """Everything readable in `path`; messages on topics for which `keep(topic)` is true."""
    path = Path(path)
    contents = LogContents(path=path, complete=False, problem=None)
    schemas: dict[int, Schema] = {}
    channels: dict[int, str] = {}
    try:
        handle = open(path, "rb")
    except OSError as exc:
        raise LogReadError(f"cannot open: {exc.strerror or exc}") from None
    with handle:
        if handle.read(8) != b"\x89MCAP0\r\n":
            raise LogReadError("not an MCAP file (bad magic bytes)")
        handle.seek(0)
        try:
            for record in StreamReader(handle).records:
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
                        contents.messages.append(
                            LoggedMessage(topic, record.log_time, json.loads(record.data)))
                elif isinstance(record, Metadata):
                    contents.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Attachment):
                    contents.attachments[record.name] = (record.media_type, record.data)
                elif isinstance(record, Footer):
                    contents.complete = True
        except Exception as exc:  # noqa: BLE001 - any decoding failure means "truncated here"
            contents.problem = f"{type(exc).__name__}: {exc}".strip()
    if not contents.complete and contents.problem is None:
        contents.problem = "the log ends before its footer"
    return contents
