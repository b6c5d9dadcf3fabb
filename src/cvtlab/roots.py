"""Vectorised bracketed root finding: many independent scalar equations at once.

Chandrupatla's method (T. R. Chandrupatla, "A new hybrid quadratic/bisection algorithm for
finding the zero of a nonlinear function without using derivatives", *Advances in
Engineering Software* 28, 1997): inverse quadratic interpolation through the last three
points where it is safe, bisection where it is not, and every step kept at least half the
tolerance inside the bracket, so the bracket itself collapses onto the root instead of
one end creeping towards it. A bisection is forced on any element whose bracket has not
shrunk to a quarter in four steps, which bounds the worst case. Converged elements leave
the working set once they are a quarter of it (frozen at their root until then), so later
iterations cost only what is still open. Used where a Python loop of
``scipy.optimize.brentq`` calls would dominate the run time.

>>> import numpy as np
>>> roots = solve_bracketed(lambda x: x**2 - np.array([2.0, 3.0]), np.zeros(2), 2.0, xtol=1e-14)
>>> np.round(roots, 12).tolist()
[1.414213562373, 1.732050807569]
"""

from __future__ import annotations

import numpy as np

from cvtlab.errors import SolverError


def solve_bracketed(func, low, high, *, f_low=None, f_high=None, xtol: float = 1e-12,
                    atol: float = 0.0, max_iter: int = 200, indexed: bool = False):
    """Roots of ``func(x) = 0`` elementwise, with ``func(low)`` and ``func(high)`` of
    opposite sign (or zero).

    Parameters
    ----------
    func : callable
        Vectorised. With ``indexed`` False: ``func(x)``, an array of the full (broadcast)
        shape in, the same shape out (elements already converged are passed at their root).
        With ``indexed`` True: ``func(x, index)``, a flat array of the elements still open
        and their flat indices into the full shape, an array of ``x``'s size out.
    low, high : array_like
        Brackets.
    f_low, f_high : array_like, optional
        ``func`` at the brackets, if already known (of the full shape).
    xtol, atol : float
        An element is done when its bracket is no wider than ``xtol |x| + atol`` (``x`` its
        newest point), or ``func`` is exactly 0 at one end; the root returned is the end
        with the smaller ``|func|``, so it lies within that width of a sign change. Keep
        ``xtol`` at least a few times the float epsilon (2.2e-16) where ``atol`` is 0.
    max_iter : int
        Iterations; every fourth one at least halves the bracket, so 200 reach 1e-15 of it.
    indexed : bool
        Call ``func(x, index)`` on the open elements only (see ``func``).

    Returns
    -------
    numpy.ndarray
        The roots, of the broadcast shape of ``low`` and ``high``.

    Raises
    ------
    SolverError
        A bracket does not straddle a sign change, or an element has not converged after
        ``max_iter`` iterations (the message gives its bracket): never an unconverged root.
    """
    a, b = np.broadcast_arrays(np.asarray(low, dtype=float), np.asarray(high, dtype=float))
    shape = a.shape
    x1, x2 = a.ravel().copy(), b.ravel().copy()
    every = np.arange(x1.size)

    def evaluate(x, index):
        if indexed:
            return np.asarray(func(x, index), dtype=float).ravel()
        full[index] = x
        return np.asarray(func(full.reshape(shape)), dtype=float).ravel()[index]

    full = x1.copy()
    f1 = (evaluate(x1, every) if f_low is None else
          np.broadcast_to(np.asarray(f_low, dtype=float), shape).ravel().copy())
    f2 = (evaluate(x2, every) if f_high is None else
          np.broadcast_to(np.asarray(f_high, dtype=float), shape).ravel().copy())
    if np.any(f1 * f2 > 0):
        index = int(np.flatnonzero(f1 * f2 > 0)[0])
        raise SolverError(f"root not bracketed at element {index}: f({x1[index]:.6g}) = "
                          f"{f1[index]:.6g}, f({x2[index]:.6g}) = {f2[index]:.6g}")
    root = np.where(np.abs(f1) <= np.abs(f2), x1, x2)
    full[:] = root
    tol = xtol * np.maximum(np.abs(x1), np.abs(x2)) + atol
    width = np.abs(x2 - x1)
    keep = (width > tol) & (f1 != 0) & (f2 != 0)
    index = every[keep]
    # the open elements: the newest point x1, the other end of the bracket x2, the point
    # before x3 (outside the bracket), the function there, the width at the last check;
    # compacted as elements converge
    x1, x2, f1, f2, reference = (v[keep] for v in (x1, x2, f1, f2, width))
    x3, f3 = x2, f2
    t = np.full(index.size, 0.5)
    stop = np.zeros(index.size, bool)
    for iteration in range(max_iter):
        if index.size == 0:
            break
        x = x1 + t * (x2 - x1)
        fx = evaluate(x, index)
        if not np.isfinite(fx).all():
            k = int(np.flatnonzero(~np.isfinite(fx))[0])
            raise SolverError(f"the function is not finite inside the bracket at element "
                              f"{int(index[k])}: f({x[k]:.17g}) = {fx[k]}")
        same = np.signbit(fx) == np.signbit(f1)  # x replaces x1's end of the bracket
        x3, f3 = np.where(same, x1, x2), np.where(same, f1, f2)
        x2, f2 = np.where(same, x2, x1), np.where(same, f2, f1)
        x1, f1 = x, fx
        width = np.abs(x2 - x1)
        tol = xtol * np.abs(x1) + atol if xtol else atol
        stop = (width <= tol) | (fx == 0)
        stopped = np.count_nonzero(stop)
        if stopped and 4 * stopped >= index.size:
            # record and drop the converged elements once they are a quarter of the open
            # ones; until then they stay frozen at their newest point (t = 0 below), where
            # they stop again with the same root
            done = index[stop]
            root[done] = np.where(np.abs(f1[stop]) < np.abs(f2[stop]), x1[stop], x2[stop])
            if not indexed:
                full[done] = root[done]
            keep = np.flatnonzero(~stop)
            index, x1, x2, x3, f1, f2, f3, reference, width, stop = (
                v.take(keep) for v in (index, x1, x2, x3, f1, f2, f3, reference, width, stop))
            if np.ndim(tol):
                tol = tol.take(keep)
            stopped = 0
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            # inverse quadratic interpolation through the three points where it stays
            # inside the bracket (Chandrupatla's test), else bisection
            d12, d32 = f1 - f2, f3 - f2
            xi = (x1 - x2) / (x3 - x2)
            phi = d12 / d32
            quadratic = (phi * phi < xi) & ((1.0 - phi) ** 2 < 1.0 - xi)
            t = np.where(quadratic, f1 / d32 * (f3 / d12 + (1.0 - 1.0 / xi) * f2 / (f3 - f1)),
                         0.5)
            low_step = 0.5 * tol / width
        if iteration % 4 == 3:  # bound the worst case: a quarter per four steps, or bisect
            t[width > 0.25 * reference] = 0.5
            reference = width
        # at least half the tolerance from either end (NaN-proof: fmax and fmin drop it)
        t = np.fmin(np.fmax(t, low_step), 1.0 - low_step)
        if stopped:
            t[stop] = 0.0
    if index.size:  # out of iterations: the frozen ones are done, any other is not
        done = index[stop]
        root[done] = np.where(np.abs(f1[stop]) < np.abs(f2[stop]), x1[stop], x2[stop])
        if not stop.all():
            k = int(np.flatnonzero(~stop)[0])
            raise SolverError(f"root not converged after {max_iter} iterations at element "
                              f"{int(index[k])}: bracket [{x1[k]:.17g}, {x2[k]:.17g}], "
                              f"f = {f1[k]:.6g} .. {f2[k]:.6g}")
    return root.reshape(shape)
