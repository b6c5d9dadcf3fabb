"""The logbook's Python API, on SQLite and PostgreSQL alike (fixture ``db``)."""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import sqlite3
import subprocess
import sys

import pytest
from test_logbook_support import (
    LOGS,
    TUNE1_LOGS,
    TUNE4_LOGS,
    FakeSimulation,
    db,  # noqa: F401  (fixture)
    sqlite_db,  # noqa: F401  (fixture)
)

import cvtlab
from cvtlab.errors import CvtError, OutputError, SetupError, UnitError
from cvtlab.io.logs import read_terps_log, read_tunes
from cvtlab.io.toml_writer import setup_to_toml
from cvtlab.metrics import run_metrics


@pytest.fixture
def baja():
    return cvtlab.example("baja-gx9-ch440")


@pytest.fixture
def book(db):  # noqa: F811
    from cvtlab.logbook import Logbook

    with Logbook(db) as opened:
        yield opened


def test_add_stores_the_setup_by_content_hash_and_the_logs_byte_for_byte(book, baja):
    entry = book.add_entry(baja, logs=TUNE1_LOGS[:2], note="tune 1 baseline",
                           when="2024-08-06")
    toml = setup_to_toml(baja)
    assert entry.setup.hash == hashlib.sha256(toml.encode("utf-8")).hexdigest()
    assert entry.setup.toml == toml
    assert entry.setup.name == "baja-gx9-ch440"
    assert [run.name for run in entry.runs] == [p.name for p in TUNE1_LOGS[:2]]
    for run, path in zip(entry.runs, TUNE1_LOGS[:2], strict=True):
        data = path.read_bytes()
        assert book.run_content(run.id) == data
        assert run.sha256 == hashlib.sha256(data).hexdigest()
        assert run.size_bytes == len(data)
        assert run.kind == "log" and run.format == "terps logger CSV"


def test_log_metrics_are_those_of_log_metrics_with_the_setups_reduction(book, baja):
    row = next(r for r in read_tunes(LOGS) if r["logfile"] == TUNE1_LOGS[0].name)
    expected = run_metrics(read_terps_log(row["path"], window=row["window_ms"]),
                           reduction=baja.driveline.reduction,
                           ratio_range=(baja.ratio_range.low_ratio, baja.ratio_range.high_ratio))
    run = book.add_entry(baja, logs=[TUNE1_LOGS[0]]).runs[0]
    assert run.read_options["window"] == list(row["window_ms"])
    assert run.read_options["window_source"] == "tunes.csv"
    assert run.metrics["held_shift_speed_rpm"] == pytest.approx(expected["held_shift_speed_rpm"])
    assert run.metrics["time_to_300_wheel_rpm_s"] == pytest.approx(
        expected["time_to_300_wheel_rpm_s"])
    assert run.metrics["reduction"] == pytest.approx(8.32)
    assert run.metrics["held_shift_band_source"] == "ratio_range"


def test_the_same_setup_twice_is_one_setup_row(book, baja):
    first = book.add_entry(baja, note="morning")
    second = book.add_entry(cvtlab.example("baja-gx9-ch440"), note="afternoon")
    changed = book.add_entry(cvtlab.example("baja-gx9-ch440", ["secondary.helix_angle=34 deg"]))
    assert first.setup.id == second.setup.id
    assert changed.setup.id != first.setup.id
    assert book.row_counts()["setups"] == 2
    assert [s.hash for s in book.setups()] == [first.setup.hash, changed.setup.hash]
    assert book.setups()[1].load().secondary.helix_angle == pytest.approx(
        34 * 3.141592653589793 / 180)


def test_conditions_are_stored_si_and_shown_in_user_units(book, baja):
    entry = book.add_entry(baja, conditions={"altitude": "2000 ft",
                                             "air_temperature": "-5 degC",
                                             "place": "Rangeley", "snow": "packed",
                                             "surface": "trail", "driver": "Sam"})
    stored = book.entry(entry.id).conditions
    assert stored.altitude_m == pytest.approx(609.6)
    assert stored.air_temperature_k == pytest.approx(268.15)
    assert stored.display() == {"place": "Rangeley", "altitude": "2000 ft (610 m)",
                                "air_temperature": "-5.0 degC (23.0 degF)", "surface": "trail",
                                "snow": "packed", "driver": "Sam"}


@pytest.mark.parametrize(("conditions", "error", "words"), [
    ({"altitude": "2000"}, UnitError, "no unit"),
    ({"air_temperature": "-5"}, UnitError, "temperature unit"),
    ({"air_temperature": "5 kg"}, UnitError, "cannot read it as a temperature"),
    ({"altitude": "2000 km"}, CvtError, "check the unit"),
    ({"snow": "slush"}, CvtError, "snow must be one of"),
    ({"wind": "5 mph"}, CvtError, "unknown key"),
])
def test_bad_conditions_are_refused_with_a_message(book, baja, conditions, error, words):
    with pytest.raises(error, match=words):
        book.add_entry(baja, conditions=conditions)
    assert book.row_counts()["entries"] == 0


