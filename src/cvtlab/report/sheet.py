"""The content of a tune sheet, apart from how it is drawn (:mod:`.html`, :mod:`.pdf`).

:func:`build_sheet` runs the quasi-static shift curve and a full-throttle launch of the
setup (and of a previous tune, to compare), measures logged runs with the same metrics as a
simulation (:func:`cvtlab.metrics.run_metrics`), and gathers the tune, the predictions, the
calibration record and the changes into :class:`Sheet`: titled sections of text tables and
matplotlib figures. No physics here: the public facade and the existing plots only.

Prediction bands come from the calibration's covariance (:func:`cvtlab.prediction_bands`,
:mod:`cvtlab.tuning.bands`) when the setup's ``[calibration]`` record carries one
(:func:`prediction_bands`); otherwise the sheet shows the values alone and says why. No band
is made up here.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import math
from pathlib import Path

from cvtlab.report.tune import tune_rows
from cvtlab.summary_text import format_value

#: (summary key, label) of the shift-curve predictions.
CURVE_PREDICTIONS = (
    ("engagement_speed_rpm", "clutch engages"),
    ("launch_speed_rpm", "launch (belt slipping until)"),
    ("shift_out_speed_rpm", "shift-out"),
    ("shift_out_vehicle_speed_mps", "shift-out at"),
    ("held_shift_speed_rpm", "held shift speed"),
    ("top_vehicle_speed_mps", "top speed"),
    ("top_speed_engine_rpm", "engine at top speed"),
    ("power_band_share", "share of the run in the power band"),
)
#: (summary key, label) of the launch predictions (time domain, from rest at idle).
LAUNCH_PREDICTIONS = (
    ("engagement_speed_rpm", "clutch engages (launch)"),
    ("lock_up_time_s", "belt locks at"),
    ("held_shift_speed_rpm", "held shift speed (launch)"),
    ("time_to_5_mps_s", "0 - 5 m/s (11 mph)"),
    ("time_to_10_mps_s", "0 - 10 m/s (22 mph)"),
    ("distance_at_2_s_m", "distance at 2 s"),
    ("distance_at_5_s_m", "distance at 5 s"),
    ("slip_energy_j", "belt slip energy"),
)
#: Launch metrics of logs and runs shown side by side (:func:`cvtlab.metrics.run_metrics`).
LOG_METRICS = ("launch_speed_rpm", "move_time_s", "held_shift_speed_rpm",
               "held_shift_1_3_speed_rpm", "time_to_300_wheel_rpm_s", "lowest_ratio",
               "max_engine_speed_rpm")
#: Setup keys a field diff leaves out: provenance text, not the tune.
_PROVENANCE = ("source", "note", "estimated", "description")


@dataclasses.dataclass(frozen=True)
class Table:
    """A text table: a title, column names and rows of text."""

    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""
    numeric: tuple[int, ...] = ()


@dataclasses.dataclass(frozen=True)
class Figure:
    """A matplotlib figure with its title and caption."""

    title: str
    figure: object
    caption: str = ""


@dataclasses.dataclass
class Section:
    """A titled part of the sheet: paragraphs, tables and figures, in that order."""

    title: str
    paragraphs: list[str] = dataclasses.field(default_factory=list)
    tables: list[Table] = dataclasses.field(default_factory=list)
    figures: list[Figure] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Sheet:
    """A whole tune sheet."""

    title: str
    subtitle: str
    generated: str
    sections: list[Section]


def prediction_bands(setup) -> tuple[dict | None, str]:
    """One-standard-error bands of the predictions, from the calibration, and a line saying
    where they come from (or why there are none).

    With a ``[calibration]`` record that carries its covariance (parameters, standard errors,
    correlation: ``cvtlab calibrate`` writes them), :func:`cvtlab.prediction_bands` carries
    it to the shift curve's and the launch's summary metrics (first-order propagation,
    ``2 n + 1`` runs of each for ``n`` fitted parameters). Otherwise: no bands.

    Returns
    -------
    (dict or None, str)
        ``{"curve": {key: Band}, "launch": {key: Band}}`` and the line.
    """
    if not setup.calibration:
        return None, ("no prediction bands: the setup has no [calibration] record (bands "
                      "come from a calibration's covariance)")
    try:
        from cvtlab.tuning.bands import calibration_covariance
    except ImportError:
        return None, "no prediction bands: cvtlab.tuning.bands is not available in this install"
    covariance = calibration_covariance(setup)
    if covariance is None:
        return None, ("no prediction bands: the [calibration] record has no covariance "
                      "(parameters, standard_errors, correlation); calibrate again to add it")
    import cvtlab

    bands = {"curve": cvtlab.prediction_bands(setup),
             "launch": cvtlab.prediction_bands(setup, "launch")}
    return bands, (f"bands: one standard error from the calibration's covariance of "
                   f"{len(covariance.keys)} fitted parameters ({', '.join(covariance.keys)}), "
                   "carried by first-order propagation (cvtlab.prediction_bands): how far the "
                   "calibration alone leaves each prediction uncertain, not the model's error")


def _band_text(key: str, band) -> str:
    if band is None:
        return ""
    spread = format_value(key, band.standard_error)
    return f"± {spread}" if spread else ""


def prediction_rows(summary, keys, bands) -> list[tuple[str, ...]]:
    """``(label, value)`` rows of the ``keys`` in ``summary`` (left out where there is no
    value), with a third column of bands when ``bands`` is a mapping (not None)."""
    rows = []
    for key, label in keys:
        text = format_value(key, summary.get(key))
        if text is None:
            continue
        row = (label, text, _band_text(key, bands.get(key))) if bands is not None \
            else (label, text)
        rows.append(row)
    return rows


def _tune_section(setup) -> Section:
    rows = tuple((r.part, r.item, r.value, r.note) for r in tune_rows(setup))
    return Section("The tune", tables=[Table("as it is on the vehicle",
                                             ("part", "what", "setting", "note"), rows,
                                             numeric=(2,))])


def _predictions_section(setup, curve, launch) -> Section:
    bands, band_line = prediction_bands(setup)
    columns = (("prediction", "value", "± 1 s.e. (calibration)") if bands is not None
               else ("prediction", "value"))
    curve_rows = prediction_rows(curve.summary, CURVE_PREDICTIONS,
                                 None if bands is None else bands["curve"])
    launch_rows = prediction_rows(launch.summary, LAUNCH_PREDICTIONS,
                                  None if bands is None else bands["launch"])
    return Section("Predicted", paragraphs=[band_line], tables=[
        Table("shift curve (quasi-static, full throttle)", columns, tuple(curve_rows),
              numeric=(1, 2)),
        Table(f"launch ({launch.meta.get('duration_s', 0):.0f} s at full throttle from idle)",
              columns, tuple(launch_rows), numeric=(1, 2))])


def _measured_section(setup, launch, logs, labels) -> Section | None:
    if not logs:
        return None
    from cvtlab.metrics import format_metrics, run_metrics

    ratio_range = (setup.ratio_range.low_ratio, setup.ratio_range.high_ratio)
    options = dict(reduction=setup.driveline.reduction, ratio_range=ratio_range)
    measured = [run_metrics(log, **options) for log in logs]
    simulated = run_metrics(launch, **options)
    rows = []
    for key in LOG_METRICS:
        shown = [dict(format_metrics({key: m.get(key, math.nan)})) for m in (simulated, *measured)]
        label = next(iter(shown[0]))
        rows.append((label, *(s[label] for s in shown)))
    return Section("Logged runs", paragraphs=[
        "Each log and the simulated launch measured by the same function "
        "(cvtlab.metrics.run_metrics) with the setup's reduction and ratio range."],
        tables=[Table("simulated vs measured (the run lasts as long as the longest log)",
                      ("metric", "simulated", *labels), tuple(rows),
                      numeric=tuple(range(1, 2 + len(labels))))])


def estimated_count(setup) -> int:
    """How many of the setup's values are marked ``estimated`` (fields, or whole parts)."""
    from cvtlab.parts import SECTIONS
    from cvtlab.parts.spec import part_fields

    count = 0
    for section, cls in SECTIONS.items():
        part = getattr(setup, section)
        for field in part_fields(cls):
            key = f"{section}.{field.name}"
            if field.metadata["kind"] in ("text", "flag") or getattr(part, field.name) is None:
                continue
            if setup.annotations.get(key, {}).get("estimated") or getattr(part, "estimated",
                                                                          False):
                count += 1
    return count


