"""An implicit Runge-Kutta integrator for stiff systems: Radau IIA of order 5 with dense
output and terminal events, on NumPy alone.

The algorithm, its constants and its step-size control are those of
:class:`scipy.integrate.Radau` (SciPy, BSD-3-Clause; E. Hairer, G. Wanner, *Solving
Ordinary Differential Equations II: Stiff and Differential-Algebraic Problems*, IV.8): the
three-stage collocation system solved by a simplified Newton iteration on the
eigen-decomposed stage matrix (one real and one complex linear system of the state's size),
the finite-difference Jacobian with SciPy's adaptive increments (``num_jac``), reused while
the Newton iteration converges fast, the embedded error estimate (re-estimated after a
rejection), Gustafsson's step predictor, and the cubic collocation polynomial as dense
output. Events are located as :func:`cvtlab.solvers.integrate.dopri5` does, between steps,
on the dense output.

The arithmetic is that of the compiled twin (:mod:`cvtlab.solvers.compiled_radau`), in its
order, so that the two take the same steps: Radau's step control feeds error norms that
are near rounding level after easy steps (and an error estimate that cancels) into the
next step, so a difference in the last bit moves every later step (SciPy against itself
with ``atol`` one ulp off moves a 30 s CVT launch by 6e-4 of a column). Hence the iteration
matrices are factored by partial pivoting on their active block (the states some
derivative reads; the others' columns of the Jacobian are zero, so the rest of the matrix
is its diagonal) and solved by substitution, on Python scalars (:class:`IterationMatrix`),
not inverted by LAPACK and multiplied by BLAS, which sum in the library's order; the
stage sums ``T W``, ``TI F``, ``Z^T E``, ``Z^T P`` and the dense output are written term by
term, and the error norms summed one by one. The small solves' Python loops cost a third
more time than NumPy's inverse and products did (``peer-reference-b``'s 30 s launch 47.8
against 35.0 ms, alternated in one process), for agreement with the compiled path to
rounding (6.5e-16 of a column) where it was 9.5e-5.

Written so that the stiff moving-sheave model runs without :mod:`scipy.integrate`, whose
import (~0.25 s, most of a short command's run) pulls in much of SciPy, and without its
per-call array checks. ``tests/test_integrate_radau.py`` holds it to
:func:`scipy.integrate.solve_ivp` with ``method="Radau"``.
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.solvers.integrate import DenseSolution, Solution, locate_events

S6 = 6.0 ** 0.5
#: collocation nodes, and the error estimator's weights
C = np.array([(4.0 - S6) / 10.0, (4.0 + S6) / 10.0, 1.0])
E = np.array([-13.0 - 7.0 * S6, -13.0 + 7.0 * S6, -1.0]) / 3.0
#: the stage matrix A = T diag(MU_REAL, MU_COMPLEX, conj) T^-1: its eigenvalues
MU_REAL = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
MU_COMPLEX = (3.0 + 0.5 * (3.0 ** (1.0 / 3.0) - 3.0 ** (2.0 / 3.0))
              - 0.5j * (3.0 ** (5.0 / 6.0) + 3.0 ** (7.0 / 6.0)))
T = np.array([
    [0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
    [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
    [1.0, 1.0, 0.0]])
TI = np.array([
    [4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
    [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
    [0.50287263494578682, -2.57192694985560522, 0.59603920482822492]])
#: the collocation polynomial's coefficients (dense output)
P = np.array([
    [13.0 / 3.0 + 7.0 * S6 / 3.0, -23.0 / 3.0 - 22.0 * S6 / 3.0, 10.0 / 3.0 + 5.0 * S6],
    [13.0 / 3.0 - 7.0 * S6 / 3.0, -23.0 / 3.0 + 22.0 * S6 / 3.0, 10.0 / 3.0 - 5.0 * S6],
    [1.0 / 3.0, -8.0 / 3.0, 10.0 / 3.0]])
NEWTON_MAXITER = 6
MIN_FACTOR, MAX_FACTOR = 0.2, 10.0
_EPS = np.finfo(float).eps
#: SciPy's finite-difference Jacobian: increments grown or shrunk by these rules
JAC_DIFF_REJECT, JAC_DIFF_SMALL, JAC_DIFF_BIG = _EPS ** 0.875, _EPS ** 0.75, _EPS ** 0.25
JAC_MIN_FACTOR, JAC_FACTOR_INCREASE, JAC_FACTOR_DECREASE = 1e3 * _EPS, 10.0, 0.1


def numerical_jacobian(fun, t, y, f, threshold, factor, active=None):
    """The forward-difference Jacobian of ``fun`` at ``(t, y)`` with ``f = fun(t, y)``, and
    the updated relative increments ``factor`` (:func:`scipy.integrate._ivp.common.
    num_jac`, dense): each increment is pointed the way the state moves, retried ten times
    larger where the difference drowns in rounding, and adapted for the next call.

    ``active``: the states that some derivative reads (None: all). The others' columns are
    zero and are not differenced (SciPy would difference them, twice each, and find zero).
    Returns ``(J, factor, evaluations)``."""
    n = y.size
    cols = np.arange(n) if active is None else np.asarray(active, int)
    factor = np.full(n, _EPS ** 0.5) if factor is None else factor.copy()
    f_sign = 2.0 * (f >= 0).astype(float) - 1.0
    y_scale = f_sign * np.maximum(threshold, np.abs(y))
    h = (y + factor * y_scale) - y
    for i in cols[h[cols] == 0]:
        while h[i] == 0:
            factor[i] *= 10.0
            h[i] = (y[i] + factor[i] * y_scale[i]) - y[i]
    evaluations = 0

    def columns(index, steps):
        nonlocal evaluations
        out = np.empty((n, index.size))
        for c, (i, step) in enumerate(zip(index.tolist(), steps.tolist(), strict=True)):
            shifted = y.copy()
            shifted[i] += step
            out[:, c] = fun(t, shifted)
        evaluations += index.size
        return out

    every = np.arange(cols.size)
    h_c, factor_c = h[cols], factor[cols]
    f_step = columns(cols, h_c)
    diff = f_step - f[:, None]
    max_ind = np.argmax(np.abs(diff), axis=0)
    max_diff = np.abs(diff[max_ind, every])
    scale = np.maximum(np.abs(f[max_ind]), np.abs(f_step[max_ind, every]))
    too_small = max_diff < JAC_DIFF_REJECT * scale
    if np.any(too_small):
        (ind,) = np.nonzero(too_small)
        new_factor = JAC_FACTOR_INCREASE * factor_c[ind]
        states = cols[ind]
        h_new = (y[states] + new_factor * y_scale[states]) - y[states]
        f_new = columns(states, h_new)
        diff_new = f_new - f[:, None]
        max_ind_new = np.argmax(np.abs(diff_new), axis=0)
        r = np.arange(ind.size)
        max_diff_new = np.abs(diff_new[max_ind_new, r])
        scale_new = np.maximum(np.abs(f[max_ind_new]), np.abs(f_new[max_ind_new, r]))
        update = max_diff[ind] * scale_new < max_diff_new * scale[ind]
        if np.any(update):
            (update,) = np.nonzero(update)
            update_ind = ind[update]
            factor_c[update_ind] = new_factor[update]
            h_c[update_ind] = h_new[update]
            diff[:, update_ind] = diff_new[:, update]
            scale[update_ind] = scale_new[update]
            max_diff[update_ind] = max_diff_new[update]
    diff /= h_c
    factor_c[max_diff < JAC_DIFF_SMALL * scale] *= JAC_FACTOR_INCREASE
    factor_c[max_diff > JAC_DIFF_BIG * scale] *= JAC_FACTOR_DECREASE
    factor[cols] = np.maximum(factor_c, JAC_MIN_FACTOR)
    if active is None:
        return diff, factor, evaluations
    jacobian = np.zeros((n, n))
    jacobian[:, cols] = diff
    return jacobian, factor, evaluations


def _norm(x, scale) -> float:
    """SciPy's error norm ``norm(x / scale) / sqrt(size)``, the squares summed one by one in
    the array's flat order (an accumulation, not a BLAS or pairwise reduction, whose order
    depends on the library and the size), as the compiled twin sums them."""
    q = (x / scale).ravel()
    return math.sqrt(float(np.add.accumulate(q * q)[-1])) / math.sqrt(x.size)


def _initial_step(f_of, t0, y0, f0, t_bound, rtol, atol) -> tuple[float, int]:
    """SciPy's ``select_initial_step`` for the error estimator's order 3 (Hairer, Norsett
    and Wanner), on :func:`_norm`; returns (step, function evaluations)."""
    interval = abs(t_bound - t0)
    scale = atol + np.abs(y0) * rtol
    d0, d1 = _norm(y0, scale), _norm(f0, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval)
    f1 = f_of(t0 + h0, y0 + h0 * f0)
    d2 = _norm(f1 - f0, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 4.0)
    return min(100.0 * h0, h1, interval), 1


def lu_factor(a) -> list[int]:
    """The rows ``a`` (lists of floats or of complex numbers, n x n) replaced by their LU
    factors with partial pivoting, pivots chosen by ``|re| + |im|`` as LAPACK's getrf does;
    returns the row swaps. On Python scalars, in the operation order of the compiled
    :func:`cvtlab.solvers.compiled_radau.lu_factor` (the same IEEE products and sums)."""
    n = len(a)
    piv = [0] * n
    size = abs if isinstance(a[0][0], float) else _size
    for k in range(n):
        p, best = k, size(a[k][k])
        for i in range(k + 1, n):
            entry = size(a[i][k])
            if entry > best:
                best, p = entry, i
        piv[k] = p
        if p != k:
            a[k], a[p] = a[p], a[k]
        pivot_row = a[k]
        if best != 0.0:
            inverse = 1.0 / pivot_row[k]
            for i in range(k + 1, n):
                a[i][k] *= inverse
        for i in range(k + 1, n):
            row = a[i]
            m = row[k]
            if m != 0.0:
                for j in range(k + 1, n):
                    row[j] -= m * pivot_row[j]
    return piv


def _size(z: complex) -> float:
    """LAPACK's pivot size ``|re| + |im|`` (of a real number: ``|x|``, the same)."""
    return abs(z.real) + abs(z.imag)


