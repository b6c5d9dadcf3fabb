"""Logged runs: logger files read into :class:`LogRun` results on a uniform time grid.

:func:`read_terps_log` reads the Terps Racing logger CSV, :func:`read_csv_log` any
CSV through a column mapping; both resample as below (constants in ``meta``).

* **Engine drop-outs** (terps logs): readings below ``DROPOUT_FRACTION`` x idle
  (0.85 x 1980 = 1683 rpm; idle jitters 1800-2040 rpm in 60 rpm sensor steps, the
  2024 drop-outs are missed-pulse halvings, 1020-1380 rpm amid 2040-2820 rpm) or
  below ``SPIKE_FRACTION`` x the median of the two neighbours on each side.
* **Gaps**: linear interpolation between valid samples onto the grid; across
  gaps longer than ``gap_limit_s`` (0.2 s) the grid stays NaN, listed in
  ``meta["gaps_nan"]``; shorter gaps are bridged and counted in ``gaps_filled``.
* **Time 0** (``start_at_throttle``; no throttle channel): the trigger is the first
  engine reading above idle x (1 + ``LAUNCH_RISE_FRACTION``) (~2280 rpm) held for
  ``LAUNCH_HOLD_S``; time 0 is the last reading before it within
  ``IDLE_BAND_FRACTION`` x idle (~99 rpm) of the measured idle (median of the
  second before): the throttle opening to one 20 ms sample, like a simulation's.
"""

from __future__ import annotations

import csv
import math
import re
import warnings
from pathlib import Path

import numpy as np

from cvtlab.constants import RPM
from cvtlab.errors import SetupError, UnitError, warn
from cvtlab.results import Result
from cvtlab.units import example_unit, to_si

DROPOUT_FRACTION = 0.85
SPIKE_FRACTION = 0.75
LAUNCH_RISE_FRACTION = 0.15
LAUNCH_HOLD_S = 0.2
IDLE_BAND_FRACTION = 0.05
LAUNCH_LOOKBACK_S = 1.0
GAP_LIMIT_S = 0.2

#: mapping key -> (output column, dimension)
CHANNELS = {"engine_speed": ("engine_speed_rpm", "angular_speed"),
            "wheel_speed": ("wheel_speed_rpm", "angular_speed"),
            "secondary_speed": ("secondary_speed_rpm", "angular_speed"),
            "vehicle_speed": ("vehicle_speed_mps", "speed"),
            "throttle": ("throttle", "dimensionless")}


class LogRun(Result):
    """A logged run on a uniform time grid (a :class:`~cvtlab.results.Result`).

    Columns: ``time_s`` (0 = window start, or the launch with
    ``start_at_throttle``), ``engine_speed_rpm`` and, where logged,
    ``wheel_speed_rpm``, ``secondary_speed_rpm``, ``vehicle_speed_mps``,
    ``throttle`` (fraction). ``meta``: ``source``, ``channels`` (name, unit,
    header and measured rates, sample count), ``window``, ``time_zero`` (file
    units), ``time_zero_rule``, ``dropouts_removed``, ``gaps_filled``, ``gaps_nan``.
    """


def _factor(unit: str, dimension: str, file, column: str) -> float:
    """SI factor of ``unit`` (rpm for angular speeds, fraction for throttle)."""
    unit = unit.strip()
    try:
        if dimension == "dimensionless" and unit.lower() in ("", "1", "fraction", "frac"):
            return 1.0
        value = to_si(f"1 {unit}", dimension)
    except UnitError as exc:
        raise SetupError(f"unit {unit!r} of column {column!r} is not a {dimension} unit "
                         f"({exc.detail})", file=str(file), key=column, value=unit) from None
    return value / RPM if dimension == "angular_speed" else value