def _calibration_section(setup) -> Section:
    record = setup.calibration
    estimated = estimated_count(setup)
    if not record:
        return Section("Calibration", paragraphs=[
            "Not calibrated: the predictions use the setup's values as given "
            f"({estimated} of them marked estimated). 'cvtlab calibrate' fits the physics "
            "that cannot be measured to logged runs."])
    rows = []
    for key in ("method", "date", "fitted", "logs", "residuals", "metrics", "note"):
        value = record.get(key)
        if value is None:
            continue
        items = value if isinstance(value, list) else [value]
        rows += [(key if k == 0 else "", item) for k, item in enumerate(items)]
    covariance = (f" Its covariance ({len(record['parameters'])} parameters, with their "
                  "standard errors and correlation) gives the bands of the predictions."
                  if record.get("parameters") and record.get("correlation") else "")
    return Section("Calibration", paragraphs=[
        f"Calibrated ({record.get('date', 'date not recorded')}); {estimated} values are "
        f"still marked estimated.{covariance}"],
        tables=[Table("the [calibration] record", ("", "value"), tuple(rows))])


def _is_tune_key(key: str) -> bool:
    return key.rsplit(".", 1)[-1].split("[")[0] not in _PROVENANCE and key != "source"


def setup_field_changes(previous, setup) -> list:
    """Field-by-field changes from ``previous`` to ``setup`` (provenance text left out), as
    :class:`cvtlab.logbook.diff.Change` records."""
    from cvtlab.io.toml_writer import setup_to_toml
    from cvtlab.logbook.diff import setup_changes

    return [c for c in setup_changes(setup_to_toml(previous), setup_to_toml(setup))
            if _is_tune_key(c.key)]


