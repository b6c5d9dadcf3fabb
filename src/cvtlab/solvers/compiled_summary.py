"""The compiled summary of a time-domain run (numba; the optional ``fast`` extra).

Two kernels of :func:`cvtlab.solvers.simulate_output._summary` on the compiled path, each
the twin of the reference's numpy or Python code, the same operations in the same order,
hence the same numbers bit for bit (``tests/test_compiled.py``):

* :func:`launch_metrics`: the launch and held-shift metrics of
  :func:`cvtlab.metrics.run_metrics` (what the summary reports of them) in one pass over
  the columns: the time filter, the moving median, the threshold crossing, the CVT ratio,
  the shift band, the median and the percentiles of the held engine speed (by one sort of
  the held samples: the order statistics numpy's partition finds), the sums of the held
  time (numpy's pairwise summation, :func:`pairwise_sum`).
* :func:`crossing_root`: :func:`cvtlab.numerics.brent` on one component of a segment's
  dense output (:func:`cvtlab.solvers.compiled_integrate.dense_at`), the root search of
  ``_first_crossing`` in one call instead of ~10 Python-level dense evaluations.
* :func:`column_scan`: the maxima and the speed marks' first samples of the columns, one
  pass; :func:`engine_speed`: the engagement speed (dense output and right-hand side in one
  call).

Only :class:`cvtlab.solvers.simulate_compiled.CompiledModel` imports this module (it
imports numba), when the compiled path's summary first runs.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cvtlab.solvers.compiled_integrate import dense_at, step_of
from cvtlab.solvers.compiled_rhs import A_WE, N_AUX, evaluate

#: :func:`launch_metrics`' status: the metrics are there; the time column does not increase
#: (or has fewer than two samples at t >= 0: the reference raises its error)
OK, BAD_TIME = 0, 1


@njit(cache=True)
def _block_sum(x, lo, n):
    """numpy's pairwise sum of a block of ``n <= 128`` samples from ``x[lo]``: 8
    accumulators (fewer than 8 samples: one)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += x[i]
        return res
    r0, r1, r2, r3 = x[lo], x[lo + 1], x[lo + 2], x[lo + 3]
    r4, r5, r6, r7 = x[lo + 4], x[lo + 5], x[lo + 6], x[lo + 7]
    i = 8
    stop = n - n % 8
    while i < stop:
        j = lo + i
        r0 += x[j]
        r1 += x[j + 1]
        r2 += x[j + 2]
        r3 += x[j + 3]
        r4 += x[j + 4]
        r5 += x[j + 5]
        r6 += x[j + 6]
        r7 += x[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += x[lo + i]
        i += 1
    return res


@njit(cache=True)
def pairwise_sum(x, lo, n):
    """``np.sum(x[lo:lo + n])`` with numpy's own pairwise summation (blocks of up to 128
    samples, :func:`_block_sum`; longer runs split in halves of a multiple of 8, summed
    left + right), hence its rounding. The recursion is unrolled into a stack (a recursive
    kernel does not survive numba's disk cache)."""
    if n <= 128:
        return _block_sum(x, lo, n)
    # frames: start, length, stage (0 new, 1 left half pending, 2 right half pending) and
    # the left half's sum
    starts, lengths = np.empty(64, np.int64), np.empty(64, np.int64)
    stages, lefts = np.zeros(64, np.int64), np.empty(64)
    starts[0], lengths[0], stages[0] = lo, n, 0
    top = 0
    value = 0.0
    returning = False
    while True:
        if returning:
            if top < 0:
                return value
            if stages[top] == 1:
                lefts[top], stages[top] = value, 2
                half = lengths[top] // 2
                half -= half % 8
                top += 1
                starts[top], lengths[top] = starts[top - 1] + half, lengths[top - 1] - half
                stages[top] = 0
                returning = False
            else:
                value = lefts[top] + value
                top -= 1
            continue
        if lengths[top] <= 128:
            value = _block_sum(x, starts[top], lengths[top])
            top -= 1
            returning = True
            continue
        half = lengths[top] // 2
        half -= half % 8
        stages[top] = 1
        top += 1
        starts[top], lengths[top], stages[top] = starts[top - 1], half, 0


@njit(cache=True)
def _median_sorted(x, n):
    """:func:`cvtlab.metrics.finite_median` of the sorted ``x[:n]``."""
    k = n // 2
    if n % 2:
        return x[k]
    return (x[k - 1] + x[k]) / 2.0


@njit(cache=True)
def _half_window(smooth_s, step):
    """``int(round(smooth_s / (2 step)))`` (Python's round: half to even)."""
    x = smooth_s / (2.0 * step)
    r = math.floor(x)
    if x - r > 0.5 or (x - r == 0.5 and r % 2.0 != 0.0):
        r += 1.0
    return int(r)


@njit(cache=True)
def _percentile_sorted(x, n, q):
    """``np.percentile`` (linear) of the sorted ``x[:n]`` at the fraction ``q`` (the very
    arithmetic of numpy's ``_lerp``)."""
    v = (n - 1) * q
    if v >= n - 1:
        return x[n - 1]
    below = math.floor(v)
    i = int(below)
    a, b = x[i], x[i + 1]
    gamma = v - below
    diff = b - a
    if gamma >= 0.5:
        return b - diff * (1.0 - gamma)
    return a + diff * gamma


@njit(cache=True)
def _window_median(x, i, h, window):
    """The median of ``x[i - h .. i + h]`` (finite): ``x[i]`` if the window is monotone,
    else by an insertion sort into ``window``."""
    rising = falling = True
    for j in range(i - h, i + h):
        rising &= x[j + 1] >= x[j]
        falling &= x[j + 1] <= x[j]
    if rising or falling:
        return x[i]
    for j in range(2 * h + 1):
        value = x[i - h + j]
        m = j
        while m > 0 and window[m - 1] > value:
            window[m] = window[m - 1]
            m -= 1
        window[m] = value
    return window[h]


@njit(cache=True)
def smooth(x, half):
    """:func:`cvtlab.metrics.moving_median`'s values: the centred moving median over
    ``2 half + 1`` samples, shrinking symmetrically at the ends and next to a non-finite
    sample (which stays).

    A monotone window is its own sorted order, its median its middle sample: a window is
    not monotone only if it holds both a rising and a falling step, hence both steps of
    one turn of the trace (a rising step ``a`` and the next falling one ``b``, or the
    reverse, with level steps between). Of a finite trace only the windows about its turns
    are sorted (those of a turn are consecutive: each from the last by one insertion),
    found in one scan of the steps; with a non-finite sample, :func:`_smooth_general`."""
    n = x.size
    out = x.copy()
    if half < 1 or n < 3:
        return out
    finite = True
    for i in range(n):
        finite &= math.isfinite(x[i])
    if not finite or n < 2 * half + 1:
        return _smooth_general(x, half)
    window = np.empty(2 * half + 1)
    for i in range(1, half):  # the shrunken windows at the ends
        out[i] = _window_median(x, i, i, window)
        out[n - 1 - i] = _window_median(x, n - 1 - i, i, window)
    size = 2 * half + 1
    done = half - 1  # the interior samples (half <= i <= n - 1 - half) are done up to here
    last, sign = -1, 0  # the last non-level step and its sign
    for j in range(n - 1):
        if x[j + 1] > x[j]:
            turn = sign < 0
            step = 1
        elif x[j + 1] < x[j]:
            turn = sign > 0
            step = -1
        else:
            continue
        if turn:  # the windows holding the steps last and j: i - half <= last, j < i + half
            first, stop = max(j - half + 1, done + 1), min(last + half, n - 1 - half)
            for i in range(first, stop + 1):
                if i == done + 1 and done >= half:
                    # the window slides by one: drop x[i - half - 1], insert x[i + half]
                    old, new = x[i - half - 1], x[i + half]
                    m = 0
                    while window[m] != old:
                        m += 1
                    while m + 1 < size and window[m + 1] < new:
                        window[m] = window[m + 1]
                        m += 1
                    while m > 0 and window[m - 1] > new:
                        window[m] = window[m - 1]
                        m -= 1
                    window[m] = new
                else:
                    for k in range(size):  # insertion sort of x[i - half .. i + half]
                        value = x[i - half + k]
                        m = k
                        while m > 0 and window[m - 1] > value:
                            window[m] = window[m - 1]
                            m -= 1
                        window[m] = value
                out[i] = window[half]
                done = i
        last, sign = j, step
    return out


@njit(cache=True)
def _smooth_general(x, half):
    """:func:`smooth` of any trace (non-finite samples too): each window checked for
    monotony (its median then its middle sample), any other sorted."""
    n = x.size
    out = x.copy()
    if half < 1 or n < 3:
        return out
    window = np.empty(2 * half + 1)
    finite = True
    for i in range(n):
        finite &= math.isfinite(x[i])
    # the reach of each window: to the ends, and to the nearest non-finite sample
    if finite:
        before = after = np.empty(0, np.int64)
    else:
        before, after = np.empty(n, np.int64), np.empty(n, np.int64)
        last = -1
        for i in range(n):
            if not math.isfinite(x[i]):
                last = i
            before[i] = i - last - 1
        last = n
        for i in range(n - 1, -1, -1):
            if not math.isfinite(x[i]):
                last = i
            after[i] = last - i - 1
    size = 0  # the length of the sorted window of the previous sample (0: none)
    # the last rising and the last falling step x[j + 1] - x[j] of those j < scanned
    rise = fall = -1
    scanned = 0
    for i in range(n):
        h = min(i, n - 1 - i, half) if finite else min(before[i], after[i], half)
        if h < 1:
            size = 0
            continue
        while scanned < i + h:  # the window's steps: j = i - h ... i + h - 1
            if x[scanned + 1] > x[scanned]:
                rise = scanned
            elif x[scanned + 1] < x[scanned]:
                fall = scanned
            scanned += 1
        if rise < i - h or fall < i - h:
            size = 0
            continue  # out[i] = x[i], the middle of the sorted window
        if size == 2 * h + 1:
            # the window slides by one: drop x[i - h - 1], insert x[i + h] (sorted)
            old, new = x[i - h - 1], x[i + h]
            m = 0
            while window[m] != old:
                m += 1
            while m + 1 < size and window[m + 1] < new:
                window[m] = window[m + 1]
                m += 1
            while m > 0 and window[m - 1] > new:
                window[m] = window[m - 1]
                m -= 1
            window[m] = new
        else:
            size = 2 * h + 1
            for j in range(size):  # insertion sort of x[i - h .. i + h]
                value = x[i - h + j]
                m = j
                while m > 0 and window[m - 1] > value:
                    window[m] = window[m - 1]
                    m -= 1
                window[m] = value
        out[i] = window[h]
    return out


@njit(cache=True)
def _crossing(t, x, level):
    """:func:`cvtlab.metrics._crossing`: the first time ``x`` reaches ``level``,
    interpolated from the last finite sample below (NaN if never)."""
    for i in range(x.size):
        if x[i] >= level:
            for j in range(i - 1, -1, -1):
                if math.isfinite(x[j]):
                    return t[j] + (level - x[j]) / (x[i] - x[j]) * (t[i] - t[j])
            return t[i]
    return math.nan


@njit(cache=True)
def _interp_finite(when, t, x):
    """:func:`cvtlab.metrics._at`: ``np.interp(when, t[ok], x[ok])`` over the finite
    ``x`` (NaN if none or ``when`` is not finite), numpy's arithmetic."""
    if not math.isfinite(when):
        return math.nan
    first, last = 0, x.size - 1
    while first <= last and not math.isfinite(x[first]):
        first += 1
    if first > last:
        return math.nan
    while not math.isfinite(x[last]):
        last -= 1
    if when < t[first]:
        return x[first]
    if when >= t[last]:
        return x[last]
    # j: the last finite sample at or before ``when``, k the next finite one
    lo, hi = first, last  # t[lo] <= when < t[hi]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if t[mid] <= when:
            lo = mid
        else:
            hi = mid
    j = lo
    while not math.isfinite(x[j]):
        j -= 1
    if t[j] == when:
        return x[j]
    k = lo + 1
    while not math.isfinite(x[k]):
        k += 1
    slope = (x[k] - x[j]) / (t[k] - t[j])
    value = slope * (when - t[j]) + x[j]
    if math.isnan(value):
        value = slope * (when - t[k]) + x[k]
        if math.isnan(value) and x[j] == x[k]:
            value = x[j]
    return value


@njit(cache=True, error_model="numpy")  # x / 0 is inf or NaN (and left out), no raise
def launch_metrics(time, engine_rpm, wheel_rpm, smooth_s, move_threshold, ratio_floor,
                   reduction, band_low, band_high, governed):
    """The launch and held-shift metrics of :func:`cvtlab.metrics.run_metrics` with a
    ``reduction`` and a known band ``(band_low, band_high)``, ``governed`` the engine speed
    (rpm, already less the 1e-9 margin; inf: none) from which a sample is governed.

    Returns ``(status, launch_speed_rpm, move_time_s, held_shift_speed_rpm,
    held_shift_spread_rpm, held_shift_duration_s, held_shift_on_governor_s)`` (NaN where
    run_metrics has NaN; ``status`` :data:`BAD_TIME`: nothing computed)."""
    nan = math.nan
    n = 0
    for i in range(time.size):
        n += math.isfinite(time[i]) & (time[i] >= 0.0)
    if n < 2:
        return BAD_TIME, nan, nan, nan, nan, nan, nan
    if n == time.size:
        t, engine, wheel = time, engine_rpm, wheel_rpm
    else:  # the samples at t >= 0
        t, engine, wheel = np.empty(n), np.empty(n), np.empty(n)
        m = 0
        for i in range(time.size):
            if math.isfinite(time[i]) and time[i] >= 0.0:
                t[m], engine[m], wheel[m] = time[i], engine_rpm[i], wheel_rpm[i]
                m += 1
    shortest, longest = math.inf, -math.inf
    increasing = True
    for i in range(n - 1):
        step = t[i + 1] - t[i]
        increasing &= step > 0.0
        shortest, longest = min(shortest, step), max(longest, step)
    if not increasing:
        return BAD_TIME, nan, nan, nan, nan, nan, nan
    half = 0
    if smooth_s > 0.0:
        # the window of the median step: that of the shortest and of the longest step
        # where they agree (it is monotone in the step), else the median's own
        half = _half_window(smooth_s, shortest)
        if _half_window(smooth_s, longest) != half:
            half = _half_window(smooth_s, np.median(t[1:] - t[:-1]))
    engine, wheel = smooth(engine, half), smooth(wheel, half)
    t_move = _crossing(t, wheel, move_threshold)
    launch = _interp_finite(t_move, t, engine)
    held = np.empty(n)
    inside = np.empty(n)
    on_governor = np.empty(n)
    n_held = n_inside = n_governor = 0
    for i in range(n):
        # the CVT ratio where the wheels move (and above the ratio floor), finite and > 0,
        # strictly inside the band, with a finite engine speed (one test, no branches)
        w, e = wheel[i], engine[i]
        ratio = e / (w * reduction)
        if not ((w > move_threshold) & (w >= ratio_floor) & math.isfinite(w)
                & math.isfinite(ratio) & (ratio > 0.0) & (ratio > band_low)
                & (ratio < band_high) & math.isfinite(e)):
            continue
        dt = t[i + 1] - t[i] if i < n - 1 else 0.0  # np.diff(t, append=t[-1])
        if e >= governed:
            on_governor[n_governor] = dt
            n_governor += 1
        else:
            held[n_held] = e
            inside[n_inside] = dt
            n_held += 1
            n_inside += 1
    median = spread = nan
    if n_held:
        held = np.sort(held[:n_held])
        median = _median_sorted(held, n_held)
        spread = (_percentile_sorted(held, n_held, 90 / 100)
                  - _percentile_sorted(held, n_held, 10 / 100))
    return (OK, launch, t_move, median, spread, pairwise_sum(inside, 0, n_inside),
            pairwise_sum(on_governor, 0, n_governor))


@njit(cache=True)
def crossing_root(ends, t_olds, hs, y_olds, Qs, component, scale, level, lo, hi, xtol):
    """The first time in ``[lo, hi]`` that the dense ``component`` (x ``scale``) reaches
    ``level``, as ``_first_crossing`` finds it: ``lo`` if it is there already, ``hi`` if
    not yet, else :func:`cvtlab.numerics.brent` (its defaults but ``xtol``); NaN when
    Brent does not converge (the caller's Python search then says so)."""
    y = np.empty(y_olds.shape[1])
    j = step_of(ends, ends.size, lo)
    dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], lo, y)
    fa = y[component] * scale - level
    if fa >= 0.0:
        return lo
    j = step_of(ends, ends.size, hi)
    dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], hi, y)
    fb = y[component] * scale - level
    if fb < 0.0:
        return hi
    if fb == 0.0:
        return hi
    rtol = 4.0 * np.finfo(np.float64).eps
    a, b = lo, hi
    c, fc = a, fa
    d = e = b - a
    for _ in range(200):
        if (fb > 0) == (fc > 0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * rtol * abs(b) + 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:  # secant
                p, q = 2.0 * m * s, 1.0 - s
            else:  # inverse quadratic interpolation
                q, r = fa / fc, fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0:
                q = -q
            p = abs(p)
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e, d = d, p / q
            else:
                d = e = m
        else:
            d = e = m
        a, fa = b, fb
        b += d if abs(d) > tol else math.copysign(tol, m)
        j = step_of(ends, ends.size, b)
        dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], b, y)
        fb = y[component] * scale - level
    return math.nan


