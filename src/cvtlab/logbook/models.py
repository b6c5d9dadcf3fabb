"""The logbook's tables (SQLAlchemy 2 declarative); the schema itself lives in ``migrations/``.

* ``setups``: each distinct setup once, keyed by the sha256 of its canonical TOML text.
* ``entries``: one outing with a setup (when, note), the row everything else hangs on.
* ``conditions``: where and in what weather (SI values, the unit in the column name).
* ``runs``: logged files byte for byte, or simulated results (CSV text), with metrics.
* ``entry_tags``: free labels on an entry (``race``, ``tune4``).

Columns whose unit matters carry it in their name (``altitude_m``, ``air_temperature_k``).
Times are naive: ``when`` is the session's local wall-clock time as the tuner gave it,
``created`` is UTC.
"""

from __future__ import annotations

import datetime as dt

from sqlalchemy import (
    JSON,
    CheckConstraint,
    DateTime,
    Float,
    ForeignKey,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

RUN_KINDS = ("log", "simulation")
WHEN_PRECISIONS = ("date", "time")


class Base(DeclarativeBase):
    """Declarative base of the logbook tables."""


class SetupRow(Base):
    """A setup, stored once per content hash."""

    __tablename__ = "setups"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    hash: Mapped[str] = mapped_column(String(64), nullable=False)
    name: Mapped[str] = mapped_column(Text, nullable=False, default="")
    toml: Mapped[str] = mapped_column(Text, nullable=False)
    created: Mapped[dt.datetime] = mapped_column(DateTime, nullable=False)

    __table_args__ = (UniqueConstraint("hash", name="uq_setups_hash"),)

    entries: Mapped[list[EntryRow]] = relationship(back_populates="setup")


class EntryRow(Base):
    """One logbook entry: a setup on a day, with its runs and conditions."""

    __tablename__ = "entries"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    setup_id: Mapped[int] = mapped_column(ForeignKey("setups.id", name="fk_entries_setup"),
                                          nullable=False, index=True)
    when: Mapped[dt.datetime] = mapped_column(DateTime, nullable=False, index=True)
    when_precision: Mapped[str] = mapped_column(String(8), nullable=False, default="time")
    note: Mapped[str] = mapped_column(Text, nullable=False, default="")
    created: Mapped[dt.datetime] = mapped_column(DateTime, nullable=False)

    __table_args__ = (CheckConstraint("when_precision IN ('date', 'time')",
                                      name="ck_entries_when_precision"),)

    setup: Mapped[SetupRow] = relationship(back_populates="entries")
    conditions: Mapped[ConditionsRow | None] = relationship(
        back_populates="entry", cascade="all, delete-orphan", uselist=False)
    runs: Mapped[list[RunRow]] = relationship(
        back_populates="entry", cascade="all, delete-orphan", order_by="RunRow.id")
    tags: Mapped[list[TagRow]] = relationship(
        back_populates="entry", cascade="all, delete-orphan", order_by="TagRow.tag")


class ConditionsRow(Base):
    """Where and in what conditions an entry's runs were made (one row per entry)."""

    __tablename__ = "conditions"

    entry_id: Mapped[int] = mapped_column(
        ForeignKey("entries.id", ondelete="CASCADE", name="fk_conditions_entry"), primary_key=True)
    place: Mapped[str | None] = mapped_column(Text)
    altitude_m: Mapped[float | None] = mapped_column(Float)
    air_temperature_k: Mapped[float | None] = mapped_column(Float)
    surface: Mapped[str | None] = mapped_column(Text)
    snow: Mapped[str | None] = mapped_column(String(20))
    driver: Mapped[str | None] = mapped_column(Text)
    notes: Mapped[str | None] = mapped_column(Text)

    entry: Mapped[EntryRow] = relationship(back_populates="conditions")


class RunRow(Base):
    """A logged file (bytes as read) or a simulated result (CSV text) of an entry."""

    __tablename__ = "runs"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    entry_id: Mapped[int] = mapped_column(
        ForeignKey("entries.id", ondelete="CASCADE", name="fk_runs_entry"), nullable=False,
        index=True)
    kind: Mapped[str] = mapped_column(String(16), nullable=False)
    name: Mapped[str] = mapped_column(String(255), nullable=False)
    format: Mapped[str] = mapped_column(String(64), nullable=False)
    # deferred: listing and showing entries never reads the files themselves
    content: Mapped[bytes] = mapped_column(LargeBinary, nullable=False, deferred=True)
    sha256: Mapped[str] = mapped_column(String(64), nullable=False)
    size_bytes: Mapped[int] = mapped_column(Integer, nullable=False)
    read_options: Mapped[dict] = mapped_column(JSON, nullable=False, default=dict)
    metrics: Mapped[dict] = mapped_column(JSON, nullable=False, default=dict)
    summary: Mapped[dict] = mapped_column(JSON, nullable=False, default=dict)

    __table_args__ = (CheckConstraint("kind IN ('log', 'simulation')", name="ck_runs_kind"),
                      # export writes each run to a file of its name
                      UniqueConstraint("entry_id", "name", name="uq_runs_entry_name"))

    entry: Mapped[EntryRow] = relationship(back_populates="runs")


class TagRow(Base):
    """A free label on an entry."""

    __tablename__ = "entry_tags"

    entry_id: Mapped[int] = mapped_column(
        ForeignKey("entries.id", ondelete="CASCADE", name="fk_entry_tags_entry"),
        primary_key=True)
    tag: Mapped[str] = mapped_column(String(100), primary_key=True)

    entry: Mapped[EntryRow] = relationship(back_populates="tags")


__all__ = ["Base", "ConditionsRow", "EntryRow", "RUN_KINDS", "RunRow", "SetupRow", "TagRow",
           "WHEN_PRECISIONS"]
