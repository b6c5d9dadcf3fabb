"""The tuner's logbook: setups, logged and simulated runs, and conditions, in a database.

An SQLite file by default (``~/.local/share/cvtlab/logbook.db``), or a PostgreSQL URL for a
team; the same API for both (:class:`Logbook`) and for ``cvtlab log ...``. Needs the
``logbook`` extra (SQLAlchemy, Alembic), and ``postgresql`` for a PostgreSQL server.

The errors and the value types (:class:`Conditions`, :class:`LogInput`) import without the
extra; :class:`Logbook` says which extra to install when it is missing.

>>> from cvtlab.logbook import Conditions, LogbookError
>>> Conditions.parse(place="Maine test track").display()
{'place': 'Maine test track'}
"""

from importlib import import_module

from cvtlab.logbook.errors import (
    INSTALL_HINT,
    EntryNotFoundError,
    LogbookBusyError,
    LogbookError,
    MissingDependencyError,
)

_LAZY = {
    "Logbook": "cvtlab.logbook.store", "open_logbook": "cvtlab.logbook.store",
    "Conditions": "cvtlab.logbook.conditions", "LogInput": "cvtlab.logbook.runs",
    "Entry": "cvtlab.logbook.records", "EntrySummary": "cvtlab.logbook.records",
    "RunInfo": "cvtlab.logbook.records", "SetupInfo": "cvtlab.logbook.records",
    "EntryDiff": "cvtlab.logbook.diff", "default_path": "cvtlab.logbook.database",
}
#: The optional packages behind the extra, as their import names.
_EXTRA_MODULES = ("sqlalchemy", "alembic")

__all__ = ["Conditions", "Entry", "EntryDiff", "EntryNotFoundError", "EntrySummary",
           "LogInput", "Logbook", "LogbookBusyError", "LogbookError", "MissingDependencyError",
           "RunInfo", "SetupInfo", "default_path", "open_logbook"]


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'cvtlab.logbook' has no attribute {name!r}")
    try:
        value = getattr(import_module(_LAZY[name]), name)
    except ImportError as exc:
        if exc.name is None or exc.name.split(".")[0] not in _EXTRA_MODULES:
            raise
        raise MissingDependencyError(f"the logbook needs SQLAlchemy and Alembic ({exc.name} is "
                                     f"not installed): {INSTALL_HINT}") from None
    globals()[name] = value
    return value


def __dir__():
    return __all__
