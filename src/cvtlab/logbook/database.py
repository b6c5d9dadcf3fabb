"""Where the logbook lives and how it is opened: SQLite file or PostgreSQL URL, engine
settings, migrations on open, and database errors turned into logbook errors.

SQLite (the default, one file) is opened in WAL mode with ``synchronous=FULL`` so that a
committed entry survives a crash or a power cut, ``foreign_keys=ON``, and a busy timeout;
write transactions start with ``BEGIN IMMEDIATE``, so two writers queue for the lock up
front instead of failing halfway through. PostgreSQL gets a ``lock_timeout`` with the same
meaning as SQLite's busy timeout.
"""

from __future__ import annotations

import contextlib
import functools
import os
from pathlib import Path

from cvtlab.errors import CvtError
from cvtlab.logbook.errors import (
    POSTGRESQL_HINT,
    LogbookBusyError,
    LogbookError,
    MissingDependencyError,
    busy_message,
)

MIGRATIONS = Path(__file__).with_name("migrations")
DEFAULT_BUSY_TIMEOUT_S = 5.0
#: ``pg_advisory_xact_lock`` key held while migrating, so that two programs opening a new
#: PostgreSQL logbook at once do not both create the tables (any fixed 64-bit number).
MIGRATION_LOCK_KEY = 0x6376746C61624C42
#: SQLSTATEs that mean "someone else holds it; try again": lock_not_available,
#: serialization_failure, deadlock_detected.
POSTGRESQL_BUSY_STATES = {"55P03", "40001", "40P01"}
SQLITE_BUSY_WORDS = ("database is locked", "database is busy", "database table is locked")


def default_path() -> Path:
    """``$XDG_DATA_HOME/cvtlab/logbook.db``, else ``~/.local/share/cvtlab/logbook.db``.

    Examples
    --------
    >>> default_path().name
    'logbook.db'
    """
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "cvtlab" / "logbook.db"


def resolve(db) -> tuple[str, str, Path | None]:
    """``(sqlalchemy_url, location_for_messages, sqlite_path_or_None)`` of a path or URL.

    ``postgresql://`` URLs use the psycopg 3 driver (``postgresql+psycopg://``); the
    password never appears in the location.

    Examples
    --------
    >>> resolve("/tmp/team.db")[0]
    'sqlite:////tmp/team.db'
    >>> resolve("postgresql://tuner:secret@localhost/cvt")[:2]
    ('postgresql+psycopg://tuner:secret@localhost/cvt', 'postgresql://tuner:***@localhost/cvt')
    """
    if db is None:
        path = default_path()
        path.parent.mkdir(parents=True, exist_ok=True)
        return f"sqlite:///{path}", str(path), path
    text = os.fspath(db)
    if "://" not in text:
        path = Path(text).expanduser()
        if path.is_dir():
            raise LogbookError(f"{path}: is a folder; give the logbook file, e.g. "
                               f"{path / 'logbook.db'}")
        if not path.parent.is_dir():
            raise LogbookError(f"{path}: folder {path.parent} does not exist")
        return f"sqlite:///{path}", str(path), path
    scheme, _, rest = text.partition("://")
    if scheme == "sqlite":
        path = Path(rest[1:] if rest.startswith("/") else rest)
        return text, str(path), path
    if scheme in ("postgresql", "postgres", "postgresql+psycopg"):
        url = f"postgresql+psycopg://{rest}"
        return url, _hide_password(f"postgresql://{rest}"), None
    raise LogbookError(f"--db {_hide_password(text)}: unsupported database; give a file "
                       f"path (SQLite) or a postgresql:// URL")


def _hide_password(url: str) -> str:
    scheme, _, rest = url.partition("://")
    credentials, at, host = rest.rpartition("@")
    if not at or ":" not in credentials:
        return url
    return f"{scheme}://{credentials.split(':', 1)[0]}:***@{host}"


def create_engine(url: str, location: str, busy_timeout_s: float):
    """A SQLAlchemy engine with the logbook's connection settings (module docstring)."""
    import sqlalchemy

    timeout_ms = int(round(busy_timeout_s * 1000))
    if url.startswith("sqlite"):
        engine = sqlalchemy.create_engine(url, connect_args={"timeout": busy_timeout_s})
        sqlalchemy.event.listen(engine, "connect", functools.partial(
            _sqlite_connect, timeout_ms=timeout_ms))
        sqlalchemy.event.listen(engine, "begin", _sqlite_begin)
        return engine
    try:
        import psycopg  # noqa: F401  (only to say which extra is missing)
    except ImportError:
        raise MissingDependencyError(f"{location}: PostgreSQL needs the psycopg driver: "
                                     f"{POSTGRESQL_HINT}") from None
    return sqlalchemy.create_engine(
        url, pool_pre_ping=True,
        connect_args={"connect_timeout": 10, "options": f"-c lock_timeout={timeout_ms}"})


