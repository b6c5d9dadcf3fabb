"""The command line: exit codes, outputs, bundled examples, the demo."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

import cvtlab
from cvtlab.cli.main import main


def test_version(capsys):
    assert main(["--version"]) == 0
    assert cvtlab.__version__ in capsys.readouterr().out


def test_python_dash_m_works_like_cvtlab():
    out = subprocess.run([sys.executable, "-m", "cvtlab", "--version"], capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == f"cvtlab {cvtlab.__version__}"


def test_unknown_command_and_option_exit_2(capsys):
    assert main(["shift-it"]) == 2
    assert "invalid choice" in capsys.readouterr().err
    assert main(["check", "baja-gx9-ch440", "--colour"]) == 2
    assert "--colour" in capsys.readouterr().err


def test_examples_lists_all_three(capsys):
    assert main(["examples"]) == 0
    out = capsys.readouterr().out
    for name in ("thesis-arctic-cat-2004", "baja-gx9-ch440", "peer-reference-b"):
        assert name in out


def test_example_writes_a_loadable_setup_with_its_csv(tmp_path):
    target = tmp_path / "baja.toml"
    assert main(["example", "baja-gx9-ch440", "-o", str(target)]) == 0
    assert (tmp_path / "kohler-ch440-baja.csv").is_file()
    assert cvtlab.load_setup(target).name == "baja-gx9-ch440"
    assert main(["example", "no-such-example", "-o", str(target)]) == 2


def test_an_example_printed_and_saved_by_hand_says_what_it_reads(tmp_path, capsys,
                                                                   monkeypatch):
    # printed to the terminal (or redirected), the setup's torque-curve CSV is not written:
    # a note on stderr says so and how to get it; the saved setup's error says where it
    # looked for the file
    assert main(["example", "baja-gx9-ch440"]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith('name = "baja-gx9-ch440"')
    assert "kohler-ch440-baja.csv" in captured.err and "-o FILE" in captured.err
    (tmp_path / "baja.toml").write_text(captured.out, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    assert main(["check", "baja.toml"]) == 2
    err = capsys.readouterr().err
    assert "baja.toml: engine.torque_curve_file" in err
    assert f"looked for {tmp_path.resolve() / 'kohler-ch440-baja.csv'}" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("name", sorted(cvtlab.list_examples()))
def test_check_prints_ratio_range_and_power_peak(name, capsys):
    assert main(["check", name]) == 0
    out = capsys.readouterr().out
    assert "ratio range" in out and "power peak" in out and "power band" in out
    assert main(["check", name, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["low_ratio"] > 1 > summary["high_ratio"]
    assert summary["power_peak_hp"] > 0


def test_check_thesis_example_ratio_range(capsys):
    # the thesis (section 3.2.3): low-ratio model is 4:1
    assert main(["check", "thesis-arctic-cat-2004", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["low_ratio"] == pytest.approx(4.0, rel=1e-4)


def test_fixed_ratio_writes_csv_json_png(tmp_path, capsys):
    csv_path, png_path = tmp_path / "run.csv", tmp_path / "run.png"
    code = main(["fixed-ratio", "thesis-arctic-cat-2004", "--ratio", "low", "--torque",
                 "100 lbf*ft", "--equilibrium-speed", "153 rpm", "--no-vehicle",
                 "--duration", "0.3 s", "--csv", str(csv_path), "--plot", str(png_path),
                 "--json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    # thesis section 4.2.2: 153 rpm driver, 38.25 rpm driven at ratio 4
    assert data["summary"]["equilibrium_driver_speed_rpm"] == pytest.approx(153, rel=1e-9)
    assert data["summary"]["equilibrium_driven_speed_rpm"] == pytest.approx(
        153 / data["summary"]["ratio"], rel=1e-9)
    with csv_path.open() as handle:
        header = next(csv.reader(handle))
    assert "time_s" in header and "driver_speed_rpm" in header and "driven_speed_rpm" in header
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_fixed_ratio_explicit_ratio_and_bad_options(tmp_path, capsys):
    assert main(["fixed-ratio", "thesis-arctic-cat-2004", "--ratio", "4", "--torque",
                 "100 lbf*ft", "--driven-damping", "135.4 N*m*s/rad", "--no-vehicle"]) == 0
    out = capsys.readouterr().out
    assert "driver (engine) speed" in out and "153 rpm" in out
    for bad in (["--ratio", "fast"], ["--ratio", "-2"], ["--torque", "100"],
                ["--duration", "-1 s"], ["--plot", str(tmp_path / "x.jpg")],
                ["--csv", str(tmp_path / "no" / "x.csv")],
                ["--equilibrium-speed", "153 rpm"]):
        assert main(["fixed-ratio", "thesis-arctic-cat-2004", *bad]) == 2, bad
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_fixed_ratio_with_torque_curve_and_vehicle(capsys):
    # the setup's own torque curve and road load through the driveline
    assert main(["fixed-ratio", "baja-gx9-ch440", "--ratio", "high", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)["summary"]
    assert summary["equilibrium_driver_speed_rpm"] > 0
    assert abs(summary["energy_balance_residual"]) < 1e-6


def test_demo_runs_into_a_folder(tmp_path, capsys):
    folder = tmp_path / "demo"
    assert main(["demo", "-o", str(folder)]) == 0
    for name in ("check.json", "fixed-ratio-low.png", "fixed-ratio-low.csv",
                 "fixed-ratio-mid.png", "fixed-ratio-high.png", "shift-curve.png",
                 "shift-curve.html", "shift-curve.csv", "force-map.png", "belt.png"):
        assert (folder / name).is_file(), name
    # its launch on the reference path, as every command runs it (no numba compile on a
    # newcomer's first command)
    launch = json.loads((folder / "launch.json").read_text())
    assert launch["meta"]["statistics"]["path"] == "reference"


def test_internal_error_exits_1(monkeypatch, capsys):
    from cvtlab.cli import commands

    def broken(args):
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(commands, "run_examples", broken)
    assert main(["examples"]) == 1
    assert "internal error" in capsys.readouterr().err
