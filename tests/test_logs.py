"""Logged-run import: the Terps 2024 logger files, generic CSV logs, and bad files."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cvtlab.errors import SetupError
from cvtlab.io.logs import (
    DROPOUT_FRACTION,
    LogRun,
    calibration_logs,
    read_csv_log,
    read_terps_log,
    read_tunes,
)
from cvtlab.units import to_si

from shared_data import HAS_TERPS_FULL, TERPS, TERPS_FULL

# the full files where the shared folder is beside the checkout, else the bundled copy of
# their launch windows (scripts/trim_terps_logs.py; the same metrics, test_calibrate.py)
DATA = TERPS
#: validation/terps-2024/README.md: four runs of tune 1 (38 deg / hole 6), five of tune 4
#: (28 deg / hole 4), all at 1980 rpm idle on tune 1 and 2040-2220 rpm on tune 4
TUNE1 = [f"8-6-24-tune1-{n}.log" for n in (2, 3, 4, 5)]
TUNE4 = [f"8-6-24-tune4-{n}.log" for n in (1, 2, 3, 4, 5)]
LOGS = TUNE1 + TUNE4
#: tunes.csv: each run's idle, rpm
IDLE_RPM = dict(zip(LOGS, (1980, 1980, 1980, 1980, 2220, 2100, 2040, 2040, 2040), strict=True))
#: runs whose whole file holds engine readings below 0.85 x idle (missed-pulse halvings)
WITH_DROPOUTS = ("8-6-24-tune1-2.log", "8-6-24-tune1-3.log", "8-6-24-tune1-4.log",
                 "8-6-24-tune4-1.log")
needs_full_data = pytest.mark.skipif(
    not HAS_TERPS_FULL,
    reason="the whole logger files (with drop-outs outside the launch windows) are not "
           f"at {TERPS_FULL}; the bundled copy holds the windows only")
needs_data = pytest.mark.skipif(
    not (DATA / "tunes.csv").is_file(),
    reason=f"Terps 2024 calibration logs not found at {DATA}")


@pytest.fixture(scope="module")
def calibration():
    return calibration_logs(DATA)


# --- the shipped Terps 2024 logs ------------------------------------------------------------

@needs_data
def test_header_channels_and_rates():
    run = read_terps_log(DATA / LOGS[0], window=(28503, 33963))
    assert isinstance(run, LogRun)
    channels = run.meta["channels"]
    assert channels["engine_speed"]["name"] == "RPM3"
    assert channels["wheel_speed"]["name"] == "RPM2"
    for key in ("engine_speed", "wheel_speed"):
        assert channels[key]["unit"] == "rpm"
        assert channels[key]["header_rate_hz"] == 50.0
        assert channels[key]["measured_rate_hz"] == pytest.approx(50.0, rel=0.02)
    assert run.meta["time_channel"] == "Interval" and run.meta["window_unit"] == "ms"
    assert run.meta["source"].endswith(LOGS[0])


@needs_full_data
@needs_data
@pytest.mark.parametrize("name", LOGS)
def test_dropouts_removed_over_whole_file(name):
    run = read_terps_log(DATA / name, start_at_throttle=False)
    meta = run.meta
    print(f"{name}: {meta['dropouts_in_file']} engine drop-outs removed at "
          f"{meta['dropout_times']} ms (floor {meta['dropout_floor_rpm']:.0f} rpm)")
    idle = IDLE_RPM[name]
    assert meta["idle_rpm"] == pytest.approx(idle, rel=1e-12)
    assert meta["idle_source"] == "tunes.csv"
    assert meta["dropouts_removed"] == meta["dropouts_in_file"] == len(meta["dropout_times"])
    if name in WITH_DROPOUTS:  # the others have no reading below the floor
        assert meta["dropouts_in_file"] > 0
    engine = run["engine_speed_rpm"]
    assert np.nanmin(engine) >= DROPOUT_FRACTION * idle
    assert meta["time_zero_rule"] == "first sample" and meta["window"] is None


@needs_data
def test_tunes_table():
    tunes = read_tunes(DATA / "tunes.csv")
    assert [t["logfile"] for t in tunes] == LOGS
    first = tunes[0]
    assert first["window_ms"] == (28503, 33963)
    assert to_si(first["idle"], "angular_speed") * 60 / (2 * math.pi) == pytest.approx(1980)
    assert to_si(first["k_p"], "stiffness") == pytest.approx(60 * 175.1268, rel=1e-4)
    assert to_si(first["m_fly"], "mass") == pytest.approx(0.536)
    assert to_si(first["theta_helix"], "angle") == pytest.approx(math.radians(38))
    assert to_si(first["kappa_s"], "torsion_stiffness") > 0
    assert first["pretension"] == 6 and first["pretension_twist"] == "60 deg"
    assert Path(first["path"]) == DATA / LOGS[0]
    assert read_tunes(DATA) == tunes  # the folder works too


@needs_data
def test_calibration_windows_start_at_launch(calibration):
    assert [tune["logfile"] for _, tune in calibration] == LOGS
    for run, tune in calibration:
        t = run["time_s"]
        engine, wheel = run["engine_speed_rpm"], run["wheel_speed_rpm"]
        idle = IDLE_RPM[tune["logfile"]]
        # a 4.9-5.9 s launch window (tunes.csv) on a uniform 100 Hz grid, NaN-free after gap
        # handling
        assert 4.8 <= t[-1] <= 5.9
        assert np.allclose(np.diff(t), 0.01)
        assert t[0] == 0.0
        assert np.all(np.isfinite(engine)) and np.all(np.isfinite(wheel))
        assert run.meta["gaps_nan"] == {"engine_speed": [], "wheel_speed": []}
        # time 0 at the launch: engine at idle, wheels still, within 40 ms of the table window
        assert abs(run.meta["time_zero"] - tune["t_start"]) <= 40
        assert abs(engine[0] - idle) <= 100.0
        assert wheel[0] < 5.0
        assert engine[30] > 2300.0  # 0.3 s later the engine is well up
        assert "launch" in run.meta["time_zero_rule"]
        assert run.summary["engine_speed_at_zero_rpm"] == engine[0]


@needs_data
def test_window_without_launch_shift():
    run = read_terps_log(DATA / LOGS[2], window=(14223, 19743), start_at_throttle=False)
    assert run.meta["time_zero"] == 14223
    assert run["time_s"][-1] == pytest.approx(5.52)
    assert run.meta["time_zero_rule"] == "window start"


@needs_data
def test_unknown_channel_names_the_file():
    with pytest.raises(SetupError) as info:
        read_terps_log(DATA / LOGS[0], engine="RPM9")
    assert "RPM9" in str(info.value) and LOGS[0] in str(info.value)


# --- a synthetic terps-format file ------------------------------------------------------------

HEADER = ('"Interval"|"ms"|0|0|1,"AccelX"|"G"|-3.0|3.0|200,"RPM2"|"rpm"|0|8000|50,'
          '"RPM3"|"rpm"|0|8000|50')


def _terps_file(tmp_path, engine, wheel, name="synthetic.log", gap=None):
    """Rows every 2 ms; RPM channels every 20 ms; ``gap=(t0, t1)`` ms without RPM readings."""
    lines = [HEADER]
    for k, ms in enumerate(range(100, 100 + 20 * len(engine), 2)):
        sample = (ms - 100) % 20 == 0 and not (gap and gap[0] <= ms < gap[1])
        i = (ms - 100) // 20
        rpm = f"{wheel[i]:g},{engine[i]:g}" if sample else ","
        lines.append(f"{ms},{0.01 * (k % 5):.2f},{rpm}")
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_synthetic_terps_log_dropouts_gap_and_launch(tmp_path):
    n = 200  # 4 s at 50 Hz
    t = np.arange(n) * 0.02
    engine = np.where(t < 1.0, 2000.0, np.minimum(2000.0 + 2000.0 * (t - 1.0), 3600.0))
    wheel = np.where(t < 1.3, 0.0, 100.0 * (t - 1.3))
    engine[20] = 1000.0  # drop-out below the floor (0.85 x idle = 1700 rpm)
    engine[120] = 1800.0  # a missed-pulse halving at 3600 rpm: above the floor
    path = _terps_file(tmp_path, engine, wheel, gap=(2600, 3000))
    run = read_terps_log(path, idle_rpm=2000.0)
    assert run.meta["dropouts_in_file"] == 2
    assert run.meta["dropouts_removed"] == 1  # the one before the launch is cut away
    assert run.meta["idle_source"] == "argument"
    # the ramp starts at t = 1.0 s (Interval 1100 ms); the trigger is 2320 rpm at 1.16 s and
    # time 0 the last reading within 100 rpm of idle: 2080 rpm at 1.04 s (1140 ms)
    assert run.meta["time_zero"] == 1140.0
    assert run["engine_speed_rpm"][0] == 2080.0
    # the 0.42 s gap (2580 -> 3000 ms) stays NaN on the grid and is reported; the 20 ms
    # steps between RPM samples are bridged
    for key in ("engine_speed", "wheel_speed"):
        assert run.meta["gaps_nan"][key] == [[pytest.approx(1.45), pytest.approx(1.85)]]
    assert np.isnan(run["wheel_speed_rpm"][145:186]).all()
    assert np.isfinite(run["wheel_speed_rpm"][:145]).all()
    engine_out = run["engine_speed_rpm"]
    assert np.nanmin(engine_out) >= 2080.0  # both drop-outs gone
    assert np.nanmax(engine_out) == 3600.0


def test_idle_estimated_without_tunes(tmp_path):
    engine = np.r_[np.full(100, 1920.0), np.full(50, 2040.0), np.full(100, 2900.0)]
    path = _terps_file(tmp_path, engine, np.zeros(engine.size))
    run = read_terps_log(path)
    assert run.meta["idle_source"] == "most frequent reading"
    assert run.meta["idle_rpm"] == 1920.0


def test_terps_text_in_numbers(tmp_path):
    path = _terps_file(tmp_path, np.full(20, 2000.0), np.zeros(20))
    text = path.read_text().replace("\n140,0.00,0,2000\n", "\n140,0.00,0,abc\n")
    path.write_text(text)
    with pytest.raises(SetupError) as info:
        read_terps_log(path, idle_rpm=2000.0)
    message = str(info.value)
    assert "synthetic.log" in message and "RPM3" in message and "'abc'" in message


def test_terps_bad_header(tmp_path):
    path = tmp_path / "bad.log"
    path.write_text('"Interval"|"ms",RPM3\n1,2\n')
    with pytest.raises(SetupError, match="header"):
        read_terps_log(path)


# --- generic CSV -----------------------------------------------------------------------------

def _write(tmp_path, text, name="run.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_csv_with_mapping_and_units(tmp_path):
    rows = ["t,rpm_e,rpm_w,gps,tps"]
    for k in range(101):  # 0..1000 ms every 10 ms
        wheel = "" if k % 2 else f"{2 * k}"  # wheel logged at half the rate
        rows.append(f"{10 * k},{2000 + 10 * k},{wheel},{0.1 * k:.1f},{min(k, 100)}")
    path = _write(tmp_path, "\n".join(rows) + "\n")
    mapping = {"time": "t", "engine_speed": "rpm_e", "wheel_speed": "rpm_w",
               "vehicle_speed": "gps", "throttle": "tps"}
    units = {"time": "ms", "engine_speed": "rpm", "wheel_speed": "rpm", "vehicle_speed": "mph",
             "throttle": "%"}
    run = read_csv_log(path, mapping, units=units, grid_hz=100.0)
    assert run["time_s"][-1] == pytest.approx(1.0)
    assert run["engine_speed_rpm"][50] == pytest.approx(2500.0)
    assert run["wheel_speed_rpm"][51] == pytest.approx(102.0)  # interpolated, 20 ms gaps
    assert run["vehicle_speed_mps"][100] == pytest.approx(10.0 * 0.44704)
    assert run["throttle"][100] == pytest.approx(1.0)
    assert run.meta["channels"]["wheel_speed"]["measured_rate_hz"] == pytest.approx(50.0)
    window = read_csv_log(path, mapping, units=units, window=(200, 700))
    assert window["time_s"][-1] == pytest.approx(0.5)
    assert window["engine_speed_rpm"][0] == pytest.approx(2200.0)
    assert window.meta["time_zero"] == 200.0


def test_csv_units_from_header(tmp_path):
    rows = ["t_ms,rpm_e [rpm],wheel (rad/s),speed_kph"]
    rows += [f"{100 * k},{2000 + k},{k * 2 * math.pi / 60},{3.6 * k}" for k in range(11)]
    path = _write(tmp_path, "\n".join(rows))
    run = read_csv_log(path, {"time": "t", "engine_speed": "rpm_e", "wheel_speed": "wheel",
                              "vehicle_speed": "speed"}, grid_hz=10.0)
    assert run["time_s"][-1] == pytest.approx(1.0)
    assert run["engine_speed_rpm"][10] == pytest.approx(2010.0)
    assert run["wheel_speed_rpm"][10] == pytest.approx(10.0)
    assert run["vehicle_speed_mps"][10] == pytest.approx(10.0)
    assert run.meta["channels"]["engine_speed"]["unit"] == "rpm"
    assert "secondary_speed_rpm" not in run.columns


def test_csv_long_gap_stays_nan(tmp_path):
    times = [0, 10, 20, 30, 40, 350, 360, 370]
    path = _write(tmp_path, "t_ms,e_rpm\n" + "\n".join(f"{t},{2000 + t}" for t in times))
    run = read_csv_log(path, {"time": "t", "engine_speed": "e"})
    engine = run["engine_speed_rpm"]
    assert np.isnan(engine[5:35]).all() and np.isfinite(engine[:5]).all()
    assert run.meta["gaps_nan"]["engine_speed"] == [[pytest.approx(0.05), pytest.approx(0.34)]]


@pytest.mark.parametrize("body, column, value", [
    ("t_ms,rpm_e\n0,2000\n10,2010\n", "rpm_w", None),  # missing column
    ("t_ms,rpm_e,rpm_w\n0,2000,0\n10,fast,0\n", "rpm_e", "'fast'"),  # text in numbers
    ("t_ms,rpm_e,rpm_w\n0,2000,0\n20,2010,0\n10,2020,0\n", "t_ms", "10"),  # decreasing time
    ("t_ms,rpm_e,rpm_w\n0,2000,0\n,2010,0\n", "t_ms", None),  # blank time
])
def test_csv_bad_files_raise_setup_error(tmp_path, body, column, value):
    path = _write(tmp_path, body, name="bad-log.csv")
    with pytest.raises(SetupError) as info:
        read_csv_log(path, {"time": "t", "engine_speed": "rpm_e", "wheel_speed": "rpm_w"},
                     units={"engine_speed": "rpm", "wheel_speed": "rpm"})
    message = str(info.value)
    assert "bad-log.csv" in message and column in message
    assert info.value.file == str(path) and info.value.key == column
    if value is not None:
        assert value in message


def test_csv_missing_unit_and_wrong_unit(tmp_path):
    path = _write(tmp_path, "t_ms,rpm_e\n0,2000\n10,2010\n")
    with pytest.raises(SetupError, match="no unit for column 'rpm_e'"):
        read_csv_log(path, {"time": "t", "engine_speed": "rpm_e"})
    with pytest.raises(SetupError, match="rpm_e"):
        read_csv_log(path, {"time": "t", "engine_speed": "rpm_e"}, units={"engine_speed": "mph"})
    with pytest.raises(SetupError, match="mapping"):
        read_csv_log(path, {"engine_speed": "rpm_e"})
    with pytest.raises(SetupError, match="window"):
        read_csv_log(path, {"time": "t", "engine_speed": "rpm_e"}, units={"engine_speed": "rpm"},
                     window=(50, 10))
    with pytest.raises(SetupError, match="no-such.csv"):
        read_csv_log(tmp_path / "no-such.csv", {"time": "t", "engine_speed": "rpm_e"})


def test_log_run_serialises(tmp_path):
    rows = ["t_ms,rpm_e [rpm]"] + [f"{10 * k},{2000 + k}" for k in range(20)]
    path = _write(tmp_path, "\n".join(rows))
    run = read_csv_log(path, {"time": "t", "engine_speed": "rpm_e"})
    document = json.loads(run.to_json(include_columns=False))
    assert document["meta"]["channels"]["engine_speed"]["name"] == "rpm_e [rpm]"
    run.to_csv(tmp_path / "out.csv")
    assert (tmp_path / "out.csv").read_text().splitlines()[0] == "time_s,engine_speed_rpm"
    assert list(run.to_dataframe().columns) == ["time_s", "engine_speed_rpm"]


@needs_data
def test_cli_log_metrics(capsys):
    import json

    from cvtlab.cli.main import main

    log = DATA / "8-6-24-tune1-3.log"
    assert main(["log-metrics", str(log), "--ratio-range", "3.9,0.82", "--json"]) == 0
    metrics = json.loads(capsys.readouterr().out)[str(log)]
    # validation/terps-2024/README.md: holds about 3000 rpm; belt grabs near 2600-2700
    assert metrics["held_shift_speed_rpm"] == pytest.approx(3000, abs=100)
    assert metrics["launch_speed_rpm"] == pytest.approx(2650, abs=150)
    assert main(["log-metrics", str(DATA / "no-such.log")]) == 2
    assert main(["log-metrics", str(log), "--window", "1,2,3"]) == 2
