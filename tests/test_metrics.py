"""Run metrics: synthetic traces with known answers, NaN gaps, ratio bands, logged runs."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cvtlab.errors import SetupError
from cvtlab.io.logs import read_csv_log
from cvtlab.metrics import format_metrics, moving_median, run_metrics
from cvtlab.results import Result

from shared_data import TERPS

REDUCTION = 8.32
RADIUS = 0.3175  # 12.5 in
DATA = TERPS
needs_data = pytest.mark.skipif(
    not (DATA / "tunes.csv").is_file(),
    reason=f"Terps 2024 calibration logs not found at {DATA}")


def trace(t=None):
    """Engine: idle 2000 rpm to 0.2 s, ramp 1250 rpm/s to 3000 rpm at 1.0 s, then held.

    Wheel: 0 until 0.6 s, then 150 rpm/s up to 450 rpm (ratio 3000 / (450 x 8.32) = 0.801).
    """
    t = np.arange(601) / 100.0 if t is None else t
    engine = np.clip(2000.0 + 1250.0 * (t - 0.2), 2000.0, 3000.0)
    wheel = np.clip(150.0 * (t - 0.6), 0.0, 450.0)
    return {"time_s": t, "engine_speed_rpm": engine, "wheel_speed_rpm": wheel}


T_MOVE = 0.6 + 20.0 / 150.0  # the wheels reach 20 rpm
GX9 = (3.9, 0.9)


def same(a: dict, b: dict):
    assert a.keys() == b.keys()
    for key, value in a.items():
        if isinstance(value, float) and math.isnan(value):
            assert math.isnan(b[key]), key
        elif isinstance(value, float):
            assert b[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key
        else:
            assert b[key] == value, key


def test_known_answers():
    m = run_metrics(trace(), reduction=REDUCTION, ratio_range=GX9, wheel_radius=RADIUS)
    assert m["move_time_s"] == pytest.approx(T_MOVE)
    assert m["launch_speed_rpm"] == pytest.approx(2000.0 + 1250.0 * (T_MOVE - 0.2))
    for n in (100, 200, 300, 400):
        assert m[f"time_to_{n}_wheel_rpm_s"] == pytest.approx(0.6 + n / 150.0, abs=1e-9)
        assert m[f"time_to_{n}_wheel_rpm_from_move_s"] == pytest.approx(n / 150.0 - 20 / 150.0)
    # in the GX9 band (0.99, 3.51) the engine is held at 3000 rpm throughout
    assert m["held_shift_band"] == pytest.approx((0.99, 3.51))
    assert m["held_shift_band_source"] == "ratio_range"
    assert m["held_shift_speed_rpm"] == 3000.0
    entered = 0.6 + 3000.0 / (3.51 * REDUCTION) / 150.0  # ratio falls below 3.51
    left = 0.6 + 3000.0 / (0.99 * REDUCTION) / 150.0  # ... and below 0.99
    assert m["held_shift_duration_s"] == pytest.approx(left - entered, abs=0.02)
    assert m["lowest_ratio"] == pytest.approx(3000.0 / (450.0 * REDUCTION))
    assert m["lowest_ratio_time_s"] == pytest.approx(3.6)
    assert m["max_engine_speed_rpm"] == 3000.0
    for when in (1, 2, 3, 5):
        moving = min(when, 3.6) - 0.6
        revs = 150.0 * moving**2 / 2.0 + 450.0 * max(when - 3.6, 0.0)  # rpm x s
        assert m[f"distance_at_{when}_s_m"] == pytest.approx(revs / 60 * 2 * math.pi * RADIUS)
    assert m["ratio_source"] == "engine / (wheel x reduction)"
    assert m["move_threshold_rpm"] == 20.0


def test_result_dataframe_and_dict_agree():
    columns = trace()
    direct = run_metrics(columns, reduction=REDUCTION)
    same(direct, run_metrics(Result(columns=dict(columns), summary={}, meta={}),
                             reduction=REDUCTION))
    pd = pytest.importorskip("pandas")
    same(direct, run_metrics(pd.DataFrame(columns), reduction=REDUCTION))


def test_logged_run_through_the_same_function(tmp_path):
    """A trace written as a CSV log and read back gives the same metrics."""
    columns = trace()
    path = tmp_path / "synthetic.csv"
    rows = ["t_ms,engine [rpm],wheel [rpm]"] + [
        f"{1000 * t:.0f},{e:.6f},{w:.6f}" for t, e, w in zip(*columns.values(), strict=True)]
    path.write_text("\n".join(rows) + "\n")
    run = read_csv_log(path, {"time": "t", "engine_speed": "engine", "wheel_speed": "wheel"})
    same(run_metrics(columns, reduction=REDUCTION, ratio_range=GX9),
         run_metrics(run, reduction=REDUCTION, ratio_range=GX9))


def test_nan_gaps():
    columns = trace()
    t = columns["time_s"]
    wheel, engine = columns["wheel_speed_rpm"].copy(), columns["engine_speed_rpm"].copy()
    wheel[(t > 2.5) & (t < 2.7)] = np.nan  # the 300 rpm crossing (2.6 s) is inside the gap
    engine[(t > 1.5) & (t < 1.8)] = np.nan
    engine[:3] = np.nan
    gappy = {"time_s": t, "engine_speed_rpm": engine, "wheel_speed_rpm": wheel}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no all-NaN slice warnings
        m = run_metrics(gappy, reduction=REDUCTION, ratio_range=GX9, wheel_radius=RADIUS)
    assert m["time_to_300_wheel_rpm_s"] == pytest.approx(2.6)  # linear across the gap
    assert m["held_shift_speed_rpm"] == 3000.0
    assert m["launch_speed_rpm"] == pytest.approx(2000.0 + 1250.0 * (T_MOVE - 0.2))
    clean = run_metrics(trace(), reduction=REDUCTION, wheel_radius=RADIUS)
    assert m["distance_at_3_s_m"] == pytest.approx(clean["distance_at_3_s_m"], rel=1e-3)
    assert m["lowest_ratio"] == pytest.approx(clean["lowest_ratio"])
    # all-NaN wheel: metrics are NaN, not errors
    empty = run_metrics({**gappy, "wheel_speed_rpm": np.full(t.size, np.nan)}, reduction=8.32)
    assert math.isnan(empty["launch_speed_rpm"]) and math.isnan(empty["lowest_ratio"])
    assert math.isnan(empty["held_shift_speed_rpm"])


def test_spikes_are_smoothed_out():
    columns = trace()
    spiky = {k: v.copy() for k, v in columns.items()}
    spiky["wheel_speed_rpm"][500] *= 1.5  # a one-sample wheel spike at 5 s
    spiky["engine_speed_rpm"][300] = 6000.0
    smooth = run_metrics(spiky, reduction=REDUCTION)
    assert smooth["lowest_ratio"] == pytest.approx(3000.0 / (450.0 * REDUCTION))
    assert smooth["max_engine_speed_rpm"] == 3000.0
    raw = run_metrics(spiky, reduction=REDUCTION, smooth_s=0)
    assert raw["lowest_ratio"] == pytest.approx(3000.0 / (675.0 * REDUCTION))
    assert raw["max_engine_speed_rpm"] == 6000.0


def test_ratio_band_choices():
    columns = trace()
    given_band = run_metrics(columns, reduction=REDUCTION, shift_band=(2.0, 1.0))
    assert given_band["held_shift_band"] == (1.0, 2.0)
    assert given_band["held_shift_band_source"] == "given"
    flipped = run_metrics(columns, reduction=REDUCTION, ratio_range=(0.9, 3.9))
    assert flipped["held_shift_band"] == pytest.approx((0.99, 3.51))
    observed = run_metrics(columns, reduction=REDUCTION)
    t, e, w = columns.values()
    turning = w >= 50.0
    ratio = e[turning] / (w[turning] * REDUCTION)
    assert observed["held_shift_band_source"] == "observed"
    assert observed["held_shift_band"] == pytest.approx((1.1 * ratio.min(), 0.9 * ratio.max()))
    # the observed band reaches into the launch slip (ratio ~6.9 at 50 rpm): engine below 3000
    inside = (ratio > 1.1 * ratio.min()) & (ratio < 0.9 * ratio.max())
    assert observed["held_shift_speed_rpm"] == np.median(e[turning][inside])
    # the ratio from a secondary column when no reduction is given
    secondary = run_metrics({**columns, "secondary_speed_rpm": w * REDUCTION})
    assert secondary["ratio_source"] == "engine / secondary"
    assert secondary["lowest_ratio"] == pytest.approx(observed["lowest_ratio"])
    none = run_metrics(columns)
    assert none["ratio_source"].startswith("none") and math.isnan(none["lowest_ratio"])
    assert none["launch_speed_rpm"] == pytest.approx(observed["launch_speed_rpm"])


def test_negative_times_and_non_uniform_grid():
    base = run_metrics(trace(), reduction=REDUCTION)
    t = np.r_[np.linspace(-1.0, -0.01, 100), np.arange(601) / 100.0]
    padded = trace(t)
    padded["engine_speed_rpm"][t < 0] = 1500.0  # before time 0: ignored
    same(base, run_metrics(padded, reduction=REDUCTION))
    rng = np.random.default_rng(1)
    uneven = np.unique(np.r_[0.0, np.sort(rng.uniform(0.0, 6.0, 900)), 6.0])
    m = run_metrics(trace(uneven), reduction=REDUCTION)
    assert m["time_to_300_wheel_rpm_s"] == pytest.approx(2.6, abs=1e-9)
    assert m["move_time_s"] == pytest.approx(T_MOVE, abs=1e-9)


def test_unreached_thresholds_and_formatting():
    m = run_metrics(trace(), reduction=REDUCTION, wheel_thresholds_rpm=(300, 500),
                    distance_times_s=(2.5, 10), wheel_radius="12.5 in")
    assert math.isnan(m["time_to_500_wheel_rpm_s"])
    assert math.isnan(m["distance_at_10_s_m"]) and m["distance_at_2.5_s_m"] > 0
    rows = dict(format_metrics(m))
    assert rows["time to 500 wheel rpm"] == "not reached"
    assert rows["time to 300 wheel rpm"] == "2.60 s"
    assert rows["launch speed (wheels start to turn)"] == "2667 rpm"
    assert rows["held shift speed (median in band)"].endswith(" rpm")
    assert rows["lowest CVT ratio"] == "0.801"
    assert rows["distance at 2.5 s"].endswith(" m")
    assert all(isinstance(a, str) and isinstance(b, str) for a, b in format_metrics(m))


def test_bad_input():
    columns = trace()
    with pytest.raises(SetupError, match="wheel_speed_rpm"):
        run_metrics({"time_s": columns["time_s"], "engine_speed_rpm": columns["time_s"]})
    with pytest.raises(SetupError, match="time_s"):
        run_metrics({**columns, "time_s": columns["time_s"][::-1]})
    with pytest.raises(SetupError, match="reduction"):
        run_metrics(columns, reduction=-8.32)
    with pytest.raises(SetupError, match="wheel_radius"):
        run_metrics(columns, wheel_radius=0.0)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1e4, 1e4), min_size=1, max_size=60),
       st.lists(st.integers(0, 59), max_size=6), st.integers(0, 8))
def test_moving_median_keeps_monotone_traces(values, holes, half):
    x = np.sort(np.asarray(values))
    for i in holes:
        if i < x.size:
            x[i] = np.nan
    out = moving_median(x, half)
    assert np.array_equal(np.isnan(out), np.isnan(x))
    assert np.array_equal(out[np.isfinite(x)], x[np.isfinite(x)])


@settings(max_examples=80, deadline=None)
@given(st.lists(st.one_of(st.floats(-1e4, 1e4), st.sampled_from([0.0, 1.0, np.nan, np.inf])),
                min_size=1, max_size=60), st.integers(0, 8))
def test_moving_median_is_the_window_median(values, half):
    """Each finite sample becomes np.median of the widest centred window of finite samples
    (at most 2 half + 1) around it: the definition, point by point."""
    x = np.asarray(values, float)
    expected = x.copy()
    for i in np.flatnonzero(np.isfinite(x)):
        h = 0
        while (h < half and i - h - 1 >= 0 and i + h + 1 < x.size
               and np.isfinite(x[i - h - 1: i + h + 2]).all()):
            h += 1
        if half >= 1 and x.size >= 3:
            expected[i] = np.median(x[i - h: i + h + 1])
    assert np.array_equal(moving_median(x, half), expected, equal_nan=True)


#: validation/terps-2024/README.md, "What the calibration runs show", per tune: the belt
#: grabs near 2600-2700 rpm; the engine holds about 3000 rpm (38/6) or 3200 rpm (28/4) while
#: the ratio falls to about 0.8; 300 wheel rpm ~2.0 s (38/6) or ~2.3 s (28/4) after the
#: wheels start to turn. Bands: those figures widened by the run-to-run scatter the README
#: gives (held 15-60 rpm sd, t300 0.05-0.1 s) and by idle (tune4-1 idles at 2220 rpm and
#: launches at 2820 rpm).
README_BANDS = {
    "tune1": {"launch": (2450, 2750), "held": (2900, 3100), "t300": (1.8, 2.3),
              "ratio": (0.75, 0.85), "max": 3400},
    "tune4": {"launch": (2450, 2900), "held": (3100, 3350), "t300": (2.15, 2.7),
              "ratio": (0.8, 0.95), "max": 3600},
}


@needs_data
def test_calibration_runs_match_the_readme():
    from cvtlab.io.logs import calibration_logs

    print()
    print(f"{'run':20s} {'launch':>7s} {'held':>6s} {'held GX9':>8s} {'t300':>6s} "
          f"{'t300 mv':>7s} {'low ratio':>9s}")
    seen = set()
    for run, tune in calibration_logs(DATA):
        m = run_metrics(run, reduction=REDUCTION)
        gx9 = run_metrics(run, reduction=REDUCTION, ratio_range=GX9)
        print(f"{tune['logfile']:20s} {m['launch_speed_rpm']:7.0f} "
              f"{m['held_shift_speed_rpm']:6.0f} {gx9['held_shift_speed_rpm']:8.0f} "
              f"{m['time_to_300_wheel_rpm_s']:6.2f} {m['time_to_300_wheel_rpm_from_move_s']:7.2f} "
              f"{m['lowest_ratio']:9.3f}")
        band = README_BANDS[tune["logfile"].split("-")[3]]
        seen.add(tune["logfile"].split("-")[3])
        assert band["launch"][0] <= m["launch_speed_rpm"] <= band["launch"][1]
        assert band["held"][0] <= m["held_shift_speed_rpm"] <= band["held"][1]
        assert band["held"][0] <= gx9["held_shift_speed_rpm"] <= band["held"][1]
        assert band["t300"][0] <= m["time_to_300_wheel_rpm_from_move_s"] <= band["t300"][1]
        assert band["ratio"][0] <= m["lowest_ratio"] <= band["ratio"][1]
        assert 0.1 <= m["move_time_s"] <= 0.35
        assert m["max_engine_speed_rpm"] < band["max"]
    assert seen == set(README_BANDS)


# --- the shape of the shift: engine rpm in CVT-ratio bins (issue 10) ------------------------

def _shape_trace(step=0.001):
    """Engine 2500 -> 3500 rpm linearly over 0..5 s; wheel 0 -> 500 rpm linearly: the ratio
    falls monotonically in time, from infinity to 3500 / (500 x 8.32) = 0.84."""
    t = np.arange(0.0, 5.0 + step / 2, step)
    engine = 2500.0 + 200.0 * t
    wheel = 100.0 * t
    return {"time_s": t, "engine_speed_rpm": engine, "wheel_speed_rpm": wheel}


def test_ratio_bins_have_the_known_medians():
    from cvtlab.metrics import RATIO_BIN_EDGES, ratio_bin_keys

    run = _shape_trace()
    m = run_metrics(run, reduction=REDUCTION, smooth_s=0.0)

    def time_at(ratio):
        # r = (2500 + 200 t) / (100 t x 8.32)  =>  t = 2500 / (832 r - 200)
        return 2500.0 / (100.0 * REDUCTION * ratio - 200.0)

    t_move, t_end = 0.2, 5.0  # the wheels pass 20 rpm at 0.2 s; the trace ends at 5 s
    for key, high, low in zip(ratio_bin_keys(), RATIO_BIN_EDGES[:-1], RATIO_BIN_EDGES[1:],
                              strict=True):
        # the ratio falls with time: the bin is the interval (t(high), t(low)], clipped to
        # the moving part; e is linear in t, so its median is e at the interval's middle
        start, stop = max(time_at(high), t_move), min(time_at(low), t_end)
        if stop <= start:
            assert math.isnan(m[key]), key
            continue
        expected = 2500.0 + 200.0 * 0.5 * (start + stop)
        assert m[key] == pytest.approx(expected, abs=0.2), key  # one 1 ms sample's worth


def test_ratio_bins_ignore_creep_and_need_three_samples():
    from cvtlab.metrics import ratio_bin_keys, ratio_bins

    # below 20 wheel rpm nothing counts: a creeping wheel at a huge ratio is no bin
    t = np.arange(0.0, 2.0, 0.01)
    creep = {"time_s": t, "engine_speed_rpm": np.full_like(t, 2600.0),
             "wheel_speed_rpm": np.full_like(t, 15.0)}
    m = run_metrics(creep, reduction=REDUCTION)
    assert all(math.isnan(m[k]) for k in ratio_bin_keys())
    # two samples in a bin are not enough; three are
    engine = np.array([3000.0, 3100.0, 3200.0, 3300.0, 3400.0])
    ratio = np.array([2.9, 2.8, 2.2, 2.1, 2.05])
    bins = ratio_bins(engine, ratio)
    assert math.isnan(bins["ratio_bin_3_2.5_engine_speed_rpm"])
    assert bins["ratio_bin_2.5_2_engine_speed_rpm"] == 3300.0
    # edges: a sample exactly on an edge belongs to the bin below it (high >= r > low)
    edge = ratio_bins([1.0, 2.0, 3.0, 4.0], [2.5, 2.5, 2.5, 2.6])
    assert edge["ratio_bin_2.5_2_engine_speed_rpm"] == 2.0
    with pytest.raises(SetupError, match="decreasing"):
        ratio_bins(engine, ratio, (2.0, 3.0))


def test_plain_band_held_is_the_median_over_ratio_1_to_3():
    run = _shape_trace()
    m = run_metrics(run, reduction=REDUCTION, smooth_s=0.0)
    e, w = run["engine_speed_rpm"], run["wheel_speed_rpm"]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = e / (w * REDUCTION)
    inside = (w >= 50.0) & (ratio > 1.0) & (ratio < 3.0)  # the 50 rpm ratio floor
    assert m["held_shift_1_3_speed_rpm"] == pytest.approx(float(np.median(e[inside])))


def test_finite_median_is_numpys_median():
    from cvtlab.metrics import finite_median

    rng = np.random.default_rng(5)
    for _ in range(500):
        n = int(rng.integers(1, 60))
        values = np.round(rng.normal(3000.0, 200.0, n), int(rng.integers(0, 3)))  # ties
        assert finite_median(values) == float(np.median(values))