def lu_solve(lu, piv, b) -> None:
    """The list ``b`` replaced by the solution of ``A x = b`` from :func:`lu_factor`'s
    factors (the compiled ``lu_solve``'s order: each entry's products subtracted one by
    one, left to right)."""
    n = len(b)
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(1, n):
        acc, row = b[i], lu[i]
        for j in range(i):
            acc -= row[j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc, row = b[i], lu[i]
        for j in range(i + 1, n):
            acc -= row[j] * b[j]
        b[i] = acc / row[i]


class IterationMatrix:
    """The LU factors of a Newton iteration matrix ``M = diagonal I - J`` (``diagonal``
    ``MU_REAL / h`` or ``MU_COMPLEX / h``) on the ``active`` states: the other states'
    columns of ``J`` are zero, so ``M`` is block lower triangular, its active block
    factored and the rest its diagonal. The twin of the compiled ``_factor`` and
    ``block_solve``, on Python scalars (whose IEEE products and sums are the compiled
    kernel's, where NumPy's BLAS calls sum in the library's own order)."""

    def __init__(self, diagonal, J_rows, active, passive):
        self.diagonal, self.active = diagonal, active
        lu = []
        for i in active:
            row = [-J_rows[i][j] for j in active] if isinstance(diagonal, float) else [
                complex(-J_rows[i][j], 0.0) for j in active]
            row[len(lu)] = diagonal - J_rows[i][i]
            lu.append(row)
        self.piv = lu_factor(lu)
        self.lu = lu
        #: each other state's row of J on the active states
        self.passive = [(p, [J_rows[p][j] for j in active]) for p in passive]

    def solve(self, b: list) -> list:
        """The solution of ``M x = b`` (``b`` a list, replaced): the active block by its LU
        factors, then each other state ``p`` from its row ``diagonal x_p - J[p, active]
        x_active = b_p``."""
        active = self.active
        work = [b[i] for i in active]
        lu_solve(self.lu, self.piv, work)
        diagonal = self.diagonal
        size = len(work)
        for p, row in self.passive:
            acc = b[p]
            for i in range(size):
                acc += row[i] * work[i]
            b[p] = acc / diagonal
        for i in range(size):
            b[active[i]] = work[i]
        return b


def _collocation(fun, t, y, h, Z0, scale, tol, real_matrix, complex_matrix):
    """The simplified Newton iteration of the collocation system (SciPy's
    ``solve_collocation_system``): ``(converged, iterations, Z, rate, evaluations)``, with
    ``y + Z[i]`` the states at ``t + C[i] h``; ``real_matrix``, ``complex_matrix`` the
    :class:`IterationMatrix` of ``MU / h - J``. The stage sums are written out term by term
    (as the compiled twin has them, not as BLAS products)."""
    n = y.size
    m_real = MU_REAL / h
    m_re, m_im = MU_COMPLEX.real / h, MU_COMPLEX.imag / h
    W = _rows3(TI_COLUMNS, Z0)
    Z = Z0
    F = np.empty((3, n))
    times = (t + h * C).tolist()
    dW = np.empty_like(W)
    dW_norm_old, rate, converged = None, None, False
    evaluations = 0
    k = 0
    for k in range(NEWTON_MAXITER):  # noqa: B007  (k counts the iterations done)
        for i in range(3):
            F[i] = fun(times[i], y + Z[i])
        evaluations += 3
        if not np.all(np.isfinite(F)):
            break
        G = _rows3(TI_COLUMNS, F)
        real = (G[0] - m_real * W[0]).tolist()
        re = G[1] - (m_re * W[1] - m_im * W[2])
        im = G[2] - (m_re * W[2] + m_im * W[1])
        dW[0] = real_matrix.solve(real)
        solved = np.array(complex_matrix.solve(list(map(complex, re.tolist(),
                                                            im.tolist()))))
        dW[1] = solved.real
        dW[2] = solved.imag
        dW_norm = _norm(dW, scale)
        if dW_norm_old is not None:
            rate = dW_norm / dW_norm_old
        if rate is not None and (rate >= 1.0 or rate ** float(NEWTON_MAXITER - k)
                                 / (1.0 - rate) * dW_norm > tol):
            break
        W += dW
        Z = _rows3(T_COLUMNS, W)
        if dW_norm == 0.0 or (rate is not None and rate / (1.0 - rate) * dW_norm < tol):
            converged = True
            break
        dW_norm_old = dW_norm
    return converged, k + 1, Z, rate, evaluations


def _rows3(columns, rows):
    """``matrix (3 x 3) . rows (3 x n)`` from the matrix's ``columns`` (3 x 3 x 1), each
    entry's three products summed left to right."""
    return columns[0] * rows[0] + columns[1] * rows[1] + columns[2] * rows[2]


#: the columns of T and TI (for :func:`_rows3`)
T_COLUMNS, TI_COLUMNS = T.T[:, :, None].copy(), TI.T[:, :, None].copy()


def _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old) -> float:
    """Gustafsson's predictive step-size factor (SciPy's ``predict_factor``)."""
    if error_norm_old is None or h_abs_old is None or error_norm == 0.0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0.0:
        return math.inf
    return min(1.0, multiplier) * error_norm ** -0.25


