"""The tuner's logbook: :class:`Logbook`, the one Python API over the database.

The CLI (``cvtlab log ...``) and a web app use the same calls. Each call is one
transaction: an add either stores the entry with all its runs or, on any error, nothing.
Logged files are read and checked before the transaction opens (:mod:`.runs`), so the
write lock is held only for the inserts.

Examples
--------
>>> import tempfile, cvtlab
>>> from cvtlab.logbook import Logbook
>>> with tempfile.TemporaryDirectory() as folder, Logbook(f"{folder}/logbook.db") as book:
...     first = book.add_entry(cvtlab.example("baja-gx9-ch440"), note="baseline",
...                            when="2024-08-06")
...     again = book.add_entry(cvtlab.example("baja-gx9-ch440"), note="same setup")
...     [e.note for e in book.entries()], first.setup.hash == again.setup.hash
(['baseline', 'same setup'], True)
"""

from __future__ import annotations

import contextlib
import datetime as dt
import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from cvtlab.logbook import database
from cvtlab.logbook.conditions import Conditions, parse_when
from cvtlab.logbook.diff import EntryDiff, diff_entries
from cvtlab.logbook.errors import EntryNotFoundError, LogbookError
from cvtlab.logbook.export import write_entry
from cvtlab.logbook.hashing import canonical_setup
from cvtlab.logbook.models import ConditionsRow, EntryRow, RunRow, SetupRow, TagRow
from cvtlab.logbook.records import Entry, EntrySummary, SetupInfo, entry_of, setup_info
from cvtlab.logbook.runs import prepare_runs

TAG_MAX_LENGTH = 100


