"""Vectorised bracketed root finding: many independent scalar equations at once.

Illinois (modified regula falsi) with a bisection step whenever the bracket fails to
shrink by half; each element stops when its bracket is below the tolerance. Used where
a Python loop of ``scipy.optimize.brentq`` calls would dominate the run time.
"""

from __future__ import annotations

import numpy as np

from cvtlab.errors import SolverError


def solve_bracketed(func, low, high, *, f_low=None, f_high=None, xtol: float = 1e-12,
                    max_iter: int = 200):
    """Roots of ``func(x) = 0`` elementwise, with ``func(low)`` and ``func(high)`` of
    opposite sign (or zero).

    Parameters
    ----------
    func : callable
        Vectorised: array in, array of the same shape out.
    low, high : array_like
        Brackets.
    f_low, f_high : array_like, optional
        ``func`` at the brackets, if already known.
    xtol : float
        Relative bracket width at which an element is done.

    max_iter : int
        Iterations; every fourth one at least halves the bracket, so 200 reach 1e-15 of it.

    Returns
    -------
    numpy.ndarray
        The roots.

    Raises
    ------
    SolverError
        A bracket does not straddle a sign change, or an element has not converged after
        ``max_iter`` iterations (the message gives its bracket): never an unconverged root.
    """
    a, b = np.broadcast_arrays(np.asarray(low, dtype=float), np.asarray(high, dtype=float))
    a, b = a.copy(), b.copy()
    fa = np.asarray(func(a) if f_low is None else f_low, dtype=float).copy()
    fb = np.asarray(func(b) if f_high is None else f_high, dtype=float).copy()
    fa, fb = np.broadcast_to(fa, a.shape).copy(), np.broadcast_to(fb, a.shape).copy()
    if np.any(fa * fb > 0):
        index = np.flatnonzero(fa * fb > 0)[0]
        raise SolverError(f"root not bracketed at element {index}: f({a.flat[index]:.6g}) = "
                          f"{fa.flat[index]:.6g}, f({b.flat[index]:.6g}) = {fb.flat[index]:.6g}")
    side = np.zeros(a.shape)
    width = np.abs(b - a)
    for iteration in range(max_iter):
        done = (np.abs(b - a) <= xtol * np.maximum(np.abs(a), np.abs(b)) + 1e-300) | (fa == 0) \
            | (fb == 0)
        if np.all(done):
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            x = (a * fb - b * fa) / (fb - fa)
        # a bisection every fourth step bounds the worst case (Illinois alone is
        # superlinear but can crawl on strongly curved functions)
        bisect = ~np.isfinite(x) | (x <= np.minimum(a, b)) | (x >= np.maximum(a, b))
        if iteration % 4 == 3:
            bisect |= np.abs(b - a) > 0.25 * width
            width = np.abs(b - a)
        x = np.where(bisect, 0.5 * (a + b), x)
        x = np.where(done, a, x)
        fx = np.asarray(func(x), dtype=float)
        left = fx * fa > 0  # root between x and b: replace a
        a_new = np.where(left, x, a)
        b_new = np.where(left, b, x)
        fa_new = np.where(left, fx, np.where(side == -1, 0.5 * fa, fa))
        fb_new = np.where(left, np.where(side == 1, 0.5 * fb, fb), fx)
        side = np.where(left, 1, -1)
        a = np.where(done, a, a_new)
        b = np.where(done, b, b_new)
        fa = np.where(done, fa, fa_new)
        fb = np.where(done, fb, fb_new)
    else:
        done = (np.abs(b - a) <= xtol * np.maximum(np.abs(a), np.abs(b)) + 1e-300) | (fa == 0) \
            | (fb == 0)
        if not np.all(done):
            index = int(np.flatnonzero(~done)[0])
            raise SolverError(f"root not converged after {max_iter} iterations at element "
                              f"{index}: bracket [{a.flat[index]:.17g}, {b.flat[index]:.17g}], "
                              f"f = {fa.flat[index]:.6g} .. {fb.flat[index]:.6g}")
    return np.where(np.abs(fa) <= np.abs(fb), a, b)
