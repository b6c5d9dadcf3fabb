"""Fixtures and helpers shared by the logbook tests (this module holds no tests itself).

Every logbook test that takes the ``db`` fixture runs twice: on a fresh SQLite file, and on
the PostgreSQL server named by ``CVTLAB_TEST_POSTGRES_URL`` (``bash scripts/ci_postgres.sh``
starts one and prints the URL), with the schema dropped and created anew for each test.
Without that variable the PostgreSQL half is skipped, with the reason.
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import sys
from pathlib import Path

import pytest

from cvtlab.examples import example_logs

POSTGRES_URL = os.environ.get("CVTLAB_TEST_POSTGRES_URL")
NO_POSTGRES = ("CVTLAB_TEST_POSTGRES_URL is not set; `export CVTLAB_TEST_POSTGRES_URL=$(bash "
               "scripts/ci_postgres.sh)` runs these tests on PostgreSQL too")
BACKENDS = ["sqlite", pytest.param("postgresql", marks=pytest.mark.skipif(
    not POSTGRES_URL, reason=NO_POSTGRES))]
LOGS = example_logs()
TUNE1_LOGS = sorted(LOGS.glob("8-6-24-tune1-*.log"))
TUNE4_LOGS = sorted(LOGS.glob("8-6-24-tune4-*.log"))
TABLES = ("setups", "entries", "conditions", "runs", "entry_tags")


def reset_postgres(url: str, *, drop_schema: bool = False) -> None:
    """Empty the test database: every logbook table emptied and its IDs restarted, the
    schema at the newest revision; ``drop_schema`` (or a schema a test changed): nothing
    left at all, so the next open migrates from scratch."""
    import sqlalchemy

    from cvtlab.logbook.database import head_revision

    engine = sqlalchemy.create_engine(url, poolclass=sqlalchemy.pool.NullPool)
    try:
        with engine.begin() as connection:
            present = set(sqlalchemy.inspect(connection).get_table_names())
            version = (connection.exec_driver_sql("SELECT version_num FROM alembic_version")
                       .scalar() if "alembic_version" in present else None)
            if drop_schema or version != head_revision() or not present >= set(TABLES):
                connection.exec_driver_sql("DROP SCHEMA public CASCADE")
                connection.exec_driver_sql("CREATE SCHEMA public")
            else:  # much faster than dropping and migrating again for every test
                connection.exec_driver_sql(f"TRUNCATE {', '.join(TABLES)} RESTART IDENTITY")
    finally:
        engine.dispose()


@pytest.fixture(params=BACKENDS)
def db(request, tmp_path) -> str:
    """A fresh, empty logbook location: an SQLite path, or the PostgreSQL URL reset."""
    pytest.importorskip("sqlalchemy", reason="the logbook extra is not installed")
    if request.param == "sqlite":
        yield str(tmp_path / "logbook.db")
        return
    reset_postgres(POSTGRES_URL)
    yield POSTGRES_URL


@pytest.fixture
def sqlite_db(tmp_path) -> str:
    """A fresh SQLite logbook path (tests of SQLite-only guarantees)."""
    pytest.importorskip("sqlalchemy", reason="the logbook extra is not installed")
    return str(tmp_path / "logbook.db")


def integrity(path) -> str:
    """``PRAGMA integrity_check`` of an SQLite file, through the plain sqlite3 module."""
    connection = sqlite3.connect(path)
    try:
        return ";".join(row[0] for row in connection.execute("PRAGMA integrity_check"))
    finally:
        connection.close()


def garbage_log(folder: Path) -> Path:
    """A ``.log`` file of random-looking bytes (no Terps header)."""
    path = folder / "garbage.log"
    path.write_bytes(bytes(range(256)) * 8)
    return path


def wrong_channel_log(folder: Path) -> Path:
    """A real Terps log whose engine channel ``RPM3`` was renamed ``RPM9``."""
    text = TUNE1_LOGS[0].read_text(encoding="utf-8")
    path = folder / "renamed-channel.log"
    path.write_text(text.replace('"RPM3"', '"RPM9"', 1), encoding="utf-8")
    return path


class FakeSimulation:
    """The smallest thing ``add_entry(simulations=...)`` accepts: summary and CSV text."""

    def __init__(self, scenario: str = "launch", held_rpm: float = 3000.0):
        self.summary = {"held_shift_speed_rpm": held_rpm, "trap_speed_mps": float("nan")}
        self.meta = {"scenario": scenario, "solver": "fake"}

    def to_csv_text(self) -> str:
        return "time_s,engine_speed_rpm\n0,1980\n0.01,2000\n"


def run_cli(argv, capsys) -> tuple[int, str, str]:
    """``cvtlab log ...`` through :func:`register` as ``cvtlab``'s main does it:
    exit code 2 and the message for a :class:`CvtError`."""
    from cvtlab.cli.log_commands import register
    from cvtlab.errors import CvtError

    parser = argparse.ArgumentParser(prog="cvtlab")
    register(parser.add_subparsers(dest="command"))
    capsys.readouterr()
    args = parser.parse_args(["log", *argv])
    try:
        code = args.func(args)
    except CvtError as exc:
        print(f"error: {exc}", file=sys.stderr)
        code = 2
    out, err = capsys.readouterr()
    return code, out, err