class Logbook:
    """A logbook database: an SQLite file (default) or a PostgreSQL URL.

    Opening applies any pending schema migration (Alembic) in one transaction.

    Parameters
    ----------
    db : str, os.PathLike or None
        A file path (SQLite), ``sqlite:///path``, or ``postgresql://user:pw@host/db``.
        None: ``$XDG_DATA_HOME/cvtlab/logbook.db`` (``~/.local/share/cvtlab/logbook.db``).
    busy_timeout_s : float
        How long a write waits for another writer's lock before
        :class:`~cvtlab.logbook.errors.LogbookBusyError`.

    Attributes
    ----------
    location : str
        The database as shown in messages (no password).
    path : pathlib.Path or None
        The SQLite file (None for PostgreSQL).
    engine : sqlalchemy.engine.Engine
        For callers that need SQL of their own (a web app's health check).
    """

    def __init__(self, db=None, *, busy_timeout_s: float = database.DEFAULT_BUSY_TIMEOUT_S):
        url, self.location, self.path = database.resolve(db)
        self.engine = database.create_engine(url, self.location, busy_timeout_s)
        try:
            database.migrate(self.engine, self.location)
        except BaseException:
            self.engine.dispose()
            raise

    def __repr__(self) -> str:
        return f"Logbook({self.location!r})"

    def __enter__(self) -> Logbook:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def close(self) -> None:
        """Close the database connections (the object cannot be used afterwards)."""
        self.engine.dispose()

    # -- transactions ---------------------------------------------------------------------

    @contextlib.contextmanager
    def _reading(self):
        from sqlalchemy.orm import Session

        with database.errors(self.location), Session(self.engine) as session, session.begin():
            yield session

    @contextlib.contextmanager
    def _writing(self):
        from sqlalchemy.orm import Session

        with database.errors(self.location), self.engine.connect() as connection:
            connection = connection.execution_options(logbook_write=True)
            with Session(bind=connection) as session, session.begin():
                yield session

    # -- writing --------------------------------------------------------------------------

    def add_entry(self, setup, *, logs: Iterable = (), simulations=(), note: str = "",
                  when=None, conditions: Conditions | Mapping | None = None,
                  tags: Iterable[str] = ()) -> Entry:
        """Store an entry: a setup, its runs, when and in what conditions.

        Parameters
        ----------
        setup : Setup or str or os.PathLike
            A validated :class:`~cvtlab.setup.Setup`, or a setup file to load. Stored once
            per content hash (the sha256 of its canonical TOML).
        logs : iterable of path or LogInput
            Logged files, stored byte for byte, read like ``cvtlab log-metrics`` and
            measured with the setup's reduction and ratio range.
        simulations : iterable of results, or mapping of name to result
            Simulated results (``.summary`` and ``.to_csv_text()``).
        note : str
        when : str, datetime.date or datetime.datetime, optional
            ISO date or date-time of the session (default: now).
        conditions : Conditions or mapping, optional
            A mapping is read by :meth:`Conditions.parse` (``{"altitude": "2000 ft"}``).
        tags : iterable of str

        Returns
        -------
        Entry

        Raises
        ------
        SetupError
            A malformed setup or log (nothing is stored).
        LogbookError
            Bad ``when``, conditions or tags; a database error (nothing is stored).
        LogbookBusyError
            Another writer held the lock past the busy timeout (nothing is stored).
        """
        setup = _as_setup(setup)
        moment, precision = (parse_when(when) if when is not None
                             else (dt.datetime.now().replace(second=0, microsecond=0), "time"))
        conditions = _as_conditions(conditions)
        tag_list = _tags(tags)
        payloads = prepare_runs(setup, logs, simulations)  # the slow checks last
        digest, toml = canonical_setup(setup)
        created = _utc_now()
        with self._writing() as session:
            setup_id = self._setup_id(session, digest, setup.name or "", toml, created)
            row = EntryRow(setup_id=setup_id, when=moment, when_precision=precision,
                           note=str(note or ""), created=created)
            if not conditions.is_empty():
                row.conditions = ConditionsRow(**conditions.as_dict())
            row.tags = [TagRow(tag=tag) for tag in tag_list]
            row.runs = [RunRow(kind=p.kind, name=p.name, format=p.format, content=p.content,
                               sha256=p.sha256, size_bytes=len(p.content),
                               read_options=p.read_options, metrics=p.metrics,
                               summary=p.summary) for p in payloads]
            session.add(row)
            session.flush()
            entry_id = row.id
        return self.entry(entry_id)

    @staticmethod
    def _setup_id(session, digest: str, name: str, toml: str, created: dt.datetime) -> int:
        """The setup row of ``digest``, inserted if new.

        ``INSERT ... ON CONFLICT DO NOTHING``: two writers adding the same new setup at
        once (PostgreSQL) both end up with the one row instead of a unique violation.
        """
        from sqlalchemy import select

        dialect = session.get_bind().dialect.name
        if dialect == "postgresql":
            from sqlalchemy.dialects.postgresql import insert
        else:
            from sqlalchemy.dialects.sqlite import insert
        session.execute(insert(SetupRow).values(hash=digest, name=name, toml=toml,
                                                created=created)
                        .on_conflict_do_nothing(index_elements=["hash"]))
        return session.scalar(select(SetupRow.id).where(SetupRow.hash == digest))

    def delete_entry(self, entry_id: int) -> None:
        """Delete an entry with its runs, conditions and tags (its setup stays).

        Raises
        ------
        EntryNotFoundError
        """
        with self._writing() as session:
            session.delete(self._entry_row(session, entry_id))

    # -- reading --------------------------------------------------------------------------

    def _entry_row(self, session, entry_id) -> EntryRow:
        row = session.get(EntryRow, _entry_id(entry_id))
        if row is None:
            raise EntryNotFoundError(self._not_found(session, entry_id))
        return row

    def _not_found(self, session, entry_id) -> str:
        from sqlalchemy import func, select

        low, high = session.execute(select(func.min(EntryRow.id), func.max(EntryRow.id))).one()
        known = "it has no entries" if low is None else f"IDs {low}..{high}"
        return (f"{self.location}: no entry with ID {entry_id} ({known}; "
                f"'cvtlab log list' shows them)")

    def entry(self, entry_id: int) -> Entry:
        """One entry with its setup (and TOML), conditions, runs (metrics) and tags.

        Raises
        ------
        EntryNotFoundError
            No such ID (the message names the ID and the database).
        """
        with self._reading() as session:
            return entry_of(self._entry_row(session, entry_id))

    def entries(self) -> list[EntrySummary]:
        """Every entry, oldest session first (then in the order added)."""
        from sqlalchemy import func, select

        with self._reading() as session:
            run_counts = dict(session.execute(
                select(RunRow.entry_id, func.count(RunRow.id)).group_by(RunRow.entry_id)).all())
            tags: dict[int, list[str]] = {}
            for entry_id, tag in session.execute(select(TagRow.entry_id, TagRow.tag)
                                                 .order_by(TagRow.tag)):
                tags.setdefault(entry_id, []).append(tag)
            rows = session.execute(
                select(EntryRow.id, EntryRow.when, EntryRow.when_precision, EntryRow.note,
                       SetupRow.name, SetupRow.hash, ConditionsRow.place)
                .join(SetupRow, EntryRow.setup_id == SetupRow.id)
                .outerjoin(ConditionsRow, ConditionsRow.entry_id == EntryRow.id)
                .order_by(EntryRow.when, EntryRow.id)).all()
        return [EntrySummary(id=r[0], when=r[1], when_precision=r[2], note=r[3],
                             setup_name=r[4], setup_hash=r[5], run_count=run_counts.get(r[0], 0),
                             place=r[6], tags=tuple(tags.get(r[0], ()))) for r in rows]

    def setups(self) -> list[SetupInfo]:
        """Every stored setup (with its TOML), in the order first stored."""
        from sqlalchemy import select

        with self._reading() as session:
            return [setup_info(row) for row in session.scalars(select(SetupRow)
                                                               .order_by(SetupRow.id))]

    def run_content(self, run_id: int) -> bytes:
        """The stored bytes of a run (a logged file as read, or a simulation's CSV).

        Raises
        ------
        EntryNotFoundError
            No run with that ID.
        """
        from sqlalchemy import select

        with self._reading() as session:
            content = session.scalar(select(RunRow.content).where(RunRow.id == int(run_id)))
        if content is None:
            raise EntryNotFoundError(f"{self.location}: no run with ID {run_id}")
        return bytes(content)

    def diff(self, old_id: int, new_id: int) -> EntryDiff:
        """What changed from entry ``old_id`` to ``new_id``: setup, conditions, results."""
        with self._reading() as session:
            old = entry_of(self._entry_row(session, old_id))
            new = entry_of(self._entry_row(session, new_id))
        return diff_entries(old, new)

    def export(self, entry_id: int, folder) -> list[Path]:
        """Write ``setup.toml``, each run's file and ``entry.json`` into ``folder``.

        Returns
        -------
        list of pathlib.Path
            The files written (``entry.json`` last).

        Raises
        ------
        OutputError
            ``folder`` exists and is a file, or cannot be created.
        """
        from sqlalchemy import select

        with self._reading() as session:
            entry = entry_of(self._entry_row(session, entry_id))
            contents = {run_id: bytes(content) for run_id, content in session.execute(
                select(RunRow.id, RunRow.content).where(RunRow.entry_id == entry.id))}
        return write_entry(entry, contents, folder, self.location)

    def row_counts(self) -> dict[str, int]:
        """Rows per table (to check that a failed add changed nothing)."""
        from sqlalchemy import func, select

        with self._reading() as session:
            return {model.__tablename__: session.scalar(select(func.count()).select_from(model))
                    for model in (SetupRow, EntryRow, ConditionsRow, RunRow, TagRow)}


