"""Launch metrics of a run: one function for logged runs and simulations alike.

:func:`run_metrics` takes anything with the columns ``time_s``,
``engine_speed_rpm`` and ``wheel_speed_rpm`` (a :class:`~cvtlab.io.logs.LogRun`,
a simulation :class:`~cvtlab.results.Result`, a dict of arrays, a DataFrame)
and returns a dict of scalars whose keys end with their unit.

Definitions (module constants, echoed in the result):

* Only samples with ``time_s >= 0`` count; time 0 is the throttle opening.
* Engine and wheel speed are first smoothed with a centred moving median over
  ``smooth_s`` (0.1 s). The window shrinks symmetrically at the ends and next to
  NaN, so a monotone trace is returned unchanged and single-sample spikes of a
  logger vanish; NaN stays NaN.
* The vehicle **moves** once the wheel speed reaches ``MOVE_THRESHOLD_RPM``
  (20 rpm): the 2024 logs read 2-12 rpm for ~0.2 s after the throttle opens,
  before the belt grabs, so 10 rpm would date the launch from that creep.
* Threshold times are interpolated linearly between the bracketing finite samples
  (also across a NaN gap): exact for piecewise-linear traces.
* The **CVT ratio** is ``engine / (wheel x reduction)`` (or ``engine /
  secondary`` with no ``reduction`` but a ``secondary_speed_rpm`` column), taken
  only where the wheel turns at ``ratio_floor_rpm`` (50 rpm) or more.
* The **held shift speed** is the median engine speed over time while the ratio is
  strictly inside the shifting band: ``shift_band`` as given, else ``(1.1 x low, 0.9 x
  high)`` of ``ratio_range`` (e.g. ``(3.9, 0.9)`` for the GX9, either order), else
  of the ratio's own observed range (which includes any launch slip above the
  top ratio, so pass ``ratio_range`` when known). With ``governed_speed_rpm`` the
  samples with the engine at or above the governed speed are left out: there the
  governor, not the clutch, sets the engine speed (a shift that ends on the governor
  reports how long in ``held_shift_on_governor_s``). The **spread** is the 90th minus
  the 10th percentile of the same samples.

* The **shape of the shift** is the median engine speed in CVT-ratio bins
  (:data:`RATIO_BIN_EDGES`: 3.0, 2.5, 2.0, 1.6, 1.3, 1.1, 1.0, 0.9), over the samples with
  the wheels above ``move_threshold_rpm`` (the bins reach down to the launch, where the
  ratio floor of the held shift would cut them off); a bin holds the ratios ``high >= r >
  low`` and needs :data:`RATIO_BIN_MIN_SAMPLES` samples, else it is NaN. Keys
  ``ratio_bin_3_2.5_engine_speed_rpm`` ... ``ratio_bin_1_0.9_engine_speed_rpm``; engine rpm
  against ratio is how a tuner reads a shift.
* ``held_shift_1_3_speed_rpm`` is the held shift speed over the plain band of ratio 1 to 3,
  the same on every tune, so that no comparison depends on a band the model moves.

The same definitions serve a quasi-static shift curve, through its time series
(:meth:`cvtlab.solvers.shift_curve.ShiftCurve.launch_trace`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from cvtlab.constants import RPM
from cvtlab.errors import SetupError
from cvtlab.units import to_si

MOVE_THRESHOLD_RPM = 20.0
RATIO_FLOOR_RPM = 50.0
SMOOTH_S = 0.1
BAND_MARGIN = 0.1
#: CVT-ratio bin edges of the shift-shape metric, from low gear to overdrive
RATIO_BIN_EDGES = (3.0, 2.5, 2.0, 1.6, 1.3, 1.1, 1.0, 0.9)
RATIO_BIN_MIN_SAMPLES = 3
#: the plain held-shift band (ratio 1 to 3)
PLAIN_BAND = (1.0, 3.0)


def ratio_bin_keys(edges=RATIO_BIN_EDGES) -> list[str]:
    """Metric keys of the ratio bins, from low gear to overdrive.

    >>> ratio_bin_keys((3.0, 2.5, 2.0))
    ['ratio_bin_3_2.5_engine_speed_rpm', 'ratio_bin_2.5_2_engine_speed_rpm']
    """
    return [f"ratio_bin_{high:g}_{low:g}_engine_speed_rpm"
            for high, low in zip(edges[:-1], edges[1:], strict=True)]


def ratio_bins(engine, ratio, edges=RATIO_BIN_EDGES) -> dict[str, float]:
    """Median engine speed (rpm) in each CVT-ratio bin ``high >= ratio > low``.

    Parameters
    ----------
    engine, ratio : array_like
        Engine speed (rpm) and CVT ratio per sample; NaN ratios count in no bin.
    edges : sequence of float
        Decreasing bin edges.

    Examples
    --------
    >>> ratio = np.linspace(3.2, 0.85, 236)
    >>> bins = ratio_bins(3000 + 100 * ratio, ratio, (3.0, 2.0, 1.0))
    >>> [round(v) for v in bins.values()]
    [3250, 3150]
    """
    engine, ratio = np.asarray(engine, float), np.asarray(ratio, float)
    if any(b >= a for a, b in zip(edges[:-1], edges[1:], strict=True)):
        raise SetupError("expected decreasing ratio bin edges", key="ratio_bin_edges",
                         value=tuple(edges))
    ok = np.isfinite(engine) & np.isfinite(ratio)
    # the counted samples at or below each edge: a bin's are those below its high edge
    # and not below its low one (the edges decrease, so the second is part of the first)
    below = [ok & (ratio <= edge) for edge in edges]
    out = {}
    for k, key in enumerate(ratio_bin_keys(edges)):
        inside = below[k] ^ below[k + 1]
        out[key] = (finite_median(engine[inside])
                    if np.count_nonzero(inside) >= RATIO_BIN_MIN_SAMPLES else math.nan)
    return out


def finite_median(values) -> float:
    """:func:`numpy.median` of a non-empty array of finite values, the same number, by one
    partition without NaN checks (a dozen medians per run make its overhead count).

    >>> finite_median(np.array([3.0, 1.0, 2.0, 10.0]))
    2.5
    """
    n = values.size
    k = n // 2
    if n % 2:
        return float(np.partition(values, k)[k])
    part = np.partition(values, (k - 1, k))
    return float((part[k - 1] + part[k]) / 2.0)


def _column(run, name: str, required: bool = True):
    """Column ``name`` of a Result, mapping or DataFrame as a float array, or None."""
    columns = getattr(run, "columns", None)
    source = columns if isinstance(columns, Mapping) else run
    try:
        values = source[name]
    except (KeyError, IndexError, TypeError, ValueError):
        values = None
    if values is None and required:
        raise SetupError("the run has no column of that name (metrics need time_s, "
                         "engine_speed_rpm and wheel_speed_rpm)", key=name)
    return None if values is None else np.asarray(values, dtype=float)


def moving_median(values, half: int):
    """Centred moving median over ``2 * half + 1`` samples, shrinking symmetrically.

    Near the ends and next to NaN the window shrinks so that it stays centred,
    hence a monotone sequence comes back unchanged; NaN stays NaN.

    Examples
    --------
    >>> moving_median([0.0, 1.0, 9.0, 3.0, 4.0, float("nan"), 6.0], 1).tolist()
    [0.0, 1.0, 3.0, 4.0, 4.0, nan, 6.0]
    """
    x = np.asarray(values, dtype=float)
    out = x.copy()
    if half < 1 or x.size < 3:
        return out
    index = np.arange(x.size)
    finite = np.isfinite(x)
    # rises[i], falls[i]: the rising and the falling steps x[j + 1] - x[j] for j < i
    rises = np.concatenate(([0], np.cumsum(x[1:] > x[:-1])))
    falls = np.concatenate(([0], np.cumsum(x[1:] < x[:-1])))
    if finite.all() and x.size > 2 * half:
        # the reach of each window: to the ends only; the full windows i - half ... i + half
        # (half <= i < size - half) compared by slices, the shrunken ones at the ends apart
        reach = np.minimum(np.minimum(index, index[::-1]), half)
        ends = np.concatenate((index[:half], index[x.size - half:]))
        near = reach[ends]
        inner = x.size - 2 * half
        todo = np.concatenate((
            ends[(rises[ends + near] != rises[ends - near])
                 & (falls[ends + near] != falls[ends - near])],
            half + np.flatnonzero((rises[2 * half:] != rises[:inner])
                                  & (falls[2 * half:] != falls[:inner]))))
    else:
        bad = np.concatenate(([-1], np.flatnonzero(~finite), [x.size]))
        pos = np.searchsorted(bad, index)
        reach = np.minimum(np.minimum(index - bad[pos - 1] - 1, bad[pos] - index - 1), half)
        reach[~finite] = 0
        # a monotone window (no rising or no falling step) is its own order: its median is
        # its middle sample, as it stands; only the others are sorted (reach 0: none)
        todo = np.flatnonzero((rises[index + reach] != rises[index - reach])
                              & (falls[index + reach] != falls[index - reach]))
    reaches = reach[todo]
    for h in np.unique(reaches).tolist():
        sel = todo[reaches == h]
        # a window of 2h + 1 finite samples: its median is its (h + 1)-th smallest, one of
        # the samples exactly (what np.median returns), by a sort of each row
        windows = np.lib.stride_tricks.sliding_window_view(x, 2 * h + 1)
        out[sel] = np.sort(windows[sel - h], axis=1)[:, h]
    return out


def _crossing(t, x, level: float) -> float:
    """First time ``x`` reaches ``level``, interpolated from the last finite sample below."""
    above = x >= level
    i = int(np.argmax(above))
    if not above[i]:
        return math.nan
    j = i - 1  # the last finite sample before i (most often the one before)
    if i == 0 or not math.isfinite(x[j]):
        below = np.flatnonzero(np.isfinite(x[:i]))
        if not below.size:
            return float(t[i])
        j = int(below[-1])
    return float(t[j] + (level - x[j]) / (x[i] - x[j]) * (t[i] - t[j]))


def _at(t, x, when: float) -> float:
    """``x`` at time ``when``, linear between finite samples (NaN if none)."""
    if not math.isfinite(when):
        return math.nan
    ok = np.isfinite(x)
    if ok.all():
        return float(np.interp(when, t, x))
    return float(np.interp(when, t[ok], x[ok])) if ok.any() else math.nan


def _positive(value, key: str) -> float:
    """``value`` as a finite float > 0, else :class:`SetupError`."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0):
        raise SetupError("expected a finite number > 0", key=key, value=value)
    return number


