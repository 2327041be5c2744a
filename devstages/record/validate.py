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
    path = Path(path)
    checker = _Checker(LogCheck(path))
    with open(path, "rb") as handle:
        try:
            for record in StreamReader(handle).records:
                if isinstance(record, Schema):
                    checker.schema(record)
                elif isinstance(record, Channel):
                    checker.channel(record)
                elif isinstance(record, Message):
                    checker.message(record)
        except Exception as exc:  # noqa: BLE001 - a cut log is checked up to where it ends
            if not checker.check.messages:
                raise
            checker.check.ended_early = f"{type(exc).__name__}: {exc}"
    return checker.check


class _Checker:
    """The validation state while a log is read: a validator per schema, per channel its topic
    and validator, the problems kept per topic."""

    def __init__(self, check: LogCheck) -> None:
        self.check = check
        self.validators: dict[int, object] = {}
        self.undeclared_ids: set[int] = set()
        self.channel_validator: dict[int, tuple[str, object]] = {}
        self.kept: dict[str, int] = {}

    def schema(self, record: Schema) -> None:
        from jsonschema import Draft202012Validator
        from jsonschema.validators import validator_for

        if record.id in self.validators:
            return
        schema = json.loads(record.data)
        if schema.get("description") == UNDECLARED:
            self.undeclared_ids.add(record.id)
        cls = validator_for(schema, default=Draft202012Validator)
        cls.check_schema(schema)
        self.validators[record.id] = cls(schema)

    def channel(self, record: Channel) -> None:
        check = self.check
        if record.id in self.channel_validator:  # repeated in the summary section
            return
        check.channels[record.topic] = check.channels.get(record.topic, 0) + 1
        if record.schema_id in self.undeclared_ids:
            check.undeclared.append(record.topic)
        if check.channels[record.topic] == 2:
            check.problems.append(f"{record.topic}: more than one channel")
        self.channel_validator[record.id] = (record.topic, self.validators.get(record.schema_id))

    def message(self, record: Message) -> None:
        check = self.check
        topic, validator = self.channel_validator.get(
            record.channel_id, (f"<channel {record.channel_id}>", None))
        check.messages[topic] = check.messages.get(topic, 0) + 1
        if validator is None:
            self._problem(topic, "no schema for the message's channel")
            return
        try:
            message = json.loads(record.data)
        except ValueError as exc:
            self._problem(topic, f"not JSON: {exc}")
            return
        error = next(iter(validator.iter_errors(message)), None)
        if error is not None:
            where = "/".join(str(p) for p in error.absolute_path) or "message"
            self._problem(topic, f"message {check.messages[topic]}: {where}: "
                                 f"{error.message[:200]}")

    def _problem(self, topic: str, text: str) -> None:
        check = self.check
        check.violations[topic] = check.violations.get(topic, 0) + 1
        if self.kept.get(topic, 0) < PROBLEMS_KEPT_PER_TOPIC:
            self.kept[topic] = self.kept.get(topic, 0) + 1
            check.problems.append(f"{topic}: {text}")