class RadauDense(DenseSolution):
    """The solution between the steps: each step's collocation cubic
    ``y_old + Q (x, x^2, x^3)``, ``x`` the fraction of the step; called as
    :class:`cvtlab.solvers.integrate.DenseSolution` is."""

    def add(self, t_old, t_new, y_old, Q):
        self.steps.append((t_old, t_new - t_old, y_old, Q))
        self.ends.append(t_new)

    def _at(self, k, t):
        t_old, h, y_old, Q = self.steps[k]
        x = (t - t_old) / h
        x2 = x * x
        return Q[:, 0] * x + Q[:, 1] * x2 + Q[:, 2] * (x2 * x) + y_old

    def _on_step(self, k, times):
        """The states (n_states x len(times)) at ``times`` on step ``k``'s cubic (also
        beyond the step: the predictor of the next step's stages)."""
        t_old, h, y_old, Q = self.steps[k]
        x = (times - t_old) / h
        x2 = x * x
        return (Q[:, 0, None] * x + Q[:, 1, None] * x2 + Q[:, 2, None] * (x2 * x)
                + y_old[:, None])


def radau5(fun, t0: float, t_bound: float, y0, *, rtol: float, atol, events=(),
           active=None):
    """Integrate the stiff ``y' = fun(t, y)`` from ``t0`` to ``t_bound`` (forwards).

    ``fun`` takes a float and a float array and returns the derivatives (any sequence of
    floats). ``atol`` a float or one per state. ``events``: callables ``g(t, y)`` with
    attributes ``direction`` (+1 rising, -1 falling, 0 both); every event is terminal.
    ``active``: the states some derivative reads, if not all (:func:`numerical_jacobian`).

    Returns
    -------
    cvtlab.solvers.integrate.Solution
        As :func:`cvtlab.solvers.integrate.dopri5`'s, with ``sol`` a :class:`RadauDense`
        and ``njev`` the Jacobian evaluations (``nfev`` counts the right-hand side calls
        outside the Jacobians, as SciPy's).

    Examples
    --------
    >>> run = radau5(lambda t, y: [-1000.0 * (y[0] - math.cos(t))], 0.0, 1.0, [0.0],
    ...              rtol=1e-6, atol=1e-9)
    >>> run.status, round(float(run.y[0, -1]), 4)
    (0, 0.5411)
    """
    def f_of(t, y):
        return np.asarray(fun(t, y), float)

    n = len(y0)
    atol_v = np.full(n, float(atol)) if np.ndim(atol) == 0 else np.asarray(atol, float)
    t, y = float(t0), np.asarray(y0, float).copy()
    f = f_of(t, y)
    sol = RadauDense()
    if t_bound == t:  # no step (SciPy's ConstantDenseOutput)
        sol.steps.append((t, 1.0, y, np.zeros((n, 3))))
        sol.ends.append(t)
        return _ended(Solution(t, y, sol, 0, [np.empty(0) for _ in events], 1, "the solver "
                               "successfully reached the end of the interval"), 0)
    h_proposed, nfev = _initial_step(f_of, t, y, f, t_bound, rtol, atol_v)
    nfev += 1
    newton_tol = max(10.0 * _EPS / rtol, min(0.03, rtol ** 0.5))
    J, jac_factor, extra = numerical_jacobian(f_of, t, y, f, atol_v, None, active)
    njev, J_rows = 1, J.tolist()
    active = list(range(n)) if active is None else [int(i) for i in active]
    passive = [i for i in range(n) if i not in active]
    h_proposed_old = error_norm_previous = None
    real_matrix = complex_matrix = None
    current_jac = True
    directions = [getattr(event, "direction", 0.0) for event in events]
    g = [event(t, y) for event in events]
    t_events = [np.empty(0) for _ in events]
    while True:
        # SciPy's bookkeeping: the predictor compares this step with the step proposed
        # before it (h_proposed_old), not with the one taken after rejections
        min_step = 10.0 * abs(math.nextafter(t, math.inf) - t)
        if h_proposed < min_step:
            h_abs, h_abs_old, error_norm_old = min_step, None, None
        else:
            h_abs, h_abs_old, error_norm_old = h_proposed, h_proposed_old, error_norm_previous
        rejected = False
        while True:
            if h_abs < min_step:
                return _ended(Solution(t, y, sol, -1, t_events, nfev, f"the step size fell "
                                       f"below {min_step:.3g} s at t = {t:.9g} s"), njev)
            t_new = min(t + h_abs, t_bound)
            h = t_new - t
            h_abs = abs(h)
            Z0 = (np.zeros((3, n)) if not sol.steps else
                  sol._on_step(len(sol.steps) - 1, t + h * C).T - y)
            scale = atol_v + np.abs(y) * rtol
            converged = False
            while not converged:
                if real_matrix is None:
                    real_matrix = IterationMatrix(MU_REAL / h, J_rows, active, passive)
                    complex_matrix = IterationMatrix(MU_COMPLEX / h, J_rows, active,
                                                     passive)
                converged, n_iter, Z, rate, used = _collocation(
                    f_of, t, y, h, Z0, scale, newton_tol, real_matrix, complex_matrix)
                nfev += used
                if not converged:
                    if current_jac:
                        break
                    J, jac_factor, _ = numerical_jacobian(f_of, t, y, f, atol_v, jac_factor,
                                                          active)
                    J_rows = J.tolist()
                    njev += 1
                    current_jac = True
                    real_matrix = None
            if not converged:
                h_abs *= 0.5
                real_matrix = None
                continue
            y_new = y + Z[-1]
            ZE = (Z[0] * E[0] + Z[1] * E[1] + Z[2] * E[2]) / h
            error = np.array(real_matrix.solve((f + ZE).tolist()))
            scale = atol_v + np.maximum(np.abs(y), np.abs(y_new)) * rtol
            error_norm = _norm(error, scale)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if rejected and error_norm > 1.0:
                error = np.array(real_matrix.solve((f_of(t, y + error) + ZE).tolist()))
                nfev += 1
                error_norm = _norm(error, scale)
            if error_norm > 1.0:
                factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
                h_abs *= max(MIN_FACTOR, safety * factor)
                real_matrix = None
                rejected = True
            else:
                break
        recompute_jac = n_iter > 2 and rate > 1e-3
        factor = min(MAX_FACTOR, safety * _predict_factor(h_abs, h_abs_old, error_norm,
                                                          error_norm_old))
        if not recompute_jac and factor < 1.2:
            factor = 1.0
        else:
            real_matrix = None
        f_new = f_of(t_new, y_new)
        nfev += 1
        if recompute_jac:
            J, jac_factor, _ = numerical_jacobian(f_of, t_new, y_new, f_new, atol_v,
                                                  jac_factor, active)
            J_rows = J.tolist()
            njev += 1
            current_jac = True
        else:
            current_jac = False
        h_proposed_old, error_norm_previous = h_proposed, error_norm
        h_proposed = h_abs * factor
        sol.add(t, t_new, y, Z[0][:, None] * P[0] + Z[1][:, None] * P[1]
                + Z[2][:, None] * P[2])
        if events:
            g_new = [event(t_new, y_new) for event in events]
            step = len(sol.steps) - 1
            fired = locate_events(events, directions, g, g_new, t, t_new,
                                  lambda tt, step=step: sol._at(step, tt))
            if fired is not None:
                root, k = fired
                t_events[k] = np.array([root])
                return _ended(Solution(root, sol(root), sol, 1, t_events, nfev,
                                       "a termination event occurred"), njev)
            g = g_new
        t, y, f = t_new, y_new, f_new
        if t >= t_bound:
            return _ended(Solution(t, y, sol, 0, t_events, nfev, "the solver successfully "
                                   "reached the end of the interval"), njev)


def _ended(solution: Solution, njev: int) -> Solution:
    solution.njev = njev
    return solution