def _changes_section(previous, previous_label, setup, curve, launch, old_curve, old_launch):
    changes = setup_field_changes(previous, setup)
    rows = tuple((c.key, c.old or "-", c.new or "-", c.delta or "") for c in changes)
    tables = [Table(f"setup fields, {previous_label} -> this tune",
                    ("field", "previous", "this tune", "change"), rows, numeric=(1, 2, 3))]
    metric_rows = []
    pairs = ([(k, old_curve.summary, curve.summary) for k in CURVE_PREDICTIONS]
             + [(k, old_launch.summary, launch.summary) for k in LAUNCH_PREDICTIONS])
    for (key, label), old, new in pairs:
        was, now = old.get(key), new.get(key)
        if not all(isinstance(v, int | float) and math.isfinite(v) for v in (was, now)):
            continue
        metric_rows.append((label, format_value(key, was), format_value(key, now),
                            delta_text(key, now - was)))
    tables.append(Table("predictions, previous -> this tune",
                        ("prediction", "previous", "this tune", "change"), tuple(metric_rows),
                        numeric=(1, 2, 3)))
    paragraphs = [] if rows else ["No setup field differs from the previous tune."]
    return Section("Changes from the previous tune", paragraphs=paragraphs, tables=tables)


def delta_text(key: str, delta: float) -> str:
    """A change of a summary value, signed, in the key's unit.

    Examples
    --------
    >>> delta_text("held_shift_speed_rpm", -207.2), delta_text("top_vehicle_speed_mps", -0.31)
    ('-207 rpm', '-0.31 m/s (-0.7 mph)')
    """
    from cvtlab.constants import MPH

    if key.endswith("_mps"):
        return f"{delta:+.2f} m/s ({delta / MPH:+.1f} mph)"
    return ("+" if delta >= 0 else "-") + (format_value(key, abs(delta)) or "")


