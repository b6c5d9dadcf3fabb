"""Calibration (cvtlab.tuning): recovery of known parameters, the shipped calibrated car,
predictions for other tunes, the written record, and the command.

References:
- A simulated "log" with known parameters and added noise (seeded) is the independent truth
  for the recovery test; the tolerance is 3 standard errors and 5 % of the true value.
- <repo>/../shared/validation/terps-2024 (bundled as cvtlab.examples.example_logs()): nine
  measured runs of two tunes; issue 10's targets on each tune's mean over its runs: every
  CVT-ratio bin within 60 rpm, held shift (ratio 1-3)
  within 40 rpm, time to 300 wheel rpm from the first movement within 0.1 s and slower for
  the 28 deg tune, launch rpm within 100 rpm.
- Tuner's expectations (issue 5, validation README): a lower helix angle raises the held rpm,
  more torsion preload raises it.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import cvtlab
from cvtlab.cli.main import main
from cvtlab.constants import RPM
from cvtlab.errors import SetupError
from cvtlab.examples import example_logs
from cvtlab.io.logs import calibration_logs
from cvtlab.metrics import run_metrics
from cvtlab.tuning.calibrate import LoggedRun, calibrate, calibrated_setup, tune_overrides

from shared_data import HAS_TERPS_FULL, TERPS_FULL


def _metrics(setup, run):
    return run_metrics(run, reduction=setup.driveline.reduction, ratio_range=(
        setup.ratio_range.low_ratio, setup.ratio_range.high_ratio))


@pytest.fixture(scope="module")
def measured():
    return calibration_logs(example_logs())


def _synthetic_log(setup, seed, duration=5.0, noise=True):
    """A launch of ``setup`` sampled like a logger at 100 Hz, with rpm noise (seeded)."""
    run = cvtlab.simulate(setup, "launch", duration=duration)
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 0.01)
    engine = np.interp(t, run["time_s"], run["engine_speed_rpm"])
    wheel = np.interp(t, run["time_s"], run["wheel_speed_rpm"])
    if noise:
        engine = engine + rng.normal(0, 20, t.size)
        wheel = np.maximum(wheel + rng.normal(0, 3, t.size), 0.0)
    return {"time_s": t, "engine_speed_rpm": engine, "wheel_speed_rpm": wheel}


@pytest.mark.parametrize("noise, tolerance", [(False, 1e-4), (True, 0.05)])
def test_calibration_recovers_known_parameters_from_a_simulated_log(noise, tolerance):
    # Noise-free, the fit must return the truth (to the optimizer's xtol); with 20 rpm / 3 rpm
    # of noise on 100 Hz samples within 5 %. The misfit is the traces and the held median,
    # which noise does not bias (threshold times are biased: the wheels "start to turn"
    # early in noise, which the Jacobian's error bars do not include).
    truth = {"belt.friction": 0.7, "vehicle.rolling_resistance": 0.04}
    true_setup = cvtlab.example("baja-gx9-ch440", [f"{k}={v}" for k, v in truth.items()])
    logs = [(_synthetic_log(true_setup, seed, noise=noise), []) for seed in (1, 2)]
    start = cvtlab.example("baja-gx9-ch440", ["belt.friction=0.5",
                                              "vehicle.rolling_resistance=0.02"])
    result = calibrate(start, logs, list(truth), residuals=("traces", "held"))
    for k, key in enumerate(truth):
        fitted, error = result["fitted"][k], result["std_error"][k]
        print(f"\nnoise {noise}, {key}: true {truth[key]}, fitted {fitted:.6g} +- {error:.2g}")
        assert fitted == pytest.approx(truth[key], rel=tolerance)
        assert np.isfinite(error) and error >= 0
    assert result.summary["cost"] < result.summary["initial_cost"]
    corr = np.array(result.meta["correlation"])
    assert corr.shape == (2, 2) and corr[0, 0] == pytest.approx(1.0)
    assert result.setup.belt.friction == pytest.approx(result["fitted"][0])


TWO_TUNES = {"38 deg / hole 6": ["secondary.helix_angle=38 deg",
                                   "secondary.torsion_preload_hole=6"],
             "28 deg / hole 4": ["secondary.helix_angle=28 deg",
                                 "secondary.torsion_preload_hole=4"]}


def _two_tune_runs(truth_text, noise):
    runs = []
    for n, (label, tune) in enumerate(TWO_TUNES.items()):
        for k, idle in enumerate((1980, 2100)):
            overrides = [*tune, f"engine.idle_speed={idle} rpm"]
            true_setup = cvtlab.example("baja-gx9-ch440", overrides + truth_text)
            log = _synthetic_log(true_setup, 10 * n + k, duration=6.0, noise=noise)
            runs.append(LoggedRun(log, f"{label} idle {idle}", overrides, label))
    return runs


#: noise-free relative tolerance of a recovered parameter (the fit ends at ~1e-5 of it)
EXACT_RECOVERY = 1e-3


def test_two_tune_fit_recovers_shift_rate_and_governor():
    # Issue 10: known shift-rate (sheave damping) and governor parameters, two tunes, two
    # noisy 100 Hz "logs" each at two idles, fitted back with the default misfit (shape
    # bins per tune, held, t300, launch). Tolerance: 15 % of the truth for the governor band,
    # 20 % for the damping: the logger noise biases the threshold metrics t300 and launch,
    # which the linearised errors do not include, and with the shipped governor lag that
    # bias moves the damping by +4 to +16 % (three noise seeds; +16 % on this one, 2.6
    # standard errors), the band by -1 to +3 %. Without noise the fit recovers both, and
    # the lag, exactly (next test).
    truth = {"primary.sheave_damping": 14000.0, "engine.governor_band": 600 * RPM}
    tolerance = {"primary.sheave_damping": 0.20, "engine.governor_band": 0.15}
    runs = _two_tune_runs(["primary.sheave_damping=14000 N*s/m",
                           "engine.governor_band=600 rpm"], noise=True)
    start = cvtlab.example("baja-gx9-ch440", ["primary.sheave_damping=5000 N*s/m",
                                              "engine.governor_band=900 rpm"])
    result = calibrate(start, runs, list(truth))
    for k, key in enumerate(truth):
        fitted, error = result["fitted"][k], result["std_error"][k]
        print(f"\n{key}: true {truth[key]:.6g}, fitted {fitted:.6g} +- {error:.3g} "
              f"({result.summary[key + '_status']})")
        assert fitted == pytest.approx(truth[key], rel=tolerance[key])
        assert 0 < error < 0.1 * truth[key]  # reported, small and finite
    assert [row["tune"] for row in result.summary["per_tune"]] == list(TWO_TUNES)


def test_noise_free_two_tune_fit_recovers_the_governor_lag_exactly():
    # The governor's time constant is pinned by the two tunes' shape bins, held, t300 and
    # launch: from noise-free "logs" of a known lag, damping and band, a start 1/3 off in
    # the lag and far off in the others is fitted back to EXACT_RECOVERY.
    truth = {"primary.sheave_damping": 14000.0, "engine.governor_band": 600 * RPM,
             "engine.governor_time_constant": 0.15}
    runs = _two_tune_runs(["primary.sheave_damping=14000 N*s/m", "engine.governor_band=600 rpm",
                           "engine.governor_time_constant=0.15 s"], noise=False)
    start = cvtlab.example("baja-gx9-ch440", ["primary.sheave_damping=5000 N*s/m",
                                              "engine.governor_band=900 rpm",
                                              "engine.governor_time_constant=0.1 s"])
    result = calibrate(start, runs, list(truth))
    for k, key in enumerate(truth):
        assert result["fitted"][k] == pytest.approx(truth[key], rel=EXACT_RECOVERY), key


def test_calibration_errors():
    setup = cvtlab.example("baja-gx9-ch440")
    log = _synthetic_log(setup, 0, duration=2.0)
    with pytest.raises(SetupError, match="fittable"):
        calibrate(setup, [(log, [])], ["secondary.helix_angle"])  # a tune, never fitted
    with pytest.raises(SetupError, match="outside the bounds"):
        calibrate(setup, [(log, [])], ["belt.friction"], bounds={"belt.friction": (0.2, 0.5)})
    with pytest.raises(SetupError, match="low < high"):
        calibrate(setup, [(log, [])], ["belt.friction"], bounds={"belt.friction": (0.9, 0.2)})
    with pytest.raises(SetupError, match="at least one log"):
        calibrate(setup, [], ["belt.friction"])
    with pytest.raises(SetupError):
        calibrate(setup, [(log, [])], [])


#: issue 10's targets on the per-tune means over runs (each run at its own idle)
BIN_TOLERANCE_RPM = 60.0
HELD_1_3_TOLERANCE_RPM = 40.0
T300_MOVE_TOLERANCE_S = 0.1
LAUNCH_MEAN_TOLERANCE_RPM = 100.0


@pytest.fixture(scope="module")
def shipped_against_logs(measured):
    from cvtlab.tuning.calibrate import tune_label
    from cvtlab.tuning.residuals import LoggedRun, metrics_of, tune_groups, tune_means

    setup = cvtlab.example("baja-gx9-ch440")
    runs, sims = [], []
    for log, tune in measured:
        overrides = tune_overrides(tune, setup)
        tuned = cvtlab.example("baja-gx9-ch440", overrides)
        sims.append(cvtlab.simulate(tuned, "launch",
                                    duration=float(np.nanmax(log["time_s"]))))
        runs.append(LoggedRun(log, tune["logfile"], overrides, tune_label(tune)))
    groups = tune_groups(runs)
    model = tune_means([metrics_of(s, setup) for s in sims], groups)
    logs = tune_means([metrics_of(r.log, setup) for r in runs], groups)
    return setup, groups, model, logs


def test_shipped_example_meets_the_shape_targets_on_both_tunes(shipped_against_logs):
    from cvtlab.metrics import ratio_bin_keys

    setup, groups, model, logs = shipped_against_logs
    assert len(setup.calibration["logs"]) == 9 and len(groups) == 2
    assert setup.calibration["parameters"]  # it carries its covariance (prediction bands)
    for tune in groups:
        diffs = [model[tune][k] - logs[tune][k] for k in ratio_bin_keys()]
        print(f"\n{tune}: bins model - logs " + " ".join(f"{d:+.0f}" for d in diffs))
        assert max(abs(d) for d in diffs) < BIN_TOLERANCE_RPM
        for key, tolerance in (("held_shift_1_3_speed_rpm", HELD_1_3_TOLERANCE_RPM),
                               ("time_to_300_wheel_rpm_from_move_s", T300_MOVE_TOLERANCE_S),
                               ("launch_speed_rpm", LAUNCH_MEAN_TOLERANCE_RPM)):
            print(f"  {key}: model {model[tune][key]:.4g}, logs {logs[tune][key]:.4g}")
            assert abs(model[tune][key] - logs[tune][key]) < tolerance
    slow, fast = "28 deg / hole 4", "38 deg / hole 6"
    key = "time_to_300_wheel_rpm_from_move_s"
    assert logs[slow][key] > logs[fast][key] and model[slow][key] > model[fast][key]


def test_tune_changes_predict_the_direction_a_tuner_expects():
    held = {}
    print()
    for helix, hole in ((28, 4), (28, 6), (38, 4), (38, 6)):
        setup = cvtlab.example("baja-gx9-ch440", [f"secondary.helix_angle={helix} deg",
                                                  f"secondary.torsion_preload_hole={hole}"])
        m = _metrics(setup, cvtlab.simulate(setup, "launch", duration=6.0))
        held[helix, hole] = m["held_shift_speed_rpm"]
        print(f"helix {helix} deg, hole {hole}: held {m['held_shift_speed_rpm']:.0f} rpm, "
              f"300 wheel rpm at {m['time_to_300_wheel_rpm_s']:.2f} s")
    assert held[28, 4] > held[38, 4] and held[28, 6] > held[38, 6]  # lower helix: higher
    assert held[28, 6] > held[28, 4] and held[38, 6] > held[38, 4]  # more preload: higher


@pytest.mark.skipif(not HAS_TERPS_FULL, reason="full validation logs not available")
def test_bundled_trimmed_logs_measure_like_the_full_files(measured):
    full = calibration_logs(TERPS_FULL)
    setup = cvtlab.example("baja-gx9-ch440")
    for (trimmed, _), (original, _) in zip(measured, full, strict=True):
        a, b = _metrics(setup, trimmed), _metrics(setup, original)
        for key in ("launch_speed_rpm", "held_shift_speed_rpm", "time_to_300_wheel_rpm_s"):
            assert a[key] == b[key]


def test_calibrated_setup_records_the_fit_and_round_trips(tmp_path):
    setup = cvtlab.example("baja-gx9-ch440")
    log = _synthetic_log(setup, 3, duration=3.0)
    result = calibrate(setup, [LoggedRun(log, "synthetic.log", [])], ["belt.friction"],
                       max_evaluations=10)
    record = calibrated_setup(result, date="2026-12-15")
    assert record.calibration["logs"] == ["synthetic.log"]
    assert record.calibration["fitted"][0].startswith("belt.friction = ")
    assert "synthetic.log" in record.annotations["belt.friction"]["source"]
    target = tmp_path / "calibrated.toml"
    cvtlab.save_setup(record, target)
    again = cvtlab.load_setup(target)
    assert again.calibration == record.calibration
    assert again.belt.friction == pytest.approx(record.belt.friction, rel=1e-12)
    text = target.read_text()
    bad = text.replace('[calibration]\n', '[calibration]\nresidual_rms = 0.2\n')
    (tmp_path / "bad.toml").write_text(bad)
    with pytest.raises(SetupError, match="residual_rms"):
        cvtlab.load_setup(tmp_path / "bad.toml")
    bad = text.replace('[calibration]\n', '[calibration]\nnote = 3\n')
    (tmp_path / "bad.toml").write_text(bad)
    with pytest.raises(SetupError, match="calibration.note"):
        cvtlab.load_setup(tmp_path / "bad.toml")


def test_calibrate_command_writes_the_setup_and_the_plot(tmp_path, capsys):
    assert main(["example-logs", "-o", str(tmp_path / "logs")]) == 0
    logs = sorted(str(p) for p in (tmp_path / "logs").glob("*.log"))
    assert len(logs) == 9 and (tmp_path / "logs" / "tunes.csv").is_file()
    capsys.readouterr()
    out, plot = tmp_path / "cal.toml", tmp_path / "cal.png"
    assert main(["calibrate", "baja-gx9-ch440", logs[0], "--fit",
                 "vehicle.rolling_resistance", "--max-evaluations", "8", "-o", str(out),
                 "--plot", str(plot), "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["calibration"]["logs"] == [Path(logs[0]).name]
    written = tomllib.loads(out.read_text())
    assert "vehicle.rolling_resistance" in written["calibration"]["fitted"][0]
    assert cvtlab.load_setup(out).calibration == written["calibration"]
    assert plot.stat().st_size > 10_000


@pytest.mark.parametrize("arguments, message", [
    (["--fit", "secondary.helix_angle"], "--fit"),
    (["--fit", "belt.friction", "--bounds", "belt.friction=0.2"], "--bounds"),
    (["--fit", "primary.deadzone", "--bounds", "primary.deadzone=0 kg,6 mm"], "deadzone"),
    (["--fit", "belt.friction", "-o", "out.txt"], "--output"),
])
def test_calibrate_command_errors_exit_2(arguments, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    log = str(example_logs() / "8-6-24-tune1-2.log")
    output = [] if "-o" in arguments else ["-o", "out.toml"]
    assert main(["calibrate", "baja-gx9-ch440", log, *arguments, *output]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out.toml").exists()


def test_unit_helpers():
    from cvtlab.tuning.parameters import PARAMETERS

    deadzone = PARAMETERS["primary.deadzone"]
    assert deadzone.display(2.5e-3) == pytest.approx(2.5)
    assert deadzone.text(2.5e-3) == "2.5 mm"
    assert PARAMETERS["belt.friction"].text(0.9) == "0.9"
    assert math.isclose(PARAMETERS["primary.sheave_friction"].display(4.4482216152605), 1.0)
