"""Durability: a killed writer, two writers at once, a malformed import.

* A writer SIGKILLed in the middle of a large transaction (its uncommitted pages already in
  the WAL file) loses none of the entries it had committed, and the file passes
  ``PRAGMA integrity_check``; so does a writer killed at an arbitrary moment of a loop of
  adds, for every add it had reported committed.
* Two processes adding 20 entries each at the same moment, on a new database (so their
  migrations race too): both succeed, or the one that fails says the logbook is busy; the
  database holds exactly the successful adds and passes ``integrity_check``.
* An add with a good log and a malformed one (garbage bytes, a renamed channel) fails with
  a CvtError and leaves every table as it was.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from test_logbook_support import (
    TUNE1_LOGS,
    db,  # noqa: F401  (fixture)
    garbage_log,
    integrity,
    reset_postgres,
    sqlite_db,  # noqa: F401  (fixture)
    wrong_channel_log,
)

import cvtlab
from cvtlab.errors import CvtError, SetupError

COMMITTED = 5
#: rows x bytes of the transaction that is never committed: well past SQLite's default
#: 2 MB page cache, so its pages are spilled into the WAL before the kill
UNCOMMITTED_RUNS, RUN_BYTES = 1000, 4096
WAIT_S = 30.0


def _spawn(code: str, *args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(path: Path, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + WAIT_S
    while not path.exists():
        if process.poll() is not None:
            raise AssertionError(f"the writer ended early: {process.stderr.read()}")
        if time.monotonic() > deadline:
            process.kill()
            raise AssertionError("the writer never reached its marker")
        time.sleep(0.02)


KILLED_MID_TRANSACTION = """
    import os, sys, time
    from pathlib import Path
    from sqlalchemy.orm import Session
    import cvtlab
    from cvtlab.logbook import Logbook
    from cvtlab.logbook.models import EntryRow, RunRow, SetupRow

    db, marker, committed, runs, size = sys.argv[1:6]
    book = Logbook(db)
    setup = cvtlab.example("baja-gx9-ch440")
    for i in range(int(committed)):
        book.add_entry(setup, note=f"committed {i}")
    with book.engine.connect() as connection:
        connection = connection.execution_options(logbook_write=True)
        with Session(bind=connection) as session, session.begin():
            setup_id = session.query(SetupRow.id).scalar()
            entry = EntryRow(setup_id=setup_id, when=book.entry(1).when, when_precision="date",
                             note="never committed", created=book.entry(1).created)
            entry.runs = [RunRow(kind="log", name=f"r{i}.log", format="x", sha256="0" * 64,
                                 content=os.urandom(int(size)), size_bytes=int(size),
                                 read_options={}, metrics={}, summary={})
                          for i in range(int(runs))]
            session.add(entry)
            session.flush()
            Path(marker).write_text("flushed, not committed")
            time.sleep(60)
"""


def test_a_writer_killed_mid_transaction_loses_no_committed_entry(sqlite_db, tmp_path):  # noqa: F811
    from cvtlab.logbook import Logbook

    marker = tmp_path / "marker"
    writer = _spawn(KILLED_MID_TRANSACTION, sqlite_db, marker, COMMITTED, UNCOMMITTED_RUNS,
                    RUN_BYTES)
    _wait_for(marker, writer)
    wal = Path(f"{sqlite_db}-wal")
    assert wal.stat().st_size > UNCOMMITTED_RUNS * RUN_BYTES // 2  # the kill hits data on disk
    writer.send_signal(signal.SIGKILL)
    assert writer.wait(WAIT_S) == -signal.SIGKILL

    assert integrity(sqlite_db) == "ok"
    with Logbook(sqlite_db) as book:
        assert [e.note for e in book.entries()] == [f"committed {i}" for i in range(COMMITTED)]
        assert book.row_counts()["runs"] == 0
        book.add_entry(cvtlab.example("baja-gx9-ch440"), note="after the crash")
    assert integrity(sqlite_db) == "ok"


KILLED_ANYWHERE = """
    import sys
    import cvtlab
    from cvtlab.logbook import Logbook
    from cvtlab.logbook.runs import LogInput

    db, log = sys.argv[1:3]
    book = Logbook(db)
    setup = cvtlab.example("baja-gx9-ch440")
    for i in range(10_000):
        entry = book.add_entry(setup, logs=[LogInput.from_bytes(f"run{i}.log", open(log, "rb")
                               .read(), window=(28503, 33963), idle_rpm=1980)], note=f"n{i}")
        print(entry.id, flush=True)