def test_when_keeps_a_date_or_a_date_time_as_given(book, baja):
    day = book.add_entry(baja, when="2024-08-06")
    moment = book.add_entry(baja, when="2024-08-06T14:30")
    assert (day.when, day.when_text) == (dt.datetime(2024, 8, 6), "2024-08-06")
    assert (moment.when, moment.when_text) == (dt.datetime(2024, 8, 6, 14, 30),
                                               "2024-08-06 14:30")
    with pytest.raises(CvtError, match="not an ISO date"):
        book.add_entry(baja, when="6/8/24")
    with pytest.raises(CvtError, match="time zone"):
        book.add_entry(baja, when="2024-08-06T14:30+02:00")


def test_entries_come_oldest_session_first_with_notes_runs_and_tags(book, baja):
    book.add_entry(baja, logs=TUNE4_LOGS[:1], note="later", when="2024-08-07", tags=["b", "a"])
    book.add_entry(baja, logs=TUNE1_LOGS[:2], note="earlier", when="2024-08-06")
    listed = book.entries()
    assert [(e.id, e.note, e.run_count, e.tags) for e in listed] == [
        (2, "earlier", 2, ()), (1, "later", 1, ("a", "b"))]
    assert listed[0].setup_name == "baja-gx9-ch440"


def test_an_unknown_id_names_the_id_and_the_database(book, baja):
    from cvtlab.logbook import EntryNotFoundError

    with pytest.raises(EntryNotFoundError, match="no entry with ID 7 .*it has no entries"):
        book.entry(7)
    book.add_entry(baja)
    with pytest.raises(EntryNotFoundError) as caught:
        book.diff(1, 5)
    assert str(caught.value).startswith(book.location)
    assert "ID 5 (IDs 1..1" in str(caught.value)
    assert isinstance(caught.value, LookupError)


def test_diff_shows_setup_conditions_and_result_changes(book, baja):
    old = book.add_entry(baja, logs=TUNE1_LOGS[:2], conditions={"air_temperature": "20 degC"})
    helix = cvtlab.example("baja-gx9-ch440", ["secondary.helix_angle=28 deg"])
    new = book.add_entry(helix, logs=[TUNE1_LOGS[1], TUNE4_LOGS[0]],
                         conditions={"air_temperature": "25 degC", "place": "track"})
    diff = book.diff(old.id, new.id)
    assert not diff.same_setup
    assert [(c.key, c.old, c.new, c.delta) for c in diff.setup_changes] == [
        ("secondary.helix_angle", "38 deg", "28 deg", "-10 deg")]
    assert [(c.key, c.old, c.new, c.delta) for c in diff.condition_changes] == [
        ("place", None, "track", None),
        ("air_temperature", "20.0 degC (68.0 degF)", "25.0 degC (77.0 degF)", "+5.0 K")]
    assert [(r.old_name, r.new_name, r.paired_by) for r in diff.runs] == [
        (TUNE1_LOGS[1].name, TUNE1_LOGS[1].name, "name"),
        (TUNE1_LOGS[0].name, TUNE4_LOGS[0].name, "order")]
    same = {m.metric: m for m in diff.runs[0].metrics}
    assert same["held_shift_speed_rpm"].delta == 0.0
    paired = {m.metric: m for m in diff.runs[1].metrics}
    held = paired["held_shift_speed_rpm"]
    assert held.delta == pytest.approx(new.runs[1].metrics["held_shift_speed_rpm"]
                                       - old.runs[0].metrics["held_shift_speed_rpm"])
    assert "reduction" not in paired  # a setting of the metrics, not a result
    assert json.loads(json.dumps(diff.to_dict()))["setup_changes"][0]["key"] == \
        "secondary.helix_angle"


def test_export_writes_the_setup_the_runs_and_entry_json(book, baja, tmp_path):
    entry = book.add_entry(baja, logs=TUNE1_LOGS[:1], simulations=[FakeSimulation()],
                           note="export me", tags=["race"])
    files = book.export(entry.id, tmp_path / "out")
    assert [p.name for p in files] == ["setup.toml", TUNE1_LOGS[0].name, "launch.csv",
                                       "entry.json"]
    out = tmp_path / "out"
    assert (out / TUNE1_LOGS[0].name).read_bytes() == TUNE1_LOGS[0].read_bytes()
    assert (out / "launch.csv").read_text() == FakeSimulation().to_csv_text()
    reloaded = cvtlab.load_setup(out / "setup.toml")
    assert setup_to_toml(reloaded) == setup_to_toml(baja)
    record = json.loads((out / "entry.json").read_text())
    assert record["note"] == "export me" and record["tags"] == ["race"]
    assert [r["file"] for r in record["runs"]] == [TUNE1_LOGS[0].name, "launch.csv"]
    assert record["runs"][0]["sha256"] == hashlib.sha256(TUNE1_LOGS[0].read_bytes()).hexdigest()
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    with pytest.raises(OutputError, match="exists and is a file"):
        book.export(entry.id, a_file)
    assert a_file.read_text() == "x"


