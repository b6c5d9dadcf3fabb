"""An explicit Runge-Kutta integrator on plain floats: Dormand-Prince 5(4) with dense
output and terminal events.

The algorithm, its coefficients and its step-size control are those of
:class:`scipy.integrate.RK45` (J. R. Dormand and P. J. Prince, *J. Comp. Appl. Math.* 6,
1980; L. F. Shampine, *Math. Comp.* 46, 1986, for the dense output; E. Hairer, S. P.
Norsett, G. Wanner, *Solving ODEs I*, II.4, for the first step), and so are the events:
a sign change of an event function between two steps, in its direction, located by
Brent's method on the dense output. Written for a small system whose right-hand side is a
Python function on lists of floats, where SciPy's per-step array work and its import
(~0.3 s) cost more than the physics; :mod:`cvtlab.solvers.simulate` uses it for RK45 and
SciPy for the stiff methods. ``tests/test_integrate.py`` holds it to
:func:`scipy.integrate.solve_ivp`.
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.numerics import brent

C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0)
A = ((),
     (1 / 5,),
     (3 / 40, 9 / 40),
     (44 / 45, -56 / 15, 32 / 9),
     (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
     (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656))
B = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84)
E = (-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40)
P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933,
     87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
ERROR_EXPONENT = -1.0 / 5.0
_EPS = np.finfo(float).eps


def _rms(values) -> float:
    return math.sqrt(sum(v * v for v in values) / len(values))


def initial_step(fun, t0, y0, f0, t_bound, rtol, atol, order=4) -> tuple[float, int]:
    """Hairer-Norsett-Wanner's first step (as :func:`scipy.integrate._ivp.common.
    select_initial_step`) for a method whose error estimate is of ``order``; returns
    (step, function evaluations)."""
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0, 0
    scale = [a + abs(y) * rtol for y, a in zip(y0, atol, strict=True)]
    d0 = _rms([y / s for y, s in zip(y0, scale, strict=True)])
    d1 = _rms([f / s for f, s in zip(f0, scale, strict=True)])
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = [y + h0 * f for y, f in zip(y0, f0, strict=True)]
    f1 = fun(t0 + h0, y1)
    d2 = _rms([(b - a) / s for a, b, s in zip(f0, f1, scale, strict=True)]) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100.0 * h0, h1, interval), 1


class DenseSolution:
    """The solution between the steps: Shampine's quartic interpolant on each step.

    Called with a float it returns a float array of the states; with an array of times,
    an (n_states, n_times) array (as :class:`scipy.integrate.OdeSolution`). The
    coefficients ``Q = K^T P`` and the interpolant are summed term by term in a fixed order
    (no BLAS call, whose summation order depends on the library), so the compiled twin in
    :mod:`cvtlab.solvers.compiled_integrate` reproduces them bit for bit."""

    def __init__(self):
        self.ends: list[float] = []
        self.steps: list[tuple] = []  # (t_old, h, y_old array, Q (n, 4))

    def add(self, t_old, t_new, y_old, K):
        h = t_new - t_old
        K = np.asarray(K)
        Q = K[0][:, None] * P[0]
        for m in range(1, 7):
            Q = Q + K[m][:, None] * P[m]
        self.steps.append((t_old, h, np.asarray(y_old, float), Q))
        self.ends.append(t_new)

    def _at(self, k, t):
        t_old, h, y_old, Q = self.steps[k]
        return interpolate(t_old, h, y_old, Q, (t - t_old) / h)

    def _on_step(self, k, times):
        """The states (n_states x len(times)) at ``times`` on step ``k``'s interpolant."""
        t_old, h, y_old, Q = self.steps[k]
        return interpolate(t_old, h, y_old[:, None], Q[:, :, None], (times - t_old) / h)

    def __call__(self, t):
        if np.ndim(t) == 0:
            k = min(int(np.searchsorted(self.ends, t, side="left")), len(self.steps) - 1)
            return self._at(k, float(t))
        times = np.asarray(t, float)
        index = np.minimum(np.searchsorted(self.ends, times, side="left"),
                           len(self.steps) - 1)
        out = np.empty((self.steps[0][2].size, times.size))
        for k in np.unique(index):
            sel = index == k
            out[:, sel] = self._on_step(k, times[sel])
        return out


def interpolate(t_old, h, y_old, Q, x):
    """Shampine's interpolant ``y_old + h (Q_1 x + Q_2 x^2 + Q_3 x^3 + Q_4 x^4)`` at the
    step fraction ``x`` (a float, or an array with ``y_old``, ``Q`` broadcast against it)."""
    x2 = x * x
    return y_old + h * (Q[:, 0] * x + Q[:, 1] * x2 + Q[:, 2] * (x2 * x) + Q[:, 3] * (x2 * x2))


def locate_events(events, directions, g, g_new, t, t_new, state_at):
    """The first event to fire in the step from ``t`` to ``t_new``, as ``(time, index)``,
    or None: a sign change of an event function between the step's ends in its direction
    (``g``, ``g_new`` the values there), located by Brent's method on the step's dense
    output ``state_at(t)`` to 4 ulp (as :func:`scipy.integrate.solve_ivp`'s
    ``find_active_events`` and ``handle_events``)."""
    fired = []
    for k, (before, after, direction) in enumerate(zip(g, g_new, directions, strict=True)):
        up, down = before <= 0.0 <= after, before >= 0.0 >= after
        if (up and direction > 0) or (down and direction < 0) or (
                (up or down) and direction == 0):

            def on_step(tt, event=events[k]):
                return event(tt, state_at(tt))

            fired.append((brent(on_step, t, t_new, xtol=4 * _EPS, rtol=4 * _EPS), k))
    return min(fired) if fired else None


class Solution:
    """What :func:`dopri5` returns: the fields of :func:`scipy.integrate.solve_ivp`'s
    result that the simulation uses."""

    def __init__(self, t, y, sol, status, t_events, nfev, message):
        self.t = np.array([t])
        self.y = np.asarray(y, float).reshape(-1, 1)
        self.sol = sol
        self.status = status
        self.t_events = t_events
        self.nfev = nfev
        self.message = message


def dopri5(fun, t0: float, t_bound: float, y0, *, rtol: float, atol, events=()):
    """Integrate ``y' = fun(t, y)`` (lists of floats) from ``t0`` to ``t_bound``.

    ``atol`` a float or one per state. ``events``: callables ``g(t, y)`` with attributes
    ``direction`` (+1 rising, -1 falling, 0 both); every event is terminal (the first
    crossing ends the integration there).

    Returns
    -------
    Solution
        ``status`` 0 (reached ``t_bound``), 1 (an event), -1 (the step became too small);
        ``t_events`` one array per event (empty, or the time it fired).
    """
    n = len(y0)
    atol = [float(atol)] * n if np.ndim(atol) == 0 else [float(a) for a in atol]
    t, y = float(t0), [float(v) for v in y0]
    f = fun(t, y)
    nfev = 1
    h_abs, extra = initial_step(fun, t, y, f, t_bound, rtol, atol)
    nfev += extra
    sol = DenseSolution()
    directions = [getattr(event, "direction", 0.0) for event in events]
    g = [event(t, y) for event in events]
    t_events = [np.empty(0) for _ in events]
    a2, a3, a4, a5, a6 = A[1], A[2], A[3], A[4], A[5]
    while True:
        min_step = 10.0 * abs(math.nextafter(t, math.inf) - t)
        h_abs = max(h_abs, min_step)
        rejected = False
        while True:
            if h_abs < min_step:
                return Solution(t, y, sol, -1, t_events, nfev,
                                f"the step size fell below {min_step:.3g} s at t = {t:.9g} s")
            t_new = min(t + h_abs, t_bound)
            h = t_new - t
            h_abs = abs(h)
            k0 = f
            k1 = fun(t + C[1] * h, [y[i] + h * a2[0] * k0[i] for i in range(n)])
            k2 = fun(t + C[2] * h, [y[i] + h * (a3[0] * k0[i] + a3[1] * k1[i])
                                    for i in range(n)])
            k3 = fun(t + C[3] * h, [y[i] + h * (a4[0] * k0[i] + a4[1] * k1[i]
                                                + a4[2] * k2[i]) for i in range(n)])
            k4 = fun(t + C[4] * h, [y[i] + h * (a5[0] * k0[i] + a5[1] * k1[i]
                                                + a5[2] * k2[i] + a5[3] * k3[i])
                                    for i in range(n)])
            k5 = fun(t + h, [y[i] + h * (a6[0] * k0[i] + a6[1] * k1[i] + a6[2] * k2[i]
                                         + a6[3] * k3[i] + a6[4] * k4[i]) for i in range(n)])
            y_new = [y[i] + h * (B[0] * k0[i] + B[2] * k2[i] + B[3] * k3[i] + B[4] * k4[i]
                                 + B[5] * k5[i]) for i in range(n)]
            f_new = fun(t_new, y_new)
            nfev += 6
            error = 0.0
            for i in range(n):
                e = h * (E[0] * k0[i] + E[2] * k2[i] + E[3] * k3[i] + E[4] * k4[i]
                         + E[5] * k5[i] + E[6] * f_new[i])
                scale = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
                ratio = e / scale
                error += ratio * ratio  # the square (x ** 2 is pow, five times slower)
            error = math.sqrt(error / n)
            if error < 1.0:
                factor = MAX_FACTOR if error == 0.0 else min(
                    MAX_FACTOR, SAFETY * error ** ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * error ** ERROR_EXPONENT)
            rejected = True
        sol.add(t, t_new, y, (k0, k1, k2, k3, k4, k5, f_new))
        if events:
            g_new = [event(t_new, y_new) for event in events]
            step = len(sol.steps) - 1
            fired = locate_events(events, directions, g, g_new, t, t_new,
                                  lambda tt, step=step: sol._at(step, tt).tolist())
            if fired is not None:
                root, k = fired
                t_events[k] = np.array([root])
                return Solution(root, sol(root), sol, 1, t_events, nfev,
                                "a termination event occurred")
            g = g_new
        t, y, f = t_new, y_new, f_new
        if t >= t_bound:
            return Solution(t, y, sol, 0, t_events, nfev,
                            "the solver successfully reached the end of the interval")
