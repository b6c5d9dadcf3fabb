"""Errors of the logbook: what a user can cause, as :class:`~cvtlab.errors.CvtError` subclasses.

This module imports neither SQLAlchemy nor Alembic, so code that only needs to catch
logbook errors (the CLI, a web app's error handler) works without the ``logbook`` extra.
"""

from __future__ import annotations

from cvtlab.errors import CvtError

INSTALL_HINT = "pip install 'cvtlab[logbook]'"
POSTGRESQL_HINT = "pip install 'cvtlab[postgresql]'"


class LogbookError(CvtError, RuntimeError):
    """The logbook cannot do what was asked; the message names the database and the reason.

    Examples
    --------
    >>> str(LogbookError("logbook.db: no entry 7"))
    'logbook.db: no entry 7'
    """


class LogbookBusyError(LogbookError):
    """Another program holds the database's write lock longer than the busy timeout.

    Nothing was written; running the same command again usually succeeds. Raised for
    SQLite's ``database is locked`` and PostgreSQL's lock timeouts, serialization failures
    and deadlocks.
    """


class EntryNotFoundError(LogbookError, LookupError):
    """No entry (or run) with the given ID in this logbook."""


class MissingDependencyError(LogbookError, ImportError):
    """The optional packages the logbook needs are not installed (says which extra to add)."""


def busy_message(location: str, detail: str) -> str:
    """The one wording of a busy database, for every backend.

    Examples
    --------
    >>> busy_message("team.db", "database is locked")
    'team.db: the logbook is busy (another program is writing to it: database is locked); \
nothing was written, try again'
    """
    return (f"{location}: the logbook is busy (another program is writing to it: {detail}); "
            f"nothing was written, try again")


__all__ = ["EntryNotFoundError", "INSTALL_HINT", "LogbookBusyError", "LogbookError",
           "MissingDependencyError", "POSTGRESQL_HINT", "busy_message"]
