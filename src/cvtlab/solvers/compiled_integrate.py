"""The compiled integrator of one hybrid-mode segment (numba; the optional ``fast`` extra).

A twin of :func:`cvtlab.solvers.integrate.dopri5` (Dormand-Prince 5(4), SciPy RK45's
tableau, first step, error norm and step-size control; Shampine's dense output) run on the
compiled right-hand side of :mod:`cvtlab.solvers.compiled_rhs`, with the hybrid loop's
terminal events (:meth:`SimulationModel.events`, by code: :data:`EVENT_CODES`) located the
same way: a sign change in the event's direction between two steps, Brent's method
(:func:`cvtlab.numerics.brent`, same tolerances) on the dense output, the first root, then
moved to the far side of the crossing (:func:`cvtlab.solvers.simulate.past_event`). An event
function reports its safe side at the segment start, as :func:`cvtlab.solvers.simulate.
_event` does.

Only :mod:`cvtlab.solvers.simulate_compiled` imports this module (it imports numba).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cvtlab.solvers.compiled_rhs import (
    A_CAP,
    A_CAP_SIGNED,
    A_DEMAND,
    A_DOWN,
    A_DSLIP,
    A_FAV,
    A_MARGIN,
    A_R,
    A_S,
    A_SD,
    A_SLIP,
    A_TAU,
    A_TE,
    A_TL0,
    A_TYRE_SLIP,
    A_UP,
    A_WE,
    A_WS,
    N_AUX,
    evaluate,
    leaf,
)
from cvtlab.solvers.integrate import A, B, C, E
from cvtlab.solvers.integrate import P as DENSE

#: Event kinds of :meth:`SimulationModel.events` and the code of their function here
#: (``release`` has two: the belt slipping or locked).
EVENT_CODES = {"distance": 0, "stopped": 1, "release_slip": 2, "release_lock": 3, "lock": 4,
               "relock": 5, "slip_out": 6, "unlock": 7, "tyre_grip": 8, "tyre_spin": 9,
               "engage": 10, "disengage": 11, "low_stop": 12, "high_stop": 13, "reverse": 14,
               "leave_low": 15, "unstick_up": 15, "leave_high": 16, "unstick_down": 16}
SAFETY, MIN_FACTOR, MAX_FACTOR, ERROR_EXPONENT = 0.9, 0.2, 10.0, -1.0 / 5.0
EPS = float(np.finfo(float).eps)
# status of a segment (as dopri5's, plus a root search that did not converge)
REACHED, EVENT, STEP_TOO_SMALL, NO_ROOT = 0, 1, -1, -2
_A2, _A3, _A4, _A5, _A6 = A[1], A[2], A[3], A[4], A[5]
_Q = np.array(DENSE, dtype=np.float64)


@leaf
def event_value(code, param, aux, y):
    """``g(aux, y)`` of the event with ``code`` (its sign, level or bound in ``param``)."""
    if code == 0:
        return y[4] - param
    if code == 1:
        return aux[A_WS]
    if code == 2:
        return aux[A_R] * aux[A_CAP_SIGNED] - aux[A_TL0]
    if code == 3:
        return aux[A_R] * aux[A_TE] - aux[A_TL0]
    if code == 4:
        return param * aux[A_SLIP]
    if code == 5:
        return aux[A_CAP] - param * aux[A_DEMAND]
    if code == 6:
        return param * aux[A_DSLIP]
    if code == 7:
        return aux[A_CAP] - abs(aux[A_TAU])
    if code == 8:
        return param * aux[A_TYRE_SLIP]
    if code == 9:
        return aux[A_MARGIN]
    if code == 10:
        return aux[A_WE] - param
    if code == 11:
        return aux[A_FAV]
    if code == 12 or code == 13:
        return aux[A_S] - param
    if code == 14:
        return param * aux[A_SD]
    if code == 15:
        return aux[A_UP]
    return aux[A_DOWN]


@leaf
def dense_at(t_old, h, y_old, Q, t, out):
    """The interpolant of one step at ``t`` into ``out``: Shampine's quartic (DOPRI5, ``Q``
    n x 4) or Radau's cubic ``y_old + Q [x, x^2, x^3]`` (:mod:`cvtlab.solvers.
    compiled_radau`, ``Q`` n x 3)."""
    x = (t - t_old) / h
    x2 = x * x
    if Q.shape[1] == 3:
        x3 = x2 * x
        for i in range(out.size):
            out[i] = Q[i, 0] * x + Q[i, 1] * x2 + Q[i, 2] * x3 + y_old[i]
        return
    x3, x4 = x2 * x, x2 * x2
    for i in range(out.size):
        out[i] = y_old[i] + h * (Q[i, 0] * x + Q[i, 1] * x2 + Q[i, 2] * x3 + Q[i, 3] * x4)


@leaf
def step_of(ends, count, t):
    """The step holding ``t`` (``searchsorted(ends, t, "left")``, clipped)."""
    lo, hi = 0, count
    while lo < hi:
        mid = (lo + hi) // 2
        if ends[mid] < t:
            lo = mid + 1
        else:
            hi = mid
    return min(lo, count - 1)


@leaf
def _rms(values, scale):
    total = 0.0
    for i in range(values.size):
        v = values[i] / scale[i]
        total += v * v
    return math.sqrt(total / values.size)


@njit(cache=True)
def _grow(ends, t_olds, hs, y_olds, Qs):
    """The dense output's step arrays with twice the room."""
    m = ends.size * 2
    n = y_olds.shape[1]
    e2, t2, h2 = np.empty(m), np.empty(m), np.empty(m)
    y2, q2 = np.empty((m, n)), np.empty((m, n, Qs.shape[2]))
    e2[:ends.size], t2[:ends.size], h2[:ends.size] = ends, t_olds, hs
    y2[:ends.size], q2[:ends.size] = y_olds, Qs
    return e2, t2, h2, y2, q2


@leaf
def _event_at(k, tt, t0, step, t_olds, hs, y_olds, Qs, mode, data, codes, params, directions,
              y, dy, aux):
    """The event function ``k`` at ``tt`` on the dense output of ``step`` (its safe side at
    the segment start ``t0``)."""
    if tt == t0:
        return 1.0 if directions[k] < 0 else -1.0
    dense_at(t_olds[step], hs[step], y_olds[step], Qs[step], tt, y)
    evaluate(tt, y, mode, data, dy, aux)
    return event_value(codes[k], params[k], aux, y)


@leaf
def _brent(k, a, b, t0, step, t_olds, hs, y_olds, Qs, mode, data, codes, params, directions,
           y, dy, aux):
    """:func:`cvtlab.numerics.brent` on the event ``k`` over ``[a, b]`` (xtol = rtol = 4 eps);
    NaN when it does not converge (or the bracket does not hold)."""
    xtol = rtol = 4.0 * EPS
    fa = _event_at(k, a, t0, step, t_olds, hs, y_olds, Qs, mode, data, codes, params,
                   directions, y, dy, aux)
    fb = _event_at(k, b, t0, step, t_olds, hs, y_olds, Qs, mode, data, codes, params,
                   directions, y, dy, aux)
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0) == (fb > 0):
        return math.nan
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
        fb = _event_at(k, b, t0, step, t_olds, hs, y_olds, Qs, mode, data, codes, params,
                       directions, y, dy, aux)
    return math.nan


@leaf
def _attempt(t, y, h, t_new, mode, data, K, stage, y_new, aux, atol, rtol):
    """One DOPRI5 step of size ``h`` from ``(t, y)`` (``K[0]`` the derivatives there): the
    stages into ``K``, the solution into ``y_new`` (its derivatives ``K[6]``, its
    auxiliary values ``aux``); returns the error norm. A kernel without reference counting:
    the stage rows it passes to the right-hand side cost nothing."""
    n = y.size
    for i in range(n):
        stage[i] = y[i] + h * _A2[0] * K[0, i]
    evaluate(t + C[1] * h, stage, mode, data, K[1], aux, False)
    for i in range(n):
        stage[i] = y[i] + h * (_A3[0] * K[0, i] + _A3[1] * K[1, i])
    evaluate(t + C[2] * h, stage, mode, data, K[2], aux, False)
    for i in range(n):
        stage[i] = y[i] + h * (_A4[0] * K[0, i] + _A4[1] * K[1, i] + _A4[2] * K[2, i])
    evaluate(t + C[3] * h, stage, mode, data, K[3], aux, False)
    for i in range(n):
        stage[i] = y[i] + h * (_A5[0] * K[0, i] + _A5[1] * K[1, i] + _A5[2] * K[2, i]
                               + _A5[3] * K[3, i])
    evaluate(t + C[4] * h, stage, mode, data, K[4], aux, False)
    for i in range(n):
        stage[i] = y[i] + h * (_A6[0] * K[0, i] + _A6[1] * K[1, i] + _A6[2] * K[2, i]
                               + _A6[3] * K[3, i] + _A6[4] * K[4, i])
    evaluate(t + h, stage, mode, data, K[5], aux, False)
    for i in range(n):
        y_new[i] = y[i] + h * (B[0] * K[0, i] + B[2] * K[2, i] + B[3] * K[3, i]
                               + B[4] * K[4, i] + B[5] * K[5, i])
    evaluate(t_new, y_new, mode, data, K[6], aux)  # aux: the events at t_new
    error = 0.0
    for i in range(n):
        e = h * (E[0] * K[0, i] + E[2] * K[2, i] + E[3] * K[3, i] + E[4] * K[4, i]
                 + E[5] * K[5, i] + E[6] * K[6, i])
        sc = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
        ratio = e / sc
        error += ratio * ratio  # the square, not pow (as the reference's dopri5)
    error = math.sqrt(error / n)
    return error


@njit(cache=True)
def segment(t0, t_bound, y0, mode, data, rtol, atol, codes, params, directions):
    """Integrate ``mode`` from ``(t0, y0)`` to ``t_bound`` or its first event.

    Returns ``(status, t, y, event, nfev, ends, t_olds, hs, y_olds, Qs, detail)``: status
    :data:`REACHED`, :data:`EVENT` (``event`` the index of the one that fired, ``(t, y)``
    on its far side), :data:`STEP_TOO_SMALL` (``detail`` the smallest step) or
    :data:`NO_ROOT`; the dense output as arrays of its steps."""
    n = y0.size
    n_events = codes.size
    t = t0
    y = y0.copy()
    f = np.empty(n)
    aux = np.empty(N_AUX)
    evaluate(t, y, mode, data, f, aux)
    nfev = 1
    # Hairer-Norsett-Wanner's first step (select_initial_step, order 4)
    interval = abs(t_bound - t0)
    if interval == 0.0:
        h_abs = 0.0
    else:
        scale = atol + np.abs(y) * rtol
        d0, d1 = _rms(y, scale), _rms(f, scale)
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        h0 = min(h0, interval)
        y1 = y + h0 * f
        f1 = np.empty(n)
        evaluate(t0 + h0, y1, mode, data, f1, aux)
        d2 = _rms(f1 - f, scale) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
        h_abs = min(100.0 * h0, h1, interval)
        nfev += 1
    capacity = 64
    ends, t_olds, hs = np.empty(capacity), np.empty(capacity), np.empty(capacity)
    y_olds, Qs = np.empty((capacity, n)), np.empty((capacity, n, 4))
    count = 0
    g = np.empty(n_events)
    g_new = np.empty(n_events)
    for k in range(n_events):
        g[k] = 1.0 if directions[k] < 0 else -1.0  # every event is on its safe side at t0
    K = np.empty((7, n))
    stage = np.empty(n)
    y_new = np.empty(n)
    scratch_y, scratch_dy, scratch_aux = np.empty(n), np.empty(n), np.empty(N_AUX)
    while True:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        while True:
            if h_abs < min_step:
                return (STEP_TOO_SMALL, t, y, -1, nfev, ends[:count], t_olds[:count],
                        hs[:count], y_olds[:count], Qs[:count], min_step)
            t_new = min(t + h_abs, t_bound)
            h = t_new - t
            h_abs = abs(h)
            for i in range(n):  # loops, not slices: no views to count references of
                K[0, i] = f[i]
            error = _attempt(t, y, h, t_new, mode, data, K, stage, y_new, aux, atol, rtol)
            nfev += 6
            if error < 1.0:
                factor = MAX_FACTOR if error == 0.0 else min(
                    MAX_FACTOR, SAFETY * error ** ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * error ** ERROR_EXPONENT)
            rejected = True
        if count == ends.size:
            ends, t_olds, hs, y_olds, Qs = _grow(ends, t_olds, hs, y_olds, Qs)
        ends[count], t_olds[count], hs[count] = t_new, t, h
        for i in range(n):
            y_olds[count, i] = y[i]
        for i in range(n):  # Q = K^T P (Shampine's dense output coefficients)
            for j in range(4):
                acc = K[0, i] * _Q[0, j]
                for m in range(1, 7):
                    acc += K[m, i] * _Q[m, j]
                Qs[count, i, j] = acc
        count += 1
        if n_events:
            best, fired = math.inf, -1
            for k in range(n_events):
                if t_new == t0:
                    g_new[k] = 1.0 if directions[k] < 0 else -1.0
                else:
                    g_new[k] = event_value(codes[k], params[k], aux, y_new)
                before, after, direction = g[k], g_new[k], directions[k]
                up, down = before <= 0.0 <= after, before >= 0.0 >= after
                if (up and direction > 0) or (down and direction < 0) or (
                        (up or down) and direction == 0):
                    root = _brent(k, t, t_new, t0, count - 1, t_olds, hs, y_olds, Qs, mode,
                                  data, codes, params, directions, scratch_y, scratch_dy,
                                  scratch_aux)
                    if math.isnan(root):
                        return (NO_ROOT, t, y, k, nfev, ends[:count], t_olds[:count],
                                hs[:count], y_olds[:count], Qs[:count], t_new)
                    if root < best:
                        best, fired = root, k
            if fired >= 0:
                y_event = np.empty(n)
                step = step_of(ends, count, best)
                dense_at(t_olds[step], hs[step], y_olds[step], Qs[step], best, y_event)
                t_far = _past_event(fired, best, y_event, t0, ends, count, t_olds, hs,
                                    y_olds, Qs, mode, data, codes, params, directions,
                                    scratch_dy, scratch_aux)
                return (EVENT, t_far, y_event, fired, nfev, ends[:count], t_olds[:count],
                        hs[:count], y_olds[:count], Qs[:count], 0.0)
            for k in range(n_events):
                g[k] = g_new[k]
        t = t_new
        for i in range(n):
            y[i] = y_new[i]
            f[i] = K[6, i]
        if t >= t_bound:
            return (REACHED, t, y, -1, nfev, ends[:count], t_olds[:count], hs[:count],
                    y_olds[:count], Qs[:count], 0.0)


@njit(cache=True)
def _past_event(k, t_event, y_event, t0, ends, count, t_olds, hs, y_olds, Qs, mode, data,
                codes, params, directions, dy, aux):
    """:func:`cvtlab.solvers.simulate.past_event`: the event time moved to where its function
    has crossed (doubling steps of a few ulp, at most 1e-9 s); ``y_event`` updated in place."""
    direction = directions[k]
    if t_event == t0:
        value = 1.0 if direction < 0 else -1.0
    else:
        evaluate(t_event, y_event, mode, data, dy, aux)
        value = event_value(codes[k], params[k], aux, y_event)
    if direction * value >= 0.0:
        return t_event
    step = 4.0 * abs(np.nextafter(t_event, np.inf) - t_event)
    limit = t_event + 1e-9 * max(1.0, abs(t_event))
    t = t_event + step
    y = np.empty(y_event.size)
    while t <= limit:
        j = step_of(ends, count, t)
        dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], t, y)
        if t == t0:
            value = 1.0 if direction < 0 else -1.0
        else:
            evaluate(t, y, mode, data, dy, aux)
            value = event_value(codes[k], params[k], aux, y)
        if direction * value >= 0.0:
            y_event[:] = y
            return t
        step *= 2.0
        t = t_event + step
    return t_event