def _band(ratio_range, source):
    """The held-shift band 10 % inside ``ratio_range`` (either order), and its source."""
    low, high = sorted(float(r) for r in ratio_range)
    return ((1.0 + BAND_MARGIN) * low, (1.0 - BAND_MARGIN) * high), source


def _given_band(shift_band, ratio_range):
    """The held-shift band and its source from the options, or None (the observed range)."""
    if shift_band is not None:
        return tuple(sorted(float(b) for b in shift_band)), "given"
    if ratio_range is not None:
        return _band(ratio_range, "ratio_range")
    return None


#: The keys of :func:`launch_metrics` (those of :func:`run_metrics` it computes).
LAUNCH_KEYS = ("launch_speed_rpm", "move_time_s", "held_shift_speed_rpm",
               "held_shift_spread_rpm", "held_shift_band", "held_shift_band_source",
               "held_shift_duration_s", "held_shift_on_governor_s")


def launch_metrics(run, *, reduction=None, shift_band=None, ratio_range=None,
                   governed_speed_rpm=None, move_threshold_rpm=MOVE_THRESHOLD_RPM,
                   ratio_floor_rpm=RATIO_FLOOR_RPM, smooth_s=SMOOTH_S, smoother=None,
                   kernel=None) -> dict:
    """The launch and held-shift metrics of :func:`run_metrics` only (:data:`LAUNCH_KEYS`,
    the same values): what a simulation's summary reports of them.

    ``kernel`` is their compiled twin (:func:`cvtlab.solvers.compiled_summary.
    launch_metrics`, which the compiled path of :func:`cvtlab.simulate` passes): used with a
    ``reduction`` and a band from ``shift_band`` or ``ratio_range``; otherwise, or without
    it, the values are :func:`run_metrics`' own (the other parameters are its own).

    Examples
    --------
    >>> t = np.linspace(0.0, 4.0, 401)
    >>> m = launch_metrics({"time_s": t, "engine_speed_rpm": np.full_like(t, 3000.0),
    ...                     "wheel_speed_rpm": np.clip(200.0 * (t - 0.5), 0.0, None)},
    ...                    reduction=8.32)
    >>> round(m["move_time_s"], 6), m["launch_speed_rpm"]
    (0.6, 3000.0)
    """
    given = _given_band(shift_band, ratio_range)
    if kernel is not None and reduction is not None and given is not None:
        t, engine, wheel = (_column(run, n) for n in ("time_s", "engine_speed_rpm",
                                                       "wheel_speed_rpm"))
        governed = (math.inf if governed_speed_rpm is None else
                    _positive(governed_speed_rpm, "governed_speed_rpm") * (1 - 1e-9))
        band, source = given
        found = kernel(t, engine, wheel, float(smooth_s) if smooth_s else 0.0,
                       float(move_threshold_rpm), float(ratio_floor_rpm),
                       _positive(reduction, "reduction"), band[0], band[1], governed)
        if found[0] == 0:
            return dict(zip(LAUNCH_KEYS, (*found[1:5], band, source, *found[5:]),
                            strict=True))
    return _launch(run, reduction=reduction, shift_band=shift_band, ratio_range=ratio_range,
                   governed_speed_rpm=governed_speed_rpm, move_threshold_rpm=move_threshold_rpm,
                   ratio_floor_rpm=ratio_floor_rpm, smooth_s=smooth_s, smoother=smoother,
                   plain=False)[0]