def _log_run(setup, logs):
    """A launch as long as the longest log (a run compared to logs lasts as long as they do)."""
    import numpy as np

    import cvtlab

    duration = max(float(np.nanmax(log["time_s"])) for log in logs)
    return cvtlab.simulate(setup, "launch", duration=f"{duration:.6g} s")


def build_sheet(setup, *, logs=(), log_labels=(), previous=None, previous_label="previous",
                label=None) -> Sheet:
    """Run the predictions and gather the tune sheet of ``setup``.

    Parameters
    ----------
    setup : Setup
    logs : sequence of LogRun, optional
        Logged runs (:func:`cvtlab.read_log`) laid over the launch and measured.
    log_labels : sequence of str
        One name per log (file names).
    previous : Setup, optional
        The tune before this one: its fields and predictions are compared.
    previous_label, label : str, optional
        Names of the previous tune and of this one (default: the setup's name).

    Returns
    -------
    Sheet
    """
    import cvtlab
    from cvtlab.plotting.shift_curve import plot_shift_curve
    from cvtlab.plotting.simulate import plot_simulation

    label = label or setup.name or "setup"
    labels = list(log_labels) + [f"log {k + 1}" for k in range(len(log_labels), len(logs))]
    curve, launch = cvtlab.shift_curve(setup), cvtlab.simulate(setup, "launch")
    compared = _log_run(setup, logs) if logs else launch
    old_curve = cvtlab.shift_curve(previous) if previous is not None else None
    overlays = [old_curve] if old_curve is not None else []
    curve_figure = plot_shift_curve(curve, overlays=overlays, labels=[previous_label],
                                    title=f"shift curve: {label}")
    launch_figure = plot_simulation(compared, shift_curve=curve, overlays=list(logs),
                                    labels=[f"measured {name}" for name in labels],
                                    title=f"launch: {label}")
    figures = Section("Shift curve and launch", figures=[
        Figure("shift curve", curve_figure,
               "Engine speed against vehicle speed at full throttle, coloured by phase; the "
               "power band shaded" + (f"; {previous_label} dashed" if overlays else "") + "."),
        Figure("launch", launch_figure,
               "Full-throttle launch from idle: rpm, speed and distance, ratio and sheave "
               "travel, and the run over the shift curve" +
               ("; the logged runs laid over it, the run as long as they are" if logs else "")
               + ".")])
    sections = [_tune_section(setup), _predictions_section(setup, curve, launch), figures]
    measured = _measured_section(setup, compared, list(logs), labels)
    if measured is not None:
        sections.append(measured)
    sections.append(_calibration_section(setup))
    if previous is not None:
        old_launch = cvtlab.simulate(previous, "launch")
        sections.append(_changes_section(previous, previous_label, setup, curve, launch,
                                         old_curve, old_launch))
    source = f" ({Path(setup.path).name})" if setup.path is not None else ""
    return Sheet(title=f"Tune sheet: {label}", subtitle=(setup.description or "") + source,
                 generated=f"{dt.date.today().isoformat()}, cvtlab {cvtlab.__version__}",
                 sections=sections)


__all__ = ["CURVE_PREDICTIONS", "Figure", "LAUNCH_PREDICTIONS", "LOG_METRICS", "Section",
           "Sheet", "Table", "build_sheet", "delta_text", "estimated_count", "prediction_bands",
           "prediction_rows", "setup_field_changes"]
