"""The tune sheet: the tune as written, predictions, logs, calibration, changes; HTML and PDF;
``cvtlab report``."""

from __future__ import annotations

import re
import sys

import pytest

import cvtlab
from cvtlab.cli.main import main
from cvtlab.examples import example_logs
from cvtlab.report import build_sheet, sheet_html, write_sheet
from cvtlab.report.sheet import prediction_bands, setup_field_changes
from cvtlab.report.tune import field_text, tune_rows
from cvtlab.summary_text import format_value

pytest.importorskip("matplotlib")

LOG = example_logs() / "8-6-24-tune1-2.log"
TUNE4 = ["secondary.helix_angle=28 deg", "secondary.torsion_preload_hole=4"]


@pytest.fixture(scope="module")
def baja():
    return cvtlab.example("baja-gx9-ch440")


@pytest.fixture(scope="module")
def full_sheet(baja):
    """The calibrated Baja car, one log laid over it, tune 4 as the previous tune."""
    return build_sheet(baja, logs=[cvtlab.read_log(LOG)], log_labels=[LOG.name],
                       previous=cvtlab.override_setup(baja, TUNE4), previous_label="tune 4")


def _rows(rows):
    return {f"{row.part} {row.item}": row for row in rows}


def test_tune_rows_read_like_a_tuner_writes_them(baja):
    rows = _rows(tune_rows(baja))
    assert rows["primary flyweights"].value == "4 x 134 g (536 g in all)"
    assert rows["primary spring"].value == "orange, 60 lbf/in"
    assert "gaged-orange" in rows["primary spring"].note
    assert rows["secondary helix"].value == "38 deg"
    twist = field_text(baja, "secondary.torsion_preload")
    assert rows["secondary torsion preload"].value == f"hole 6 ({twist} twist)"
    pitch = field_text(baja, "secondary.torsion_hole_pitch")
    assert rows["secondary torsion preload"].note == f"(hole - 3.5) x {pitch}; pitch calibrated"
    assert rows["primary dead zone"].note == "calibrated"
    assert rows["belt length"].note == "estimated"


def test_no_colour_without_a_matching_catalogue_part_no_hole_without_one(baja):
    thesis = _rows(tune_rows(cvtlab.example("thesis-arctic-cat-2004")))
    spring = thesis["primary spring"]
    assert spring.value == "160 lbf/in" and spring.note == "estimated"
    assert thesis["secondary torsion preload"].value == "120 deg"
    twisted = _rows(tune_rows(cvtlab.override_setup(baja, ["secondary.torsion_preload=50 deg"])))
    assert twisted["secondary torsion preload"].value == "50 deg"  # a twist replaces the hole
    hole4 = _rows(tune_rows(cvtlab.override_setup(baja, TUNE4)))
    assert hole4["secondary torsion preload"].value.startswith("hole 4 (")
    softer = _rows(tune_rows(cvtlab.override_setup(baja, ["primary.spring_rate=61 lbf/in"])))
    assert softer["primary spring"].value == "61 lbf/in"


def test_multi_angle_helix_is_written_as_tuners_name_it(baja):
    progressive = cvtlab.override_setup(baja, [(
        "secondary.helix_segments", [{"angle": "40 deg", "until": "10 mm"}, {"angle": "36 deg"}])])
    assert _rows(tune_rows(progressive))["secondary helix"].value == "40-36 deg (changes at 10 mm)"


def test_predictions_are_the_facade_summaries(baja, full_sheet):
    predicted = next(s for s in full_sheet.sections if s.title == "Predicted")
    curve = dict((row[0], row[1]) for row in predicted.tables[0].rows)
    summary = cvtlab.shift_curve(baja).summary
    assert curve["held shift speed"] == format_value("held_shift_speed_rpm",
                                                     summary["held_shift_speed_rpm"])
    assert curve["top speed"] == format_value("top_vehicle_speed_mps",
                                              summary["top_vehicle_speed_mps"])
    launch = dict((row[0], row[1]) for row in predicted.tables[1].rows)
    assert launch["0 - 10 m/s (22 mph)"] == format_value(
        "time_to_10_mps_s", cvtlab.simulate(baja, "launch").summary["time_to_10_mps_s"])
    assert "30 s" in predicted.tables[1].title


def test_bands_from_the_calibration_covariance(baja, full_sheet):
    import dataclasses

    from cvtlab.summary_text import format_value as shown

    predicted = next(s for s in full_sheet.sections if s.title == "Predicted")
    assert predicted.tables[0].columns == ("prediction", "value", "± 1 s.e. (calibration)")
    assert "covariance of" in predicted.paragraphs[0]
    band = cvtlab.prediction_bands(baja)["held_shift_speed_rpm"]
    held = {row[0]: row for row in predicted.tables[0].rows}["held shift speed"]
    assert held[1:] == (shown("held_shift_speed_rpm", band.value),
                        "± " + shown("held_shift_speed_rpm", band.standard_error))
    launch = {row[0]: row for row in predicted.tables[1].rows}
    assert launch["0 - 10 m/s (22 mph)"][2].startswith("± ")
    no_covariance = dataclasses.replace(baja, calibration={"method": "by hand"})
    assert prediction_bands(no_covariance) == (None, prediction_bands(no_covariance)[1])
    assert "has no covariance" in prediction_bands(no_covariance)[1]