def _held_statistics(held) -> tuple[float, float]:
    """The median and the 90th less the 10th percentile of the finite ``held`` (non-empty):
    :func:`finite_median` and ``np.percentile`` (linear, numpy's own arithmetic) from one
    partition."""
    n = held.size
    k = n // 2
    where = []
    for q in (0.9, 0.1):  # np.percentile's virtual index (n - 1) q and its neighbour
        below = math.floor((n - 1) * q)
        where += [below, min(below + 1, n - 1)]
    part = np.partition(held, sorted({k - 1 if n % 2 == 0 else k, k, *where}))
    median = float(part[k]) if n % 2 else float((part[k - 1] + part[k]) / 2.0)

    def percentile(q):
        v = (n - 1) * q
        if v >= n - 1:
            return float(part[n - 1])
        below = math.floor(v)
        a, b = float(part[below]), float(part[below + 1])
        gamma = v - below
        diff = b - a
        return b - diff * (1.0 - gamma) if gamma >= 0.5 else a + diff * gamma

    return median, percentile(0.9) - percentile(0.1)


def _launch(run, *, reduction, shift_band, ratio_range, governed_speed_rpm,
            move_threshold_rpm, ratio_floor_rpm, smooth_s, smoother, plain):
    """The first part of :func:`run_metrics` (its definitions and checks): the launch and
    held-shift metrics (with ``plain`` the plain band's too), and ``(t, engine, wheel,
    cvt_ratio, ratio, has_ratio, ratio source, reduction)`` for the rest."""
    t, engine, wheel = (_column(run, n) for n in ("time_s", "engine_speed_rpm",
                                                   "wheel_speed_rpm"))
    secondary = _column(run, "secondary_speed_rpm", required=False)
    keep = np.isfinite(t) & (t >= 0.0)
    if not keep.all():
        t, engine, wheel = t[keep], engine[keep], wheel[keep]
    steps = np.diff(t)
    if t.size < 2 or not np.all(steps > 0):
        raise SetupError("time_s must increase, with at least two samples at t >= 0",
                         key="time_s")
    if reduction is not None:
        reduction = _positive(reduction, "reduction")
    half = (int(round(smooth_s / (2.0 * finite_median(steps)))) if smooth_s and smooth_s > 0
            else 0)
    smoother = smoother or moving_median
    engine, wheel = smoother(engine, half), smoother(wheel, half)

    out: dict[str, object] = {}
    t_move = _crossing(t, wheel, move_threshold_rpm)
    out["launch_speed_rpm"] = _at(t, engine, t_move)
    out["move_time_s"] = t_move

    wheel_ok, engine_ok = np.isfinite(wheel), np.isfinite(engine)
    moving = wheel_ok & (wheel > move_threshold_rpm)
    cvt_ratio = np.full(t.shape, np.nan)
    if reduction is not None:
        cvt_ratio[moving] = engine[moving] / (wheel[moving] * reduction)
        source = "engine / (wheel x reduction)"
    elif secondary is not None:
        secondary = smoother(secondary[keep], half)
        cvt_ratio[moving] = engine[moving] / secondary[moving]
        source = "engine / secondary"
    else:
        source = "none (pass reduction)"
    cvt_ratio[~np.isfinite(cvt_ratio) | (cvt_ratio <= 0)] = np.nan
    # the held shift and the ratio extremes count from the ratio floor (a firmer grip)
    ratio = np.where(wheel_ok & (wheel >= ratio_floor_rpm), cvt_ratio, np.nan)
    ratio_ok = np.isfinite(ratio)
    has_ratio = bool(ratio_ok.any())

    band, band_source = _given_band(shift_band, ratio_range) or _band(
        (float(np.nanmin(ratio)), float(np.nanmax(ratio))) if has_ratio else (math.nan, math.nan),
        "observed" if has_ratio else "none")
    counted = ratio_ok & engine_ok
    in_band = counted & (ratio > band[0]) & (ratio < band[1])
    dt = np.diff(t, append=t[-1])
    if governed_speed_rpm is not None:
        governed = engine >= _positive(governed_speed_rpm, "governed_speed_rpm") * (1 - 1e-9)
        inside, on_governor = in_band & ~governed, in_band & governed
    else:
        governed, inside, on_governor = None, in_band, None
    if plain:
        plain = counted & (ratio > PLAIN_BAND[0]) & (ratio < PLAIN_BAND[1])
        if governed is not None:
            plain &= ~governed
        out["held_shift_1_3_speed_rpm"] = (finite_median(engine[plain]) if plain.any()
                                           else math.nan)
    held = engine[inside]
    median, spread = _held_statistics(held) if held.size else (math.nan, math.nan)
    out["held_shift_speed_rpm"] = median
    # the 90th less the 10th percentile
    out["held_shift_spread_rpm"] = spread
    out.update(held_shift_band=band, held_shift_band_source=band_source,
               held_shift_duration_s=float(np.sum(dt[inside])),
               held_shift_on_governor_s=(float(np.sum(dt[on_governor]))
                                         if on_governor is not None else 0.0))
    return out, (t, engine, wheel, cvt_ratio, ratio, has_ratio, source, reduction)


