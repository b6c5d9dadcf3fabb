"""``cvtlab simulate`` and ``cvtlab compare --scenario``: outputs, log overlays, errors.

The physics is tested in test_simulate.py; here the commands must write what they promise
(CSV columns with units, PNG/HTML plots, JSON), reject bad options with exit code 2 and a
message naming the option, and leave no partial file behind.
"""

from __future__ import annotations

import csv
import json

import pytest

from cvtlab.cli.main import main

from shared_data import TERPS

REQUIRED_COLUMNS = ("time_s", "engine_speed_rpm", "secondary_speed_rpm", "cvt_ratio",
                    "sheave_travel_mm", "vehicle_speed_mps", "distance_m", "wheel_speed_rpm",
                    "slip_speed_mps", "primary_clamp_n", "secondary_clamp_n",
                    "engine_power_kw", "ground_power_kw", "slip_loss_kw", "belt_pull_n",
                    "belt_tight_tension_n", "belt_slack_tension_n")


def test_simulate_launch_writes_csv_plot_and_json(tmp_path, capsys):
    table, png, page = tmp_path / "run.csv", tmp_path / "run.png", tmp_path / "run.html"
    assert main(["simulate", "baja-gx9-ch440", "--duration", "6 s", "--csv", str(table),
                 "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "held shift speed" in out and "energy balance residual" in out
    with table.open() as handle:
        rows = list(csv.DictReader(handle))
    for column in REQUIRED_COLUMNS:
        assert column in rows[0]
    # time 0 is the throttle opening with the engine at idle (1980 rpm in the setup) at rest
    assert float(rows[0]["time_s"]) == 0.0
    assert float(rows[0]["engine_speed_rpm"]) == pytest.approx(1980.0, abs=1e-6)
    assert float(rows[0]["wheel_speed_rpm"]) == 0.0
    assert float(rows[-1]["time_s"]) == pytest.approx(6.0, abs=1e-9)
    for row in rows[::50]:  # the tensions differ by the pull, T1 - T2 = belt torque / r_p
        pull = abs(float(row["belt_pull_n"]))
        difference = float(row["belt_tight_tension_n"]) - float(row["belt_slack_tension_n"])
        assert difference == pytest.approx(pull, rel=1e-9, abs=1e-9)
    assert png.stat().st_size > 10_000
    assert main(["simulate", "baja-gx9-ch440", "--duration", "2 s", "--plot", str(page)]) == 0
    assert "<img" in page.read_text()
    capsys.readouterr()
    assert main(["simulate", "peer-reference-b", "--scenario", "drag", "--distance", "100 ft",
                 "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["summary"]["elapsed_time_s"] > 0
    assert document["summary"]["drag_distance_m"] == pytest.approx(30.48, abs=1e-9)


@pytest.mark.parametrize("arguments", [
    ["--scenario", "hill", "--grade", "10 %", "--duration", "4 s"],
    ["--scenario", "load-step", "--step-time", "3 s", "--step-grade", "15 %",
     "--duration", "6 s"],
    ["--scenario", "cruise", "--speed", "20 mph", "--duration", "10 s"],
    ["--scenario", "throttle", "--throttle-table", "0 s:1,2 s:0.5,4 s:0.5"],
    ["--shift-model", "lag", "--shift-time-constant", "0.2 s", "--duration", "4 s"],
    ["--throttle", "80 %", "--extra-mass", "100 lb", "--duration", "4 s"],
])
def test_simulate_scenarios_from_the_command_line(arguments, capsys):
    assert main(["simulate", "baja-gx9-ch440", *arguments, "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["summary"]["energy_balance_residual"] < 5e-3


@pytest.mark.parametrize("arguments, option", [
    (["--distance", "500 ft"], "--distance"),  # launch takes no distance
    (["--duration", "-3 s"], "--duration"),
    (["--duration", "3 kg"], "--duration"),
    (["--scenario", "cruise", "--speed", "fast"], "--speed"),
    (["--scenario", "throttle", "--throttle-table", "0 s:1,2 s:1.5"], "--throttle-table"),
    (["--throttle", "1.2"], "--throttle"),
    (["--csv", "run.txt"], "--csv"),
    (["--set", "belt.friction=-1"], "belt.friction"),
])
def test_simulate_bad_options_exit_2_naming_the_option(arguments, option, capsys, tmp_path,
                                                     monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "baja-gx9-ch440", *arguments]) == 2
    assert option in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # nothing half-written


def test_simulate_compare_log_overlays_and_tabulates(tmp_path, capsys):
    png = tmp_path / "overlay.png"
    log = str(TERPS / "8-6-24-tune1-2.log")
    assert main(["simulate", "baja-gx9-ch440", "--duration", "6 s", "--compare-log", log,
                 "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "simulated vs measured" in out and "held shift speed" in out
    assert png.stat().st_size > 10_000
    assert main(["simulate", "baja-gx9-ch440", "--duration", "6 s", "--compare-log", log,
                 "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    measured = document["measured_metrics"][log]
    # validation/terps-2024/README.md: the engine holds about 3000 rpm in the shift
    assert measured["held_shift_speed_rpm"] == pytest.approx(3000.0, abs=100.0)
    assert "held_shift_speed_rpm" in document["simulated_metrics"]
    assert main(["simulate", "baja-gx9-ch440", "--compare-log", str(tmp_path / "none.log")]) == 2


def test_compare_scenario_tabulates_run_differences(tmp_path, capsys):
    png = tmp_path / "compare.png"
    assert main(["compare", "baja-gx9-ch440", "--set-b", "secondary.helix_angle=30 deg",
                 "--scenario", "launch", "--duration", "8 s", "--plot", str(png), "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    rows = {row["metric"]: row for row in document["metrics"]}
    # a lower helix angle gives the secondary more clamp per torque: the engine holds higher
    assert rows["held_shift_speed_rpm"]["differences"][0] > 0
    assert png.stat().st_size > 10_000
    assert main(["compare", "baja-gx9-ch440", "--set-b", "secondary.helix_angle=30 deg",
                 "--scenario", "launch", "--duration", "8 s"]) == 0
    out = capsys.readouterr().out  # labelled rows in units, as the summaries
    assert "held shift speed" in out and " rpm" in out and "held_shift_speed_rpm" not in out


def test_sled_running_into_powder_backshifts(capsys):
    # SNOW_RESISTANCE (cvtlab.parts.driveline): powder resists more than the packed trail of
    # the thesis example; at top speed the step must slow the sled and move the ratio back
    # toward low (a backshift), with the energy still balanced.
    assert main(["simulate", "thesis-arctic-cat-2004", "--scenario", "load-step",
                 "--step-time", "25 s", "--step-snow", "powder", "--duration", "40 s",
                 "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    s = document["summary"]
    assert document["meta"]["experiment"]["steps"][1]["snow_condition"] == "powder"
    assert s["backshift"] > 0
    assert s["min_vehicle_speed_after_step_mps"] < s["vehicle_speed_before_step_mps"]
    assert s["energy_balance_residual"] < 5e-3
    assert main(["simulate", "thesis-arctic-cat-2004", "--step-snow", "powder"]) == 2
    assert "--step-snow" in capsys.readouterr().err