def test_no_bands_without_a_calibration_or_the_bands_module(baja, monkeypatch):
    bands, line = prediction_bands(cvtlab.example("thesis-arctic-cat-2004"))
    assert bands is None and "no [calibration] record" in line
    sheet = build_sheet(cvtlab.example("peer-reference-b"))
    predicted = next(s for s in sheet.sections if s.title == "Predicted")
    assert predicted.tables[0].columns == ("prediction", "value")
    monkeypatch.setitem(sys.modules, "cvtlab.tuning.bands", None)  # the import fails
    bands, line = prediction_bands(baja)
    assert bands is None and "not available" in line


def test_logs_are_measured_like_the_run(full_sheet):
    logged = next(s for s in full_sheet.sections if s.title == "Logged runs")
    table = logged.tables[0]
    assert table.columns == ("metric", "simulated", LOG.name)
    held = next(row for row in table.rows if row[0].startswith("held shift"))
    assert held[2] == "2970 rpm"  # the README's measured held rpm of this log


def test_calibration_record_and_its_absence(full_sheet):
    calibration = next(s for s in full_sheet.sections if s.title == "Calibration")
    keys = [row[0] for row in calibration.tables[0].rows if row[0]]
    assert keys[:3] == ["method", "date", "fitted"]
    assert any("primary.deadzone" in row[1] for row in calibration.tables[0].rows)
    thesis = build_sheet(cvtlab.example("thesis-arctic-cat-2004"))
    text = next(s for s in thesis.sections if s.title == "Calibration").paragraphs[0]
    assert re.search(r"Not calibrated.*\(\d+ of them marked estimated\)", text)


def test_changes_from_the_previous_tune(baja, full_sheet):
    changes = next(s for s in full_sheet.sections if s.title.startswith("Changes"))
    fields = {row[0]: row[1:] for row in changes.tables[0].rows}
    assert fields == {"secondary.torsion_preload_hole": ("4", "6", "+2"),
                      "secondary.helix_angle": ("28 deg", "38 deg", "+10 deg")}
    predictions = {row[0]: row for row in changes.tables[1].rows}
    assert predictions["held shift speed"][3].startswith("-")  # steeper helix: lower rpm
    assert setup_field_changes(baja, baja) == []


def test_html_is_one_self_contained_page(full_sheet):
    text = sheet_html(full_sheet)
    assert text.count("<svg") == 2 and "orange, 60 lbf/in" in text
    assert "<script" not in text and "<link" not in text and "<img" not in text
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", text)
    assert "@import" not in text and not re.search(r"url\((?!#)", text)  # only #ids


def test_pdf_has_the_text_pages_and_one_page_per_figure(full_sheet, tmp_path):
    path = write_sheet(full_sheet, tmp_path / "sheet.pdf")
    data = path.read_bytes()
    assert data.startswith(b"%PDF") and data.rstrip().endswith(b"%%EOF")
    pages = len(re.findall(rb"/Type\s*/Page[^s]", data))
    assert pages >= 3  # at least one text page and the two figures
    assert [p.name for p in tmp_path.iterdir()] == ["sheet.pdf"]  # no temporary left


def test_cli_writes_the_sheet(tmp_path, capsys):
    previous = tmp_path / "tune4.toml"
    cvtlab.save_setup(cvtlab.example("baja-gx9-ch440", TUNE4), previous)
    out = tmp_path / "sheet.html"
    assert main(["report", "baja-gx9-ch440", "--log", str(LOG), "--previous", str(previous),
                 "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "tune4.toml -&gt; this tune" in text and LOG.name in text
    assert f"wrote {out}" in capsys.readouterr().out


@pytest.mark.parametrize("arguments, message", [
    (["-o", "{tmp}/sheet.txt"], "expected a file ending in .html or .pdf"),
    (["-o", "{tmp}/missing/sheet.html"], "does not exist"),
    (["--log", "{tmp}/nothing.log", "-o", "{tmp}/sheet.html"], "log file not found"),
    (["--set", "secondary.helix_angle=38", "-o", "{tmp}/sheet.html"], "secondary.helix_angle"),
])
def test_cli_user_mistakes_exit_2_and_write_nothing(tmp_path, capsys, arguments, message):
    arguments = [a.format(tmp=tmp_path) for a in arguments]
    assert main(["report", "baja-gx9-ch440", *arguments]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