def run_metrics(run, *, reduction=None, wheel_thresholds_rpm=(100, 200, 300, 400),
                distance_times_s=(1, 2, 3, 5), wheel_radius=None, shift_band=None,
                ratio_range=None, governed_speed_rpm=None,
                move_threshold_rpm=MOVE_THRESHOLD_RPM,
                ratio_floor_rpm=RATIO_FLOOR_RPM, smooth_s=SMOOTH_S,
                ratio_bin_edges=RATIO_BIN_EDGES, smoother=None) -> dict:
    """Launch metrics of a logged or simulated run (definitions: module docstring).

    Parameters
    ----------
    run : Result, LogRun, mapping or DataFrame
        Columns ``time_s``, ``engine_speed_rpm``, ``wheel_speed_rpm`` (NaN allowed)
        and optionally ``secondary_speed_rpm``.
    reduction : float, optional
        Secondary-to-wheel reduction (8.32 on the Terps car) for the CVT ratio.
    wheel_thresholds_rpm : sequence of float
        Wheel speeds N for ``time_to_{N}_wheel_rpm_s`` (from time 0) and
        ``time_to_{N}_wheel_rpm_from_move_s`` (from the first movement).
    distance_times_s : sequence of float
        Times T for ``distance_at_{T}_s_m`` (needs ``wheel_radius``).
    wheel_radius : float or str, optional
        Rolling radius in m, or a quantity string such as ``"11.5 in"``.
    shift_band : tuple of float, optional
        Ratio band for the held shift speed, used as given.
    ratio_range : tuple of float, optional
        The CVT's ratio range; the band is 10 % inside it.
    governed_speed_rpm : float, optional
        The engine's governed speed: samples at or above it do not count toward the held
        shift speed (the governor sets the speed there).
    move_threshold_rpm, ratio_floor_rpm : float
        Wheel speed that counts as moving; wheel speed above which the ratio counts.
    smooth_s : float
        Moving-median window (0: none).
    ratio_bin_edges : sequence of float
        Edges of the shift-shape bins (:func:`ratio_bins`).
    smoother : callable, optional
        ``smoother(values, half)`` in place of :func:`moving_median` (the same values: the
        compiled path of :func:`cvtlab.simulate` passes its kernel).

    Returns
    -------
    dict
        ``launch_speed_rpm`` (engine speed when the wheels start to turn),
        ``move_time_s``, ``held_shift_speed_rpm``, ``held_shift_band``,
        ``held_shift_band_source``, ``held_shift_duration_s``,
        ``held_shift_1_3_speed_rpm``, the ratio bins (:func:`ratio_bin_keys`), the threshold
        times, ``distance_at_{T}_s_m``, ``lowest_ratio``, ``lowest_ratio_time_s``,
        ``max_engine_speed_rpm``, and the settings used. Unreached thresholds
        are NaN.

    Raises
    ------
    SetupError
        A required column is missing, time does not increase, or a bad option.

    Examples
    --------
    >>> t = np.linspace(0.0, 4.0, 401)
    >>> wheel = np.clip(200.0 * (t - 0.5), 0.0, None)
    >>> m = run_metrics({"time_s": t, "engine_speed_rpm": np.full_like(t, 3000.0),
    ...                  "wheel_speed_rpm": wheel}, reduction=8.32)
    >>> round(m["time_to_300_wheel_rpm_s"], 6), round(m["time_to_300_wheel_rpm_from_move_s"], 6)
    (2.0, 1.4)
    """
    out, (t, engine, wheel, cvt_ratio, ratio, has_ratio, source, reduction) = _launch(
        run, reduction=reduction, shift_band=shift_band, ratio_range=ratio_range,
        governed_speed_rpm=governed_speed_rpm, move_threshold_rpm=move_threshold_rpm,
        ratio_floor_rpm=ratio_floor_rpm, smooth_s=smooth_s, smoother=smoother, plain=True)
    t_move = out["move_time_s"]

    reached = {n: _crossing(t, wheel, float(n)) for n in wheel_thresholds_rpm}
    out.update({f"time_to_{n:g}_wheel_rpm_s": v for n, v in reached.items()})
    out.update({f"time_to_{n:g}_wheel_rpm_from_move_s": v - t_move for n, v in reached.items()})

    if wheel_radius is not None:
        radius = _positive(to_si(wheel_radius, "length") if isinstance(wheel_radius, str)
                           else wheel_radius, "wheel_radius")
        ok = np.isfinite(wheel)
        tw, speed = t[ok], wheel[ok] * RPM * radius
        travelled = np.concatenate(([0.0], np.cumsum(np.diff(tw) * (speed[1:] + speed[:-1]) / 2)))
        for when in distance_times_s:
            inside_run = tw.size > 1 and tw[0] <= when <= tw[-1]
            out[f"distance_at_{when:g}_s_m"] = (float(np.interp(when, tw, travelled))
                                                      if inside_run else math.nan)

    if has_ratio:
        k = int(np.nanargmin(ratio))
        out["lowest_ratio"], out["lowest_ratio_time_s"] = float(ratio[k]), float(t[k])
    else:
        out["lowest_ratio"] = out["lowest_ratio_time_s"] = math.nan
    out.update(ratio_bins(engine, cvt_ratio, tuple(ratio_bin_edges)))
    out["max_engine_speed_rpm"] = (float(np.nanmax(engine)) if np.isfinite(engine).any()
                                   else math.nan)
    out.update(ratio_source=source, reduction=reduction, move_threshold_rpm=move_threshold_rpm,
               ratio_floor_rpm=ratio_floor_rpm, smooth_s=smooth_s)
    return out