@njit(cache=True)
def column_scan(v, rpm, capacity, slip_speed, locked, levels):
    """:func:`cvtlab.solvers.simulate_output.column_scan` in one pass: ``(max v, max rpm,
    max |slip speed| x (not locked) where the capacity is > 0 (0: never), the first sample
    with ``v >= level`` of each of the increasing levels (-1: none))``; NaN propagates to
    the maxima (each a maximum of exact values: the order of the comparisons is free)."""
    firsts = np.full(levels.size, -1, np.int64)
    k = 0
    v_max = rpm_max = slip_max = -math.inf
    v_nan = rpm_nan = slip_nan = clamped = False
    for i in range(v.size):
        x, r = v[i], rpm[i]
        while k < levels.size and x >= levels[k]:
            firsts[k] = i
            k += 1
        v_max = x if x > v_max else v_max
        rpm_max = r if r > rpm_max else rpm_max
        v_nan |= x != x
        rpm_nan |= r != r
        on = capacity[i] > 0
        slip = abs(slip_speed[i]) * (1.0 if locked[i] == 0 else 0.0)
        slip_max = slip if on & (slip > slip_max) else slip_max
        slip_nan |= on & (slip != slip)
        clamped |= on
    return (math.nan if v_nan else v_max, math.nan if rpm_nan else rpm_max,
            (math.nan if slip_nan else slip_max) if clamped else 0.0, firsts)


@njit(cache=True)
def engine_speed(ends, t_olds, hs, y_olds, Qs, t, mode, data):
    """The engine speed (rad/s) at ``t`` of a segment in ``mode``: the right-hand side's
    (:func:`cvtlab.solvers.compiled_rhs.evaluate`, as ``CompiledModel.evaluate``) at the
    states of its dense output there."""
    y = np.empty(y_olds.shape[1])
    j = step_of(ends, ends.size, t)
    dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], t, y)
    dy, aux = np.empty(y.size), np.empty(N_AUX)
    evaluate(t, y, mode, data, dy, aux)
    return aux[A_WE]
