"""Check a run log against its declared schemas: each topic on exactly one channel, and every
message valid under its channel's JSON Schema (the `jsonschema` package, installed with the
`test` extra, does the validating)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from devstages.record.schemas import UNDECLARED

PROBLEMS_KEPT_PER_TOPIC = 5


@dataclass
class LogCheck:
    path: Path
    channels: dict[str, int] = field(default_factory=dict)  # topic -> channels on it
    messages: dict[str, int] = field(default_factory=dict)  # topic -> messages validated
    violations: dict[str, int] = field(default_factory=dict)  # topic -> invalid messages
    problems: list[str] = field(default_factory=list)  # the first few per topic, as text
    ended_early: str | None = None  # a log cut short (a killed run) is checked up to its cut
    undeclared: list[str] = field(default_factory=list)  # topics with the open schema

    @property
    def ok(self) -> bool:
        return not self.problems

    def summary(self) -> str:
        return (f"{len(self.channels)} topics on {sum(self.channels.values())} channels, "
                f"{sum(self.messages.values())} messages validated, "
                f"{sum(self.violations.values())} violations")


def validate_log(path: Path) -> LogCheck:
    """Every message of the log at `path` (finished or cut short) against its channel's schema."""
    from jsonschema import Draft202012Validator
    from jsonschema.validators import validator_for

    path = Path(path)
    check = LogCheck(path)
    validators: dict[int, object] = {}
    schema_names: dict[int, str] = {}
    channel_validator: dict[int, tuple[str, object]] = {}
    kept: dict[str, int] = {}
    undeclared_ids: set[int] = set()

    def problem(topic: str, text: str) -> None:
        check.violations[topic] = check.violations.get(topic, 0) + 1
        if kept.get(topic, 0) < PROBLEMS_KEPT_PER_TOPIC:
            kept[topic] = kept.get(topic, 0) + 1
            check.problems.append(f"{topic}: {text}")

    with open(path, "rb") as handle:
        try:
            for record in StreamReader(handle).records:
                if isinstance(record, Schema):
                    if record.id in validators:
                        continue
                    schema = json.loads(record.data)
                    if schema.get("description") == UNDECLARED:
                        undeclared_ids.add(record.id)
                    cls = validator_for(schema, default=Draft202012Validator)
                    cls.check_schema(schema)
                    validators[record.id] = cls(schema)
                    schema_names[record.id] = record.name
                elif isinstance(record, Channel):
                    if record.id in channel_validator:  # repeated in the summary section
                        continue
                    check.channels[record.topic] = check.channels.get(record.topic, 0) + 1
                    if record.schema_id in undeclared_ids:
                        check.undeclared.append(record.topic)
                    if check.channels[record.topic] == 2:
                        check.problems.append(f"{record.topic}: more than one channel")
                    channel_validator[record.id] = (record.topic,
                                                    validators.get(record.schema_id))
                elif isinstance(record, Message):
                    topic, validator = channel_validator.get(record.channel_id,
                                                             (f"<channel {record.channel_id}>",
                                                              None))
                    check.messages[topic] = check.messages.get(topic, 0) + 1
                    if validator is None:
                        problem(topic, "no schema for the message's channel")
                        continue
                    try:
                        message = json.loads(record.data)
                    except ValueError as exc:
                        problem(topic, f"not JSON: {exc}")
                        continue
                    error = next(iter(validator.iter_errors(message)), None)
                    if error is not None:
                        where = "/".join(str(p) for p in error.absolute_path) or "message"
                        problem(topic, f"message {check.messages[topic]}: {where}: "
                                       f"{error.message[:200]}")
        except Exception as exc:  # noqa: BLE001 - a cut log is checked up to where it ends
            if not check.messages:
                raise
            check.ended_early = f"{type(exc).__name__}: {exc}"
    return check