def test_simulations_store_summary_json_and_csv_text(book, baja):
    entry = book.add_entry(baja, simulations=[FakeSimulation(), FakeSimulation(held_rpm=3100)])
    assert [r.name for r in entry.runs] == ["launch.csv", "launch-2.csv"]
    assert entry.runs[1].summary == {"held_shift_speed_rpm": 3100.0, "trap_speed_mps": None}
    assert entry.runs[0].kind == "simulation" and entry.runs[0].format == "simulation CSV"
    assert book.run_content(entry.runs[0].id).decode() == FakeSimulation().to_csv_text()
    with pytest.raises(CvtError, match="expected a result with .summary"):
        book.add_entry(baja, simulations={"odd": object()})


def test_a_real_simulation_gets_the_same_launch_metrics_as_a_log(book, baja):
    import cvtlab

    result = cvtlab.simulate(baja, "launch", duration=3.0)
    run = book.add_entry(baja, simulations=[result]).runs[0]
    assert run.name == "launch.csv"
    assert run.summary["held_shift_speed_rpm"] == pytest.approx(
        result.summary["held_shift_speed_rpm"])
    assert run.metrics["ratio_source"] == "engine / (wheel x reduction)"
    assert book.run_content(run.id).decode() == result.to_csv_text()


def test_an_uploaded_log_is_read_from_its_bytes_and_named_in_errors(book, baja):
    from cvtlab.logbook import LogInput

    row = next(r for r in read_tunes(LOGS) if r["logfile"] == TUNE1_LOGS[0].name)
    upload = LogInput.from_bytes("upload.log", TUNE1_LOGS[0].read_bytes(),
                                 window=row["window_ms"], idle_rpm=1980)
    run, from_disk = book.add_entry(baja, logs=[upload, TUNE1_LOGS[0]]).runs
    assert run.name == "upload.log" and run.read_options["window_source"] == "given"
    assert book.run_content(run.id) == TUNE1_LOGS[0].read_bytes()
    assert run.metrics == from_disk.metrics  # the same bytes, window and idle
    with pytest.warns(UserWarning, match=r"^upload\.log: no launch found"):
        book.add_entry(baja, logs=[LogInput.from_bytes("upload.log", TUNE1_LOGS[0].read_bytes(),
                                                       window=(0, 3000), idle_rpm=1980)])
    with pytest.raises(SetupError, match=r"^upload\.log: header"):
        book.add_entry(baja, logs=[LogInput.from_bytes("upload.log", b"\x00\xff garbage")])
    with pytest.raises(CvtError, match="not a plain file name"):
        book.add_entry(baja, logs=[LogInput.from_bytes("../up.log", b"x")])


def test_two_runs_of_one_name_are_refused_before_anything_is_written(book, baja, tmp_path):
    copy = tmp_path / TUNE1_LOGS[0].name
    copy.write_bytes(TUNE1_LOGS[0].read_bytes())
    (tmp_path / "tunes.csv").write_bytes((LOGS / "tunes.csv").read_bytes())
    with pytest.raises(CvtError, match="two runs named"):
        book.add_entry(baja, logs=[TUNE1_LOGS[0], copy])
    assert book.row_counts()["entries"] == 0


def test_a_failure_inside_the_transaction_leaves_no_row(book, baja, monkeypatch):
    from cvtlab.logbook import store

    book.add_entry(baja, logs=TUNE1_LOGS[:1], note="kept")
    before = book.row_counts()
    original = store.Logbook._setup_id

    def insert_then_fail(session, *args):
        original(session, *args)
        raise RuntimeError("power cut between two inserts")

    monkeypatch.setattr(store.Logbook, "_setup_id", staticmethod(insert_then_fail))
    changed = cvtlab.example("baja-gx9-ch440", ["secondary.helix_angle=30 deg"])
    with pytest.raises(RuntimeError, match="power cut"):
        book.add_entry(changed, logs=TUNE1_LOGS[1:2], conditions={"place": "x"})
    assert book.row_counts() == before
    assert [e.note for e in book.entries()] == ["kept"]


