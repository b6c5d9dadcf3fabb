"""``cvtlab log ...`` end to end through :func:`cvtlab.cli.log_commands.register`."""

from __future__ import annotations

import json
import tomllib

import pytest
from test_logbook_support import (
    TUNE1_LOGS,
    TUNE4_LOGS,
    db,  # noqa: F401  (fixture)
    garbage_log,
    run_cli,
)


def add(db, capsys, *extra):  # noqa: F811
    return run_cli(["add", "baja-gx9-ch440", "--db", db, *extra], capsys)


def test_add_then_list_show_diff_export(db, capsys, tmp_path):  # noqa: F811
    code, out, err = add(db, capsys, "--run", str(TUNE1_LOGS[0]), str(TUNE1_LOGS[1]),
                         "--note", "tune 1 baseline", "--when", "2024-08-06",
                         "--altitude", "2000 ft", "--air-temperature", "-5 degC",
                         "--snow", "packed", "--tag", "tune1")
    assert (code, err) == (0, "")
    assert out.startswith("added entry 1 to ")
    assert "setup baja-gx9-ch440" in out and "(new), 2 runs" in out
    assert f"{TUNE1_LOGS[0].name}: launch 2670 rpm, held shift 2970 rpm" in out

    code, out, _ = add(db, capsys, "--set", "secondary.helix_angle=34 deg", "--run",
                       str(TUNE4_LOGS[0]), "--note", "34 deg helix", "--when",
                       "2024-08-07T09:15", "--json")
    added = json.loads(out)
    assert (code, added["id"], added["new_setup"], added["when"]) == (0, 2, True,
                                                                      "2024-08-07 09:15")

    code, out, _ = run_cli(["list", "--db", db], capsys)
    lines = [line for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert code == 0 and len(lines) == 2
    assert "tune 1 baseline #tune1" in lines[0] and "34 deg helix" in lines[1]

    code, out, _ = run_cli(["show", "1", "--db", db], capsys)
    assert code == 0
    assert "2000 ft (610 m)" in out and "-5.0 degC (23.0 degF)" in out and "packed" in out
    assert "2670" in out and "2970" in out

    code, out, _ = run_cli(["show", "2", "--db", db, "--json"], capsys)
    shown = json.loads(out)
    helix = tomllib.loads(shown["setup"]["toml"])["secondary"]["helix_angle"]
    assert (helix["value"] if isinstance(helix, dict) else helix) == "34 deg"
    assert shown["runs"][0]["name"] == TUNE4_LOGS[0].name

    code, out, _ = run_cli(["diff", "1", "2", "--db", db], capsys)
    assert code == 0
    assert "secondary.helix_angle" in out and "38 deg" in out and "34 deg" in out
    assert "-4 deg" in out and "held_shift_speed_rpm" in out
    assert f"not compared: {TUNE1_LOGS[1].name} (entry 1 only)" in out

    code, out, _ = run_cli(["diff", "1", "2", "--db", db, "--json"], capsys)
    diff = json.loads(out)
    assert diff["setup_changes"] == [{"key": "secondary.helix_angle", "old": "38 deg",
                                      "new": "34 deg", "delta": "-4 deg"}]
    assert diff["condition_changes"][0]["key"] == "altitude"

    target = tmp_path / "entry-1"
    code, out, _ = run_cli(["export", "1", "-o", str(target), "--db", db], capsys)
    assert code == 0 and "entry.json" in out
    assert sorted(p.name for p in target.iterdir()) == sorted(
        ["setup.toml", "entry.json", TUNE1_LOGS[0].name, TUNE1_LOGS[1].name])
    assert (target / TUNE1_LOGS[1].name).read_bytes() == TUNE1_LOGS[1].read_bytes()


def test_user_mistakes_exit_2_with_a_message(db, capsys, tmp_path):  # noqa: F811
    code, _, err = run_cli(["show", "4", "--db", db], capsys)
    assert code == 2 and "no entry with ID 4" in err
    code, _, err = add(db, capsys, "--run", str(tmp_path / "missing.log"))
    assert code == 2 and "missing.log: log file not found" in err
    code, _, err = add(db, capsys, "--run", str(TUNE1_LOGS[0]), "--altitude", "2000")
    assert code == 2 and "altitude" in err and "no unit" in err
    code, _, err = add(db, capsys, "--when", "yesterday")
    assert code == 2 and "not an ISO date" in err
    code, _, err = add(db, capsys, "--run", str(TUNE1_LOGS[0]), "--window", "1,2,3")
    assert code == 2 and "--window" in err
    (tmp_path / "file").write_text("")
    add(db, capsys)
    code, _, err = run_cli(["export", "1", "-o", str(tmp_path / "file"), "--db", db], capsys)
    assert code == 2 and "exists and is a file" in err
    code, out, _ = run_cli(["list", "--db", db, "--json"], capsys)
    assert [e["id"] for e in json.loads(out)["entries"]] == [1]


def test_a_malformed_log_in_an_add_changes_nothing(db, capsys, tmp_path):  # noqa: F811
    add(db, capsys, "--run", str(TUNE1_LOGS[0]), "--note", "good")
    code, _, err = add(db, capsys, "--run", str(TUNE1_LOGS[1]), str(garbage_log(tmp_path)),
                       "--note", "half good")
    assert code == 2 and "garbage.log: header" in err
    code, out, _ = run_cli(["list", "--db", db, "--json"], capsys)
    assert [e["note"] for e in json.loads(out)["entries"]] == ["good"]


def test_an_empty_logbook_lists_how_to_start(db, capsys):  # noqa: F811
    code, out, _ = run_cli(["list", "--db", db], capsys)
    assert code == 0 and "no entries yet" in out


def test_log_alone_prints_help_and_exits_2(capsys):
    code, out, _ = run_cli([], capsys)
    assert code == 2 and "add" in out and "export" in out


def test_register_adds_every_sub_command_with_a_handler():
    import argparse

    from cvtlab.cli.log_commands import register

    parser = argparse.ArgumentParser(prog="cvtlab")
    register(parser.add_subparsers(dest="command"))
    for argv, handler in ((["log", "add", "x.toml", "--run", "a.log", "b.log"], "run_log_add"),
                          (["log", "list"], "run_log_list"), (["log", "show", "1"], "run_log_show"),
                          (["log", "diff", "1", "2"], "run_log_diff"),
                          (["log", "export", "1", "-o", "d"], "run_log_export")):
        args = parser.parse_args(argv)
        assert args.func.__name__ == handler and args.command == "log"
    assert parser.parse_args(["log", "add", "x", "--run", "a", "--run", "b"]).runs == ["a", "b"]
    with pytest.raises(SystemExit):
        parser.parse_args(["log", "show", "one"])


def test_list_in_a_terminal_cuts_long_notes_to_one_line(db, capsys, monkeypatch):  # noqa: F811
    import io

    from rich.console import Console

    from cvtlab.cli import log_commands

    note = "softer primary spring, the car bogged at the launch then pulled hard " * 3
    add(db, capsys, "--note", note.strip())
    screen = io.StringIO()
    monkeypatch.setattr(log_commands, "console", Console(
        file=screen, force_terminal=True, color_system=None, width=80, highlight=False))
    code, _, _ = run_cli(["list", "--db", db], capsys)
    rows = [line for line in screen.getvalue().splitlines() if line.strip()[:1].isdigit()]
    assert code == 0 and len(rows) == 1
    assert len(rows[0]) <= 80 and rows[0].rstrip().endswith("…")
    assert "softer primary" in rows[0]