"""


def test_a_writer_killed_at_any_moment_keeps_every_add_it_reported(sqlite_db):  # noqa: F811
    from cvtlab.logbook import Logbook

    writer = _spawn(KILLED_ANYWHERE, sqlite_db, TUNE1_LOGS[0])
    reported = []
    deadline = time.monotonic() + WAIT_S
    while len(reported) < 8 and time.monotonic() < deadline:
        line = writer.stdout.readline()
        if not line:
            raise AssertionError(f"the writer ended early: {writer.stderr.read()}")
        reported.append(int(line))
    time.sleep(0.013)  # land the kill somewhere inside a later add
    writer.send_signal(signal.SIGKILL)
    writer.wait(WAIT_S)
    reported += [int(line) for line in writer.stdout.read().split()]

    assert integrity(sqlite_db) == "ok"
    with Logbook(sqlite_db) as book:
        stored = [e.id for e in book.entries()]
        assert stored[:len(reported)] == reported
        assert len(stored) - len(reported) in (0, 1)  # committed, killed before it printed
        assert book.row_counts()["runs"] == len(stored)
        for entry_id in stored:
            run = book.entry(entry_id).runs[0]
            assert book.run_content(run.id) == TUNE1_LOGS[0].read_bytes()


def _add_twenty(location: str, name: str, setup, ready, go, out: Path) -> None:
    """One of the two writers (a forked process: no second interpreter start-up to wait for)."""
    from cvtlab.logbook import Logbook, LogbookBusyError

    ready.set()
    go.wait(WAIT_S)
    added, busy = [], []
    try:
        book = Logbook(location)  # on a new database both migrate at the same moment
    except LogbookBusyError as exc:
        busy.append(str(exc))
    else:
        for i in range(20):
            try:
                entry = book.add_entry(setup, note=f"{name} {i}", tags=[name])
                added.append([entry.id, entry.note])
            except LogbookBusyError as exc:
                busy.append(str(exc))
        book.close()
    out.write_text(json.dumps({"added": added, "busy": busy}))


def test_two_writers_at_once_both_succeed_or_one_is_told_busy(db, tmp_path):  # noqa: F811
    from cvtlab.logbook import Logbook

    if db.startswith("postgresql"):
        reset_postgres(db, drop_schema=True)  # a new database: the two migrations race too
    setup = cvtlab.example("baja-gx9-ch440")
    fork = multiprocessing.get_context("fork")
    go = fork.Event()
    writers = {}
    for name in ("a", "b"):
        ready = fork.Event()
        writers[name] = fork.Process(target=_add_twenty, args=(db, name, setup, ready, go,
                                                                tmp_path / f"{name}.json"))
        writers[name].start()
        assert ready.wait(WAIT_S)
    go.set()
    results = {}
    for name, process in writers.items():
        process.join(60)
        assert process.exitcode == 0
        results[name] = json.loads((tmp_path / f"{name}.json").read_text())
    for result in results.values():
        for message in result["busy"]:  # the only failure allowed, and it must say so
            assert "the logbook is busy" in message and "try again" in message
        assert len(result["added"]) == 20 or result["busy"]
    with Logbook(db) as book:
        stored = sorted((e.id, e.note, e.tags) for e in book.entries())
        assert stored == sorted((entry_id, note, (note.split()[0],))
                                for result in results.values()
                                for entry_id, note in result["added"])
        assert book.row_counts()["setups"] == 1  # both added the same setup: one row
    if not db.startswith("postgresql"):
        assert integrity(db) == "ok"
    # BEGIN IMMEDIATE (SQLite) and row locks (PostgreSQL) with a 5 s busy timeout: adds of a
    # few ms queue, so at least one writer adds all twenty; the other does too unless the
    # first one's migration of the new database outlasts the timeout (a loaded machine: the
    # CI pass once saw it), and then it was told so above, in those words
    counts = sorted(len(result["added"]) for result in results.values())
    assert counts[-1] == 20
    assert counts[0] == 20 or any(result["busy"] for result in results.values())


@pytest.mark.parametrize("bad", [garbage_log, wrong_channel_log])
def test_a_malformed_log_in_an_add_changes_nothing(db, tmp_path, bad):  # noqa: F811
    from cvtlab.logbook import Logbook

    setup = cvtlab.example("baja-gx9-ch440")
    other = cvtlab.example("baja-gx9-ch440", ["secondary.helix_angle=30 deg"])
    with Logbook(db) as book:
        book.add_entry(setup, logs=TUNE1_LOGS[:1], note="good", conditions={"place": "x"},
                       tags=["t"])
        before = book.row_counts()
        with pytest.raises(SetupError) as caught:
            book.add_entry(other, logs=[TUNE1_LOGS[1], bad(tmp_path)], note="bad",
                           conditions={"place": "y"}, tags=["u"])
        assert isinstance(caught.value, CvtError)
        message = str(caught.value)
        assert ("garbage.log: header" in message if bad is garbage_log
                else "no channel 'RPM3'" in message)
        assert book.row_counts() == before
        assert [e.note for e in book.entries()] == ["good"]
    if not db.startswith("postgresql"):
        assert integrity(db) == "ok"
        assert os.path.getsize(db) > 0
