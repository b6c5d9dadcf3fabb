"""The shift-shape commands: log-metrics over several runs beside the model, the rpm-against-
ratio plot, prediction bands on the command line, calibrate's priors."""

from __future__ import annotations

import json

import pytest

from cvtlab.cli.main import main
from cvtlab.examples import example_logs
from cvtlab.metrics import ratio_bin_keys


def test_log_metrics_of_two_tunes_beside_the_model(tmp_path, capsys):
    logs = [str(example_logs() / name) for name in ("8-6-24-tune1-2.log", "8-6-24-tune4-3.log")]
    plot = tmp_path / "shape.png"
    assert main(["log-metrics", *logs, "--model", "baja-gx9-ch440", "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    assert "tune1-2" in out and "tune4-3" in out and out.count("model") >= 2
    assert plot.stat().st_size > 20_000
    assert main(["log-metrics", *logs, "--model", "baja-gx9-ch440", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    for side in ("logs", "model"):
        for metrics in document[side].values():
            assert all(k in metrics for k in ratio_bin_keys())
    # the 28 deg tune holds its engine higher than the 38 deg tune, on the car and in the model
    for side in ("logs", "model"):
        held = [document[side][path]["held_shift_1_3_speed_rpm"] for path in logs]
        assert held[1] > held[0] + 100


def test_bands_on_the_command_line(capsys):
    assert main(["shift-curve", "baja-gx9-ch440", "--bands", "--json"]) == 0
    bands = json.loads(capsys.readouterr().out)["bands"]
    held = bands["held_shift_speed_rpm"]
    assert 0 < held["standard_error"] < 150 and 2800 < held["value"] < 3400
    assert main(["simulate", "baja-gx9-ch440", "--duration", "6 s", "--bands"]) == 0
    out = capsys.readouterr().out
    assert "+- 1 s.e." in out and "ratio 3 to 2.5" in out
    code = main(["simulate", "peer-reference-b", "--duration", "3 s", "--bands"])
    assert code == 2 and "no calibration covariance" in capsys.readouterr().err
    code = main(["simulate", "baja-gx9-ch440", "--bands", "--shift-model", "lag"])
    assert code == 2 and "--bands" in capsys.readouterr().err


@pytest.mark.parametrize("prior, message", [
    ("secondary.torsion_hole_pitch=24 deg", "MEAN+-SIGMA"),
    ("secondary.torsion_hole_pitch=24 deg+-6 kg", "--prior"),
    ("belt.friction=0.9+-0.1", "fitted parameter"),
])
def test_calibrate_prior_errors(prior, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    log = str(example_logs() / "8-6-24-tune1-2.log")
    code = main(["calibrate", "baja-gx9-ch440", log, "--fit", "secondary.torsion_hole_pitch",
                 "--prior", prior, "-o", "out.toml"])
    assert code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "out.toml").exists()
