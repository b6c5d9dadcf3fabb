"""What the logbook API hands back: plain frozen dataclasses, never live database rows.

A caller (the CLI, a web app) can keep, compare and serialise them after the session that
read them is closed; :meth:`Entry.to_dict` is the JSON shape of ``cvtlab log show --json``
and of ``entry.json`` in an export.
"""

from __future__ import annotations

import dataclasses
import datetime as dt

from cvtlab.logbook.conditions import Conditions, format_when


@dataclasses.dataclass(frozen=True)
class SetupInfo:
    """A stored setup: its content hash, name and canonical TOML text."""

    id: int
    hash: str
    name: str
    toml: str
    created: dt.datetime

    @property
    def short_hash(self) -> str:
        """The first 10 hex digits, as shown in tables."""
        return self.hash[:10]

    def load(self):
        """The stored setup as a validated :class:`~cvtlab.setup.Setup`."""
        from cvtlab.io.setup_file import parse_toml, setup_from_dict

        file = f"logbook setup {self.short_hash}"
        return setup_from_dict(parse_toml(self.toml, file), file=file)

    def to_dict(self, include_toml: bool = False) -> dict:
        out = {"id": self.id, "hash": self.hash, "name": self.name,
               "created": self.created.isoformat()}
        if include_toml:
            out["toml"] = self.toml
        return out


@dataclasses.dataclass(frozen=True)
class RunInfo:
    """A stored run (without its bytes: :meth:`Logbook.run_content` reads them)."""

    id: int
    kind: str
    name: str
    format: str
    sha256: str
    size_bytes: int
    read_options: dict
    metrics: dict
    summary: dict

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class Entry:
    """A logbook entry with its setup, conditions, runs and tags."""

    id: int
    when: dt.datetime
    when_precision: str
    note: str
    created: dt.datetime
    setup: SetupInfo
    conditions: Conditions
    runs: tuple[RunInfo, ...]
    tags: tuple[str, ...]

    @property
    def when_text(self) -> str:
        """``"2024-08-06"`` or ``"2024-08-06 14:30"``, as given."""
        return format_when(self.when, self.when_precision)

    def to_dict(self) -> dict:
        return {"id": self.id, "when": self.when_text, "note": self.note,
                "created": self.created.isoformat(), "tags": list(self.tags),
                "setup": self.setup.to_dict(),
                "conditions": {"stored": self.conditions.as_dict(),
                               "shown": self.conditions.display()},
                "runs": [run.to_dict() for run in self.runs]}


@dataclasses.dataclass(frozen=True)
class EntrySummary:
    """One line of ``cvtlab log list``."""

    id: int
    when: dt.datetime
    when_precision: str
    note: str
    setup_name: str
    setup_hash: str
    run_count: int
    place: str | None
    tags: tuple[str, ...]

    @property
    def when_text(self) -> str:
        return format_when(self.when, self.when_precision)

    def to_dict(self) -> dict:
        return {"id": self.id, "when": self.when_text, "note": self.note,
                "setup_name": self.setup_name, "setup_hash": self.setup_hash,
                "runs": self.run_count, "place": self.place, "tags": list(self.tags)}


def setup_info(row) -> SetupInfo:
    return SetupInfo(id=row.id, hash=row.hash, name=row.name, toml=row.toml,
                     created=row.created)


def run_info(row) -> RunInfo:
    return RunInfo(id=row.id, kind=row.kind, name=row.name, format=row.format,
                   sha256=row.sha256, size_bytes=row.size_bytes,
                   read_options=dict(row.read_options or {}), metrics=dict(row.metrics or {}),
                   summary=dict(row.summary or {}))


def conditions_of(row) -> Conditions:
    if row is None:
        return Conditions()
    return Conditions(**{field.name: getattr(row, field.name)
                         for field in dataclasses.fields(Conditions)})


def entry_of(row) -> Entry:
    """An :class:`Entry` from an ``EntryRow`` with its relationships loaded."""
    return Entry(id=row.id, when=row.when, when_precision=row.when_precision, note=row.note,
                 created=row.created, setup=setup_info(row.setup),
                 conditions=conditions_of(row.conditions),
                 runs=tuple(run_info(run) for run in row.runs),
                 tags=tuple(tag.tag for tag in row.tags))


__all__ = ["Entry", "EntrySummary", "RunInfo", "SetupInfo", "entry_of"]