def test_delete_entry_removes_its_runs_and_keeps_the_setup(book, baja):
    entry = book.add_entry(baja, logs=TUNE1_LOGS[:1], conditions={"place": "x"}, tags=["t"])
    book.delete_entry(entry.id)
    assert book.row_counts() == {"setups": 1, "entries": 0, "conditions": 0, "runs": 0,
                                 "entry_tags": 0}


def test_the_migrated_schema_is_the_models_schema(book):
    from alembic.autogenerate import compare_metadata
    from alembic.runtime.migration import MigrationContext

    from cvtlab.logbook.database import head_revision
    from cvtlab.logbook.models import Base

    with book.engine.connect() as connection:
        context = MigrationContext.configure(connection)
        assert context.get_current_revision() == head_revision() == "0001"
        assert compare_metadata(context, Base.metadata) == []


def test_a_logbook_from_a_newer_cvtlab_is_refused(db):  # noqa: F811
    from cvtlab.logbook import Logbook, LogbookError

    with Logbook(db) as opened, opened.engine.begin() as connection:
        connection.exec_driver_sql("UPDATE alembic_version SET version_num = '0999'")
    with pytest.raises(LogbookError, match="newer cvtlab .*0999"):
        Logbook(db)


def test_sqlite_is_opened_in_wal_with_full_sync_and_foreign_keys(sqlite_db):  # noqa: F811
    from cvtlab.logbook import Logbook

    with Logbook(sqlite_db) as opened, opened.engine.connect() as connection:
        pragma = {name: connection.exec_driver_sql(f"PRAGMA {name}").scalar()
                  for name in ("journal_mode", "synchronous", "foreign_keys", "busy_timeout")}
    assert pragma == {"journal_mode": "wal", "synchronous": 2, "foreign_keys": 1,
                      "busy_timeout": 5000}


def test_the_default_logbook_honours_xdg_data_home(tmp_path, monkeypatch):
    pytest.importorskip("sqlalchemy")
    from cvtlab.logbook import Logbook

    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    with Logbook() as opened:
        assert opened.location == str(tmp_path / "data" / "cvtlab" / "logbook.db")
    assert (tmp_path / "data" / "cvtlab" / "logbook.db").is_file()


def test_a_file_that_is_not_a_logbook_is_refused(tmp_path):
    pytest.importorskip("sqlalchemy")
    from cvtlab.logbook import Logbook, LogbookError

    notes = tmp_path / "notes.txt"
    notes.write_text("not a database, just notes\n" * 100)
    with pytest.raises(LogbookError, match="notes.txt: not a cvtlab logbook"):
        Logbook(notes)
    with pytest.raises(LogbookError, match="does not exist"):
        Logbook(tmp_path / "missing" / "logbook.db")
    with pytest.raises(LogbookError, match="unsupported database"):
        Logbook("mysql://user:pw@host/db")


def test_urls_are_resolved_and_passwords_hidden():
    from cvtlab.logbook.database import resolve

    assert resolve("postgresql://u:pw@h:5432/d") == (
        "postgresql+psycopg://u:pw@h:5432/d", "postgresql://u:***@h:5432/d", None)
    assert resolve("postgresql+psycopg://u@h/d")[1] == "postgresql://u@h/d"


def test_a_held_write_lock_gives_a_busy_error_and_writes_nothing(db, baja):  # noqa: F811
    from cvtlab.logbook import Logbook, LogbookBusyError

    with Logbook(db, busy_timeout_s=0.2) as opened:
        opened.add_entry(baja, note="before")
        if db.startswith("postgresql"):
            import sqlalchemy

            holder = sqlalchemy.create_engine(db).connect()
            holder.exec_driver_sql("LOCK TABLE entries IN ACCESS EXCLUSIVE MODE")
        else:
            holder = sqlite3.connect(db, isolation_level=None)
            holder.execute("BEGIN IMMEDIATE")
        try:
            with pytest.raises(LogbookBusyError, match="busy .*try again"):
                opened.add_entry(baja, logs=TUNE1_LOGS[:1], note="while locked")
        finally:
            holder.rollback()
            holder.close()
        assert [e.note for e in opened.entries()] == ["before"]
        assert opened.add_entry(baja, note="after").id == 2


def test_importing_cvtlab_and_the_cli_needs_no_sqlalchemy():
    code = ("import sys, cvtlab, cvtlab.cli.log_commands, cvtlab.logbook; "
            "from cvtlab.logbook import Conditions, LogbookError; "
            "print(sorted(m for m in ('sqlalchemy', 'alembic') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_without_the_extra_the_message_says_what_to_install():
    code = ("import sys; sys.modules['sqlalchemy'] = None\n"
            "from cvtlab.logbook import MissingDependencyError\n"
            "try:\n    from cvtlab.logbook import Logbook\n"
            "except MissingDependencyError as exc:\n    print(exc)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert "pip install 'cvtlab[logbook]'" in out