def _resample(times, values, grid, gap_limit):
    """Interpolate the finite samples onto ``grid``; NaN across longer gaps."""
    times, values = times[np.isfinite(values)], values[np.isfinite(values)]
    if times.size == 0:
        return np.full(grid.shape, np.nan), 0
    out = np.interp(grid, times, values, left=np.nan, right=np.nan)
    j = np.searchsorted(times, grid, side="right")
    inside = np.flatnonzero((j > 0) & (j < times.size))
    jj = j[inside]
    g, lo, hi = grid[inside], times[jj - 1], times[jj]  # 1 ns slack: float grids vs samples
    long = (hi - lo > gap_limit) & (g > lo + 1e-9) & (g < hi - 1e-9)
    out[inside[long]] = np.nan
    steps = np.diff(times)
    bridged = np.sum((steps > 1.5 * np.median(steps)) & (steps <= gap_limit)) if steps.size else 0
    return out, int(bridged)


def _nan_stretches(grid, values) -> list[list[float]]:
    """``[start_s, end_s]`` of every run of NaN on the grid."""
    edges = np.diff(np.concatenate(([0], (~np.isfinite(values)).astype(int), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [[float(grid[a]), float(grid[b])] for a, b in zip(starts, ends, strict=True)]


def _dropouts(values, idle: float):
    """Mask of engine drop-outs: below the floor, or far below the neighbours."""
    n = values.size
    padded = np.concatenate((np.full(2, np.nan), values, np.full(2, np.nan)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        around = np.nanmedian(np.stack([padded[k:k + n] for k in (0, 1, 3, 4)]), axis=0)
    spike = np.isfinite(around) & (values < SPIKE_FRACTION * around)
    return (values < DROPOUT_FRACTION * idle) | spike


def _launch(t, v, idle: float, t_lo: float, t_hi: float):
    """``(time 0, measured idle)`` of the first launch triggered in ``[t_lo, t_hi]``, or None.

    The measured idle and time 0 come from the second before the trigger, which may
    lie before ``t_lo``.
    """
    above = v > idle * (1.0 + LAUNCH_RISE_FRACTION)
    for i in np.flatnonzero(above & (t >= t_lo) & (t <= t_hi)):
        hold = (t >= t[i]) & (t <= t[i] + LAUNCH_HOLD_S)
        if t[-1] >= t[i] + LAUNCH_HOLD_S and np.all(above[hold]):
            before = (t >= t[i] - LAUNCH_LOOKBACK_S) & (t < t[i])
            idle_measured = float(np.median(v[before])) if before.sum() >= 5 else idle
            at_idle = np.flatnonzero(before & (v <= idle_measured + IDLE_BAND_FRACTION * idle))
            return float(t[at_idle[-1] if at_idle.size else i]), idle_measured
    return None


def _window(window, path):
    """``(t_start, t_end)`` as floats, or None."""
    try:
        lo, hi = (0.0, 1.0) if window is None else (float(w) for w in window)
    except (TypeError, ValueError):
        lo = hi = 0.0
    if not hi > lo:
        raise SetupError("window must be (t_start, t_end) with t_end > t_start",
                         file=str(path), key="window", value=window)
    return None if window is None else (lo, hi)


def _build(path, fmt, samples, time_unit, tf, window, grid_hz, gap_limit_s, extra,
           time_zero=None, rule=None):
    """Resample ``samples`` (key -> (name, unit, times_s, values)) into a :class:`LogRun`."""
    spans = [(s[2][0], s[2][-1]) for s in samples.values() if s[2].size]
    if not (spans and grid_hz > 0 and gap_limit_s > 0):
        raise SetupError("no samples in the channels, or grid_hz/gap_limit_s not > 0",
                         file=str(path), value=(grid_hz, gap_limit_s))
    first, last = min(a for a, _ in spans), max(b for _, b in spans)
    t0 = time_zero if time_zero is not None else (first if window is None else window[0] * tf)
    end = last if window is None else min(window[1] * tf, last)
    if not end > t0:
        raise SetupError(f"the window holds no data (data from {first / tf:g} to "
                         f"{last / tf:g} {time_unit})", file=str(path), key="window",
                         value=window)
    grid = np.arange(int(math.floor((end - t0) * grid_hz + 1e-9)) + 1) / grid_hz
    columns, channels, filled, nan_gaps = {"time_s": grid}, {}, {}, {}
    rates = extra.pop("header_rates_hz", {})
    for key, (name, unit, times, values) in samples.items():
        column = CHANNELS[key][0]
        columns[column], filled[key] = _resample(times, values, grid + t0, gap_limit_s)
        nan_gaps[key] = _nan_stretches(grid, columns[column])
        steps = np.diff(times)
        channels[key] = {"name": name, "unit": unit, "column": column, "samples": int(times.size),
                         "header_rate_hz": rates.get(key),
                         "measured_rate_hz": float(1.0 / np.median(steps)) if steps.size else None}
    meta = {"source": str(path), "format": fmt, "channels": channels,
            "window": None if window is None else list(window), "window_unit": time_unit,
            "time_zero": t0 / tf, "grid_hz": float(grid_hz), "gap_limit_s": float(gap_limit_s),
            "time_zero_rule": rule or ("window start" if window else "first sample"),
            "gaps_filled": filled, "gaps_nan": nan_gaps, **extra}
    summary = {"duration_s": float(grid[-1]), "samples": int(grid.size)}
    if "engine_speed_rpm" in columns:
        summary["engine_speed_at_zero_rpm"] = float(columns["engine_speed_rpm"][0])
    return LogRun(columns=columns, summary=summary, meta=meta)


def _lines(path: Path):
    """First line of the file and the numbered CSV rows after it (blank rows skipped)."""
    try:
        text = path.read_text(encoding="utf-8-sig", errors="replace")
    except OSError as exc:
        raise SetupError(f"cannot read the file ({exc.strerror})", file=str(path)) from None
    lines = text.splitlines()
    rows = [(n, row) for n, row in enumerate(csv.reader(lines[1:]), start=2) if any(row)]
    return (lines[0] if lines else ""), rows


def _table(path, rows, names, found):
    """Floats of the ``found`` columns (key -> index, with ``"time"``); time must increase."""
    data = {key: np.full(len(rows), np.nan) for key in found}
    for r, (lineno, row) in enumerate(rows):
        for key, col in found.items():
            cell = row[col].strip() if col < len(row) else ""
            try:
                data[key][r] = float(cell) if cell else math.nan
            except ValueError:
                raise SetupError(f"line {lineno}: not a number", file=str(path), key=names[col],
                                 value=cell) from None
    time = data["time"]
    bad = np.flatnonzero(~(np.diff(time, prepend=-np.inf) > 0))  # also NaN (blank)
    if bad.size or time.size < 2:
        r = int(bad[0]) if bad.size else 0
        raise SetupError(f"line {rows[r][0] if rows else 2}: time must be given on every row "
                         f"and increase", file=str(path), key=names[found["time"]],
                         value=float(time[r]) if time.size else None)
    return data


def _idle(path: Path, values) -> tuple[float, str]:
    """Idle from a ``tunes.csv`` beside the log, else the most frequent reading > 500 rpm."""
    tunes = path.parent / "tunes.csv"
    for row in read_tunes(tunes) if tunes.is_file() else []:
        if row["logfile"] == path.name:
            return to_si(row["idle"], "angular_speed") / RPM, "tunes.csv"
    found, counts = np.unique(np.round(values[values > 500.0], -1), return_counts=True)
    return (float(found[np.argmax(counts)]) if found.size else 0.0), "most frequent reading"


def read_terps_log(path, *, engine="RPM3", wheel="RPM2", window=None, idle_rpm=None,
                   grid_hz=100.0, start_at_throttle=True, gap_limit_s=GAP_LIMIT_S) -> LogRun:
    """Read a Terps-format logger CSV into a :class:`LogRun` (rules: module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.log`` file.
    engine, wheel : str or None
        Channel names of engine and wheel speed (None: not read).
    window : tuple of float, optional
        ``(t_start, t_end)`` in the time channel's units (``Interval``, ms).
    idle_rpm : float, optional
        Idle for the drop-out floor and the launch rule; default: this file's
        ``idle`` in a ``tunes.csv`` beside it, else the most frequent reading.
    grid_hz, gap_limit_s : float
        Output grid rate; gaps between valid samples longer than the limit stay NaN.
    start_at_throttle : bool
        Time 0 at the launch; otherwise at the window start (or first sample).

    Returns
    -------
    LogRun

    Raises
    ------
    SetupError
        Unreadable file, bad header, unknown channel, non-numeric reading.
    """
    path, window = Path(path), _window(window, path)
    wanted = {k: n for k, n in (("engine_speed", engine), ("wheel_speed", wheel)) if n}
    first, rows = _lines(path)
    header = []
    for field in first.split(","):
        parts = [p.strip().strip('"') for p in field.split("|")]
        try:
            header.append({"name": parts[0], "unit": parts[1], "rate_hz": float(parts[4])})
        except (IndexError, ValueError):
            raise SetupError('header field is not "name"|"unit"|min|max|rate_hz',
                             file=str(path), key="header", value=field) from None
    names = [c["name"] for c in header]
    missing = [name for name in wanted.values() if name not in names]
    if missing:
        raise SetupError(f"no channel {missing[0]!r} (channels: {', '.join(names)})",
                         file=str(path), key=missing[0])
    tcol = names.index("Interval") if "Interval" in names else 0
    index = {key: names.index(name) for key, name in wanted.items()}
    data = _table(path, rows, names, {"time": tcol, **index})
    time_unit = header[tcol]["unit"] or "ms"
    tf = _factor(time_unit, "time", path, names[tcol])
    samples = {}
    for key, i in index.items():
        unit, ok = header[i]["unit"] or "rpm", np.isfinite(data[key])
        samples[key] = (names[i], unit, data["time"][ok] * tf,
                        data[key][ok] * _factor(unit, CHANNELS[key][1], path, names[i]))
    extra = {"time_channel": header[tcol]["name"],
             "header_rates_hz": {key: header[i]["rate_hz"] for key, i in index.items()}}
    time_zero = rule = None
    if "engine_speed" in samples:
        name, unit, times, values = samples["engine_speed"]
        idle_rpm, idle_source = (float(idle_rpm), "argument") if idle_rpm else _idle(path, values)
        drop = _dropouts(values, idle_rpm)
        samples["engine_speed"] = (name, unit, times[~drop], values[~drop])
        extra.update(idle_rpm=idle_rpm, idle_source=idle_source, dropouts_in_file=int(drop.sum()),
                     dropout_floor_rpm=DROPOUT_FRACTION * idle_rpm)
        lo, hi = (times[0], times[-1]) if window is None else (window[0] * tf, window[1] * tf)
        if start_at_throttle:
            found = _launch(times[~drop], values[~drop], idle_rpm, lo, hi)
            rise = idle_rpm * (1 + LAUNCH_RISE_FRACTION)
            if found is None:
                warn(f"{path}: no launch found (the engine never held {rise:.0f} rpm for "
                     f"{LAUNCH_HOLD_S} s above idle {idle_rpm:.0f} rpm ({idle_source})); time 0 "
                     "is the window start")
                rule = "window start (no launch found)"
            else:
                (time_zero, extra["idle_measured_rpm"]), lo = found, found[0]
                rule = (f"launch: last reading at idle (+{IDLE_BAND_FRACTION * idle_rpm:.0f} rpm) "
                        f"before the engine held > {rise:.0f} rpm for {LAUNCH_HOLD_S} s")
        kept = times[drop & (times >= lo) & (times <= hi)]
        extra.update(dropouts_removed=int(kept.size), dropout_times=[float(t / tf) for t in kept])
    return _build(path, "terps logger CSV", samples, time_unit, tf, window, grid_hz,
                  gap_limit_s, extra, time_zero, rule)


_BRACKET = re.compile(r"^(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$")


def _split_header(header: str, dimension: str | None = None):
    """``'x [rpm]'`` -> ``('x', 'rpm')``; ``'t_ms'`` -> ``('t', 'ms')`` if ms is a ``dimension``."""
    match = _BRACKET.match(header)
    if match:
        return match.group(1).strip(), match.group(2)
    base, _, suffix = header.rpartition("_")
    try:
        if base and dimension is not None:
            _factor(suffix, dimension, "", header)
    except SetupError:
        base = ""
    return (base, suffix) if base else (header, None)


def read_csv_log(path, mapping, *, units=None, window=None, grid_hz=100.0,
                 gap_limit_s=GAP_LIMIT_S) -> LogRun:
    """Read a generic CSV log (header row, one column per channel) into a :class:`LogRun`.

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file; blank cells are samples not taken.
    mapping : dict
        E.g. ``{"time": "t", "engine_speed": "rpm_e", "wheel_speed": "rpm_w"}``:
        ``time`` and keys of :data:`CHANNELS`, each naming a header with or
        without its unit (``t`` finds ``t_ms`` or ``t [ms]``).
    units : dict, optional
        E.g. ``{"time": "ms", "vehicle_speed": "mph"}``; else from the header
        (``t_ms``, ``rpm_e [rpm]``, ``gps (mph)``); throttle without one is a fraction.
    window : tuple of float, optional
        ``(t_start, t_end)`` in the time column's units; time 0 = window start.
    grid_hz, gap_limit_s : float
        Output grid rate; gaps longer than the limit stay NaN.

    Returns
    -------
    LogRun

    Raises
    ------
    SetupError
        Missing column or unit, non-numeric data, time not increasing (naming
        the file, the column and the value).
    """
    path, units, window = Path(path), dict(units or {}), _window(window, path)
    if set(mapping) - {"time", *CHANNELS} or "time" not in mapping or len(mapping) < 2:
        raise SetupError(f"mapping needs 'time' and some of {', '.join(CHANNELS)}",
                         file=str(path), key="mapping", value=dict(mapping))
    first, rows = _lines(path)
    headers = [h.strip() for h in next(csv.reader([first]), [])]
    found = {}
    for key, name in sorted(mapping.items(), key=lambda item: item[0] != "time"):
        hits = [i for i, h in enumerate(headers) if h == name] or [
            i for i, h in enumerate(headers) if _split_header(h)[0] == name]
        if not hits:
            raise SetupError(f"no column {name!r} for {key} (columns: {', '.join(headers)})",
                             file=str(path), key=name)
        found[key] = hits[0]
    data, samples, extra = _table(path, rows, headers, found), {}, {}
    for key, col in found.items():
        dimension = "time" if key == "time" else CHANNELS[key][1]
        unit = units.get(key) or _split_header(headers[col], dimension)[1]
        unit = "" if unit is None and key == "throttle" else unit
        if unit is None:
            unit_hint = "ms" if key == "time" else example_unit(dimension)
            raise SetupError(f"no unit for column {headers[col]!r} ({key}): write it in the "
                             f"header, e.g. '{headers[col]} [{unit_hint}]', or give it "
                             f"(command line --units {key}={unit_hint}; Python "
                             f"units={{{key!r}: {unit_hint!r}}})", file=str(path),
                             key=headers[col])
        factor = _factor(unit, dimension, path, headers[col])
        if key == "time":
            time_unit, tf = unit, factor
        else:
            ok = np.isfinite(data[key])
            samples[key] = (headers[col], unit, data["time"][ok] * tf, data[key][ok] * factor)
    extra["time_channel"] = headers[found["time"]]
    return _build(path, "CSV", samples, time_unit, tf, window, grid_hz, gap_limit_s, extra)


_TUNE_UNITS = {"idle": "rpm", "k_p": "lbf/in", "m_fly": "g", "k_s": "lbf/in",
               "kappa_s": "lbf*in/deg", "theta_helix": "deg"}
_TUNE_REQUIRED = ("logfile", "engine_rpm_header", "wheel_rpm_header", "idle", "t_start", "t_end")


def read_tunes(path) -> list[dict]:
    """Read ``tunes.csv`` (one row per logged run) into a list of dicts.

    Quantity strings for :func:`cvtlab.units.to_si`: ``idle`` (rpm), ``k_p``, ``k_s``
    (lbf/in), ``m_fly`` (g), ``kappa_s`` (lbf*in/deg), ``theta_helix`` (deg). Added:
    ``pretension_twist`` ((0.5 + (n - 4)) x 24 deg for hole n), ``window_ms``
    (``(t_start, t_end)``, numbers in ms) and ``path`` (the log beside the table).

    Parameters
    ----------
    path : str or pathlib.Path
        ``tunes.csv`` or the folder holding it.

    Returns
    -------
    list of dict
    """
    path = Path(path)
    path = path / "tunes.csv" if path.is_dir() else path
    first, rows = _lines(path)
    names = [n.strip() for n in next(csv.reader([first]), [])]
    out = []
    for lineno, cells in rows:
        row = dict(zip(names, (c.strip() for c in cells), strict=False))
        tune = {}
        for key in (*_TUNE_REQUIRED, *names):
            text = row.get(key, "")
            if not text and key in _TUNE_REQUIRED:
                raise SetupError(f"line {lineno}: missing value", file=str(path), key=key)
            if key in _TUNE_REQUIRED[:3] or not text:
                tune[key] = text or None
                continue
            try:
                number = float(text)
            except ValueError:
                raise SetupError(f"line {lineno}: not a number", file=str(path), key=key,
                                 value=text) from None
            number = int(number) if number.is_integer() else number
            tune[key] = f"{number} {_TUNE_UNITS[key]}" if key in _TUNE_UNITS else number
        if isinstance(tune.get("pretension"), int | float):
            tune["pretension_twist"] = f"{(0.5 + (tune['pretension'] - 4)) * 24:g} deg"
        tune.update(window_ms=(tune["t_start"], tune["t_end"]),
                    path=str(path.parent / tune["logfile"]))
        out.append(tune)
    return out


def calibration_logs(folder) -> list[tuple[LogRun, dict]]:
    """Read every run of ``folder/tunes.csv`` over its window, time 0 at the launch.

    Parameters
    ----------
    folder : str or pathlib.Path
        E.g. ``cvtlab.examples.example_logs()``.

    Returns
    -------
    list of (LogRun, dict)
        Each run with its :func:`read_tunes` row.
    """
    return [(read_terps_log(t["path"], engine=t["engine_rpm_header"], wheel=t["wheel_rpm_header"],
                            window=t["window_ms"],
                            idle_rpm=to_si(t["idle"], "angular_speed") / RPM), t)
            for t in read_tunes(folder)]


def read_log(path, *, engine: str | None = None, wheel: str | None = None, window=None,
             mapping: dict | None = None, units: dict | None = None) -> LogRun:
    """A logged run from a file: the Terps logger format, or any CSV with a ``mapping``.

    Channel names given here win over a ``tunes.csv`` beside the log, which wins over the
    defaults (``RPM3`` engine, ``RPM2`` wheel); the table also gives the run's window and
    idle.

    Parameters
    ----------
    path : str or pathlib.Path
    engine, wheel : str, optional
        Terps channel names.
    window : (float, float), optional
        Start and end in the log's time units.
    mapping, units : dict, optional
        A generic CSV: ``{"time": "t_ms", "engine_speed": "rpm", ...}`` and the units of
        columns whose header gives none (:func:`read_csv_log`).
    """
    log = Path(path)
    if log.is_dir():
        raise SetupError("is a folder; expected a log file (e.g. a Terps .log or a CSV)",
                         file=str(path))
    if not log.is_file():
        raise SetupError("log file not found", file=str(path))
    if mapping:
        return read_csv_log(log, mapping, units=units, window=window)
    tunes = log.parent / "tunes.csv"
    row = next((r for r in read_tunes(tunes) if Path(r["path"]).name == log.name),
               None) if tunes.is_file() else None
    if window is None and row is not None:
        window = row["window_ms"]
    return read_terps_log(log, engine=engine or (row["engine_rpm_header"] if row else "RPM3"),
                          wheel=wheel or (row["wheel_rpm_header"] if row else "RPM2"),
                          window=window)