_LABELS = {"launch_speed_rpm": "launch speed (wheels start to turn)",
           "move_time_s": "wheels start to turn at",
           "held_shift_speed_rpm": "held shift speed (median in band)",
           "held_shift_band": "shift band (CVT ratio)",
           "held_shift_1_3_speed_rpm": "held shift speed (ratio 1 to 3)",
           "lowest_ratio": "lowest CVT ratio",
           "max_engine_speed_rpm": "max engine speed", "move_threshold_rpm": "moving from (wheel)",
           "ratio_floor_rpm": "ratio counted from (wheel)", "smooth_s": "median smoothing window"}


def format_metrics(metrics: Mapping) -> list[tuple[str, str]]:
    """Metrics as ``(label, text)`` rows for printing (e.g. by ``cvtlab log-metrics``).

    Parameters
    ----------
    metrics : dict
        As returned by :func:`run_metrics`.

    Returns
    -------
    list of tuple of str

    Examples
    --------
    >>> format_metrics({"launch_speed_rpm": 2651.2, "time_to_300_wheel_rpm_s": float("nan")})
    [('launch speed (wheels start to turn)', '2651 rpm'), ('time to 300 wheel rpm', 'not reached')]
    """
    rows = []
    for key, value in metrics.items():
        label = _LABELS.get(key)
        if label is None and key.startswith("ratio_bin_"):
            high, low = key[len("ratio_bin_"):].split("_")[:2]
            label = f"engine speed at ratio {high} to {low}"
        if label is None:
            label = key
            for unit in ("_rpm", "_s", "_m"):
                if key.endswith(unit):
                    label = key[: -len(unit)]
                    break
            label = label.replace("_", " ")
        if value is None:
            text = "-"
        elif isinstance(value, str):
            text = value
        elif isinstance(value, tuple | list):
            text = " to ".join(f"{v:.3g}" for v in value)
        elif not math.isfinite(value):
            text = "not reached" if key.startswith(("time_to", "distance", "move")) else "n/a"
        elif key.endswith("_rpm"):
            text = f"{value:.0f} rpm"
        elif key.endswith("_s"):
            text = f"{value:.2f} s"
        elif key.endswith("_m"):
            text = f"{value:.1f} m"
        else:
            text = f"{value:.3f}" if "ratio" in key else f"{value:g}"
        rows.append((label, text))
    return rows