def _as_setup(setup):
    from cvtlab.setup import Setup

    if isinstance(setup, Setup):
        return setup
    if isinstance(setup, str | os.PathLike):
        from cvtlab.io.setup_file import load_setup

        return load_setup(setup)
    raise TypeError(f"setup: expected a Setup or a setup file, got {type(setup).__name__}")


def _as_conditions(conditions) -> Conditions:
    if conditions is None:
        return Conditions()
    if isinstance(conditions, Conditions):
        return conditions
    if isinstance(conditions, Mapping):
        try:
            return Conditions.parse(**conditions)
        except TypeError:
            raise LogbookError(f"conditions: unknown key among {sorted(conditions)}; known: "
                               f"place, altitude, air_temperature, surface, snow, driver, "
                               f"notes") from None
    raise TypeError(f"conditions: expected Conditions or a mapping, got "
                    f"{type(conditions).__name__}")


def _tags(tags: Iterable[str]) -> list[str]:
    found = []
    for tag in tags:
        text = str(tag).strip()
        if not text or len(text) > TAG_MAX_LENGTH:
            raise LogbookError(f"--tag: {tag!r} must be 1 to {TAG_MAX_LENGTH} characters")
        if text not in found:
            found.append(text)
    return found


def _entry_id(entry_id) -> int:
    try:
        return int(entry_id)
    except (TypeError, ValueError):
        raise EntryNotFoundError(f"entry ID {entry_id!r} is not a number") from None


def _utc_now() -> dt.datetime:
    return dt.datetime.now(dt.UTC).replace(tzinfo=None)


def open_logbook(db=None, **options) -> Logbook:
    """:class:`Logbook` of ``db`` (a path, URL or None for the default file)."""
    return Logbook(db, **options)


__all__ = ["Logbook", "open_logbook"]
