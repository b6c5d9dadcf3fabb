"""Small numerical tools on plain floats, so that hot and start-up paths need no SciPy.

:func:`brent` is Brent's bracketed root finder (inverse quadratic interpolation, secant and
bisection; R. P. Brent, *Algorithms for Minimization without Derivatives*, 1973, ch. 4), the
algorithm of :func:`scipy.optimize.brentq`, tested against it. :func:`pchip_slopes` are the
Fritsch-Carlson slopes of a monotone piecewise-cubic Hermite interpolant (F. N. Fritsch and
J. Butland, SIAM J. Sci. Stat. Comput. 5, 1984), as :class:`scipy.interpolate.PchipInterpolator`
computes them.
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.errors import SolverError

_EPS = np.finfo(float).eps


def brent(f, a: float, b: float, *, xtol: float = 2e-12, rtol: float = 4 * _EPS,
          maxiter: int = 200) -> float:
    """A root of ``f`` in ``[a, b]``, where ``f(a)`` and ``f(b)`` differ in sign.

    Converges to within ``xtol + rtol |x|``.

    Raises
    ------
    SolverError
        ``f(a)`` and ``f(b)`` have the same sign, or no convergence in ``maxiter``.

    Examples
    --------
    >>> round(brent(lambda x: x * x - 2.0, 0.0, 2.0), 12)
    1.414213562373
    """
    fa, fb = float(f(a)), float(f(b))
    if fa == 0.0:
        return float(a)
    if fb == 0.0:
        return float(b)
    if (fa > 0) == (fb > 0):
        raise SolverError(f"root not bracketed: f({a:.6g}) = {fa:.6g}, f({b:.6g}) = {fb:.6g}")
    c, fc = a, fa
    d = e = b - a
    for _ in range(maxiter):
        if (fb > 0) == (fc > 0):
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * rtol * abs(b) + 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return float(b)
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
        fb = float(f(b))
    raise SolverError(f"root not converged after {maxiter} iterations (bracket "
                      f"[{b:.17g}, {c:.17g}])")


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Slopes at the knots of the monotone (shape-preserving) PCHIP through ``(x, y)``."""
    h = np.diff(x)
    delta = np.diff(y) / h
    n = x.size
    d = np.zeros(n)
    if n == 2:
        d[:] = delta[0]
        return d
    w1, w2 = 2.0 * h[1:] + h[:-1], h[1:] + 2.0 * h[:-1]
    same = (delta[:-1] * delta[1:]) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        harmonic = (w1 + w2) / (w1 / delta[:-1] + w2 / delta[1:])
    d[1:-1] = np.where(same, harmonic, 0.0)

    def end(h0, h1, d0, d1):  # one-sided three-point estimate, shape-preserving
        slope = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1)
        if np.sign(slope) != np.sign(d0):
            return 0.0
        if np.sign(d0) != np.sign(d1) and abs(slope) > abs(3.0 * d0):
            return 3.0 * d0
        return slope

    d[0] = end(h[0], h[1], delta[0], delta[1])
    d[-1] = end(h[-1], h[-2], delta[-1], delta[-2])
    return d


class CubicHermite:
    """Piecewise-cubic Hermite interpolation through ``(x, y)`` with slopes ``dydx`` at the
    knots (as :class:`scipy.interpolate.CubicHermiteSpline`), evaluated inside
    ``[x[0], x[-1]]`` (callers clip); ``derivative()`` gives the slope function."""

    def __init__(self, x, y, dydx):
        self.x = np.asarray(x, dtype=float)
        self.y = np.asarray(y, dtype=float)
        self.slopes = np.asarray(dydx, dtype=float)

    def __call__(self, x, nu: int = 0):
        """Value (``nu = 0``), slope (1) or second derivative (2) at ``x``."""
        xq = np.asarray(x, dtype=float)
        k = np.clip(np.searchsorted(self.x, xq, side="right") - 1, 0, self.x.size - 2)
        h = self.x[k + 1] - self.x[k]
        t = (xq - self.x[k]) / h
        y0, y1 = self.y[k], self.y[k + 1]
        m0, m1 = self.slopes[k] * h, self.slopes[k + 1] * h
        if nu == 0:
            t2, t3 = t * t, t * t * t
            out = ((2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * m0
                   + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * m1)
        elif nu == 1:
            t2 = t * t
            out = ((6 * t2 - 6 * t) * y0 + (3 * t2 - 4 * t + 1) * m0
                   + (-6 * t2 + 6 * t) * y1 + (3 * t2 - 2 * t) * m1) / h
        else:
            out = ((12 * t - 6) * y0 + (6 * t - 4) * m0 + (-12 * t + 6) * y1
                   + (6 * t - 2) * m1) / (h * h)
        return out

    def derivative(self, nu: int = 1):
        """The ``nu``-th derivative as a function of x."""
        return lambda x: self(x, nu)


class Pchip(CubicHermite):
    """Monotone piecewise-cubic Hermite interpolation through ``(x, y)`` (no overshoot
    between the data), evaluated only inside ``[x[0], x[-1]]`` (callers clip).

    Examples
    --------
    >>> p = Pchip([0.0, 1.0, 2.0], [0.0, 1.0, 1.0])
    >>> float(p(0.5)), float(p(1.5))
    (0.6875, 1.0)
    """

    def __init__(self, x, y):
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        super().__init__(x, y, pchip_slopes(x, y))