def _sqlite_connect(dbapi_connection, _record, *, timeout_ms: int) -> None:
    # The driver's own transaction handling begins too late for DDL and cannot take the
    # write lock up front; turn it off and emit BEGIN ourselves (_sqlite_begin).
    dbapi_connection.isolation_level = None
    cursor = dbapi_connection.cursor()
    try:
        cursor.execute(f"PRAGMA busy_timeout = {timeout_ms}")
        cursor.execute("PRAGMA journal_mode = WAL")
        cursor.execute("PRAGMA foreign_keys = ON")
        cursor.execute("PRAGMA synchronous = FULL")
    finally:
        cursor.close()


def _sqlite_begin(connection) -> None:
    # A writer that began DEFERRED and upgrades to a write lock later gets SQLITE_BUSY at
    # once when another writer is active (the busy timeout cannot help it); IMMEDIATE waits.
    write = connection.get_execution_options().get("logbook_write", False)
    connection.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")


def translate(exc: Exception, location: str) -> CvtError:
    """A database error as the logbook error a user can act on."""
    orig = getattr(exc, "orig", None) or exc
    text = str(orig).strip().splitlines()[0] if str(orig).strip() else type(orig).__name__
    state = getattr(orig, "sqlstate", None)
    if state in POSTGRESQL_BUSY_STATES or any(word in text.lower()
                                              for word in SQLITE_BUSY_WORDS):
        return LogbookBusyError(busy_message(location, text))
    if text.startswith("connection failed") or "could not connect" in text:
        return LogbookError(f"{location}: cannot connect to the database: {text}")
    if "file is not a database" in text or "file is encrypted" in text:
        return LogbookError(f"{location}: not a cvtlab logbook (not an SQLite database)")
    return LogbookError(f"{location}: database error: {text}")


@contextlib.contextmanager
def errors(location: str):
    """Turn SQLAlchemy/driver errors raised inside the block into logbook errors."""
    import sqlalchemy.exc

    try:
        yield
    except sqlalchemy.exc.DBAPIError as exc:
        raise translate(exc, location) from exc


@functools.lru_cache(maxsize=1)
def head_revision() -> str:
    """The newest schema revision this cvtlab knows (from ``migrations/versions``)."""
    from alembic.script import ScriptDirectory

    return ScriptDirectory(str(MIGRATIONS)).get_current_head()


def migrate(engine, location: str) -> None:
    """Bring the schema to :func:`head_revision` in one write transaction (no-op if there).

    Raises
    ------
    LogbookError
        The database was written by a newer cvtlab (a revision this one does not know).
    """
    from alembic import command
    from alembic.config import Config
    from alembic.runtime.migration import MigrationContext
    from alembic.script import ScriptDirectory

    head = head_revision()
    with errors(location), engine.connect() as connection:
        # the usual case, a logbook already at head, needs no write lock
        with connection.begin():
            if MigrationContext.configure(connection).get_current_revision() == head:
                return
    with errors(location), engine.connect() as connection:
        connection = connection.execution_options(logbook_write=True)
        with connection.begin():
            if connection.dialect.name == "postgresql":
                connection.exec_driver_sql(f"SELECT pg_advisory_xact_lock({MIGRATION_LOCK_KEY})")
            current = MigrationContext.configure(connection).get_current_revision()
            if current == head:
                return
            known = {script.revision
                     for script in ScriptDirectory(str(MIGRATIONS)).walk_revisions()}
            if current is not None and current not in known:
                raise LogbookError(f"{location}: written by a newer cvtlab (schema revision "
                                   f"{current}, this one knows up to {head}); upgrade cvtlab")
            config = Config()
            config.set_main_option("script_location", str(MIGRATIONS))
            config.attributes["connection"] = connection
            command.upgrade(config, "head")


__all__ = ["DEFAULT_BUSY_TIMEOUT_S", "MIGRATIONS", "create_engine", "default_path", "errors",
           "head_revision", "migrate", "resolve", "translate"]
