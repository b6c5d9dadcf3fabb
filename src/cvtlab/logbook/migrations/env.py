"""Alembic environment of the logbook schema.

:func:`cvtlab.logbook.database.migrate` runs it on every open with its own connection (in
``config.attributes["connection"]``), inside the transaction that holds the write lock.
Developers can also run Alembic by hand, e.g. to write the next revision::

    alembic -c /dev/null -x url=sqlite:///scratch.db \\
        --name alembic revision --autogenerate -m "what changed"

(with ``script_location`` pointing here).
"""

from __future__ import annotations

from alembic import context

from cvtlab.logbook.models import Base


def _run(connection) -> None:
    context.configure(connection=connection, target_metadata=Base.metadata,
                      # SQLite cannot ALTER most things: later revisions rebuild tables
                      render_as_batch=connection.dialect.name == "sqlite")
    with context.begin_transaction():
        context.run_migrations()


def _url(config) -> str:
    return (context.get_x_argument(as_dictionary=True).get("url")
            or config.get_main_option("sqlalchemy.url"))


def run_migrations(config) -> None:
    """Offline (SQL script), on the caller's connection, or on a URL given with ``-x url=``."""
    if context.is_offline_mode():
        context.configure(url=_url(config), target_metadata=Base.metadata, literal_binds=True)
        with context.begin_transaction():
            context.run_migrations()
        return
    connection = config.attributes.get("connection")
    if connection is not None:
        _run(connection)
        return
    from sqlalchemy import create_engine

    with create_engine(_url(config)).begin() as own_connection:
        _run(own_connection)


# Alembic's context has no config outside a migration run, e.g. when a test collector
# imports every module of the package: then there is nothing to do.
_config = getattr(context, "config", None)
if _config is not None:
    run_migrations(_config)
