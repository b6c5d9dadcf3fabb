"""The compiled Radau IIA integrator (order 5) of one hybrid-mode segment (numba; the
optional ``fast`` extra).

A port of SciPy's :class:`scipy.integrate.Radau` (``scipy/integrate/_ivp/radau.py`` and the
dense finite-difference Jacobian ``num_jac`` of ``_ivp/common.py``; SciPy is BSD-3 licensed,
Copyright (c) 2001-2002 Enthought, Inc. and 2003- SciPy Developers), which follows E. Hairer
and G. Wanner, *Solving Ordinary Differential Equations II: Stiff and Differential-Algebraic
Problems*, Sec. IV.8: the three-stage collocation system solved by a simplified Newton
iteration in the eigenbasis of the Butcher matrix (one real and one complex linear system
per iteration, at most :data:`NEWTON_MAXITER`), the third-order embedded error estimate
(with the extra solve after a rejection), Gustafsson's predictive step-size control, the
Jacobian and its LU factors kept while the step changes by less than 20 %, the Jacobian
by forward differences with SciPy's adaptive increments, the first step of Hairer, Norsett
and Wanner (order 3), and the cubic collocation polynomial as the dense output (``Q = Z^T
P``). The same algorithm, the same constants and the same decisions: on Robertson's
kinetics and a stiff oscillator it takes SciPy's steps (to 1e-7 and 1e-9), with the same
counts of calls, Jacobians and LU factorisations (``tests/test_compiled.py``). Bit for bit
SciPy's it is not: LAPACK and BLAS sum in their own order, and Radau's step control
amplifies the last bit where its error estimate cancels or its error norm is at rounding
level after an easy step (the next step's prediction uses it). The reference path's port
(:mod:`cvtlab.solvers.integrate_radau`) therefore does this kernel's arithmetic in this
kernel's order, and the two take the same steps on the CVT model. The LU factorisations
(partial pivoting, as LAPACK's getrf) are written out for the small real and complex
systems here (the active block of n = 11 or 13 states): a factorisation and four solves
take 1.2 us real / 1.8 us complex, against 5.2 / 13 us by numba's ``np.linalg.solve``
(which factors on every solve). Powers are taken by ``pow`` and roots by ``sqrt`` on both
paths (numba raises a float to an integer power by repeated squaring, Python by ``pow``).

Terminal events are located as in :mod:`cvtlab.solvers.compiled_integrate` (the same
helpers): a sign change in the event's direction between two steps, Brent's method on the
step's dense output, the first root, moved to the far side of the crossing.

:func:`segment` runs on the model's compiled right-hand side and events; :func:`on` builds it
from the same code on another system's (a test's). Only :mod:`cvtlab.solvers.
simulate_compiled` imports this module (it imports numba).
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit

from cvtlab.solvers.compiled_integrate import (
    EPS,
    EVENT,
    NO_ROOT,
    REACHED,
    STEP_TOO_SMALL,
    _brent,
    _grow,
    _past_event,
    dense_at,
    event_value,
    step_of,
)
from cvtlab.solvers.compiled_rhs import GOVERNOR_LAG, N_AUX, TYRE, evaluate
from cvtlab.solvers.integrate_radau import (
    JAC_DIFF_BIG,
    JAC_DIFF_REJECT,
    JAC_DIFF_SMALL,
    JAC_FACTOR_DECREASE,
    JAC_FACTOR_INCREASE,
    JAC_MIN_FACTOR,
    MAX_FACTOR,
    MIN_FACTOR,
    MU_COMPLEX,
    MU_REAL,
    NEWTON_MAXITER,
    TI,
    C,
    E,
    P,
    T,
)

# SciPy's constants, shared with the reference path's port
TI_REAL = TI[0].copy()
#: TI_COMPLEX = TI[1] + 1j TI[2], kept as its real and imaginary parts
TI_RE, TI_IM = TI[1].copy(), TI[2].copy()
JAC_INCREASE, JAC_DECREASE = JAC_FACTOR_INCREASE, JAC_FACTOR_DECREASE
_MR, _MI = MU_COMPLEX.real, MU_COMPLEX.imag
_FAST = dict(cache=True, error_model="numpy")
#: The kernels that allocate nothing: without numba's reference counting (its atomic
#: increments and decrements for every array argument and view were a third of a run).
_LEAF = dict(_FAST, _nrt=False)


@njit(**_LEAF)
def lu_factor(a, piv):
    """``a`` (real or complex, n x n) replaced by its LU factors with partial pivoting (the
    row swaps in ``piv``), pivots chosen by ``|re| + |im|`` as LAPACK's getrf does."""
    n = a.shape[0]
    for k in range(n):
        p = k
        best = abs(a[k, k].real) + abs(a[k, k].imag)
        for i in range(k + 1, n):
            size = abs(a[i, k].real) + abs(a[i, k].imag)
            if size > best:
                best, p = size, i
        piv[k] = p
        if p != k:
            for j in range(n):
                a[k, j], a[p, j] = a[p, j], a[k, j]
        if best != 0.0:
            inverse = 1.0 / a[k, k]
            for i in range(k + 1, n):
                a[i, k] *= inverse
        for i in range(k + 1, n):
            m = a[i, k]
            if m != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= m * a[k, j]


@njit(**_LEAF)
def lu_solve(lu, piv, b):
    """``b`` replaced by the solution of ``A x = b`` from :func:`lu_factor`'s factors."""
    n = b.size
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= lu[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= lu[i, j] * b[j]
        b[i] = acc / lu[i, i]


@njit(**_LEAF)
def _norm(x, scale):
    """SciPy's ``norm(x / scale)``: the RMS of the scaled entries of a vector ``x``."""
    total = 0.0
    for i in range(x.size):
        v = x[i] / scale[i]
        total += v * v
    return math.sqrt(total) / math.sqrt(x.size)


@njit(**_LEAF)
def _norm_stages(x, scale):
    """:func:`_norm` of the stages ``x`` (3 x n, scale along a row), summed in its flat
    order."""
    total = 0.0
    for i in range(x.shape[0]):
        for k in range(x.shape[1]):
            v = x[i, k] / scale[k]
            total += v * v
    return math.sqrt(total) / math.sqrt(x.size)


@njit(**_LEAF)
def num_jac(t, y, f, threshold, factor, J, mode, data, work, f_new, aux, active, space):
    """SciPy's ``num_jac`` (dense): forward differences into ``J``, the increments from
    ``factor`` (updated in place as SciPy returns it); returns the calls made. Only the
    ``active`` columns (:func:`active_states`; the others stay as they are, zero) are
    differenced, as :func:`cvtlab.solvers.integrate_radau.numerical_jacobian` does."""
    n = y.size
    h, y_scale, max_diff, scale, column = space[0], space[1], space[2], space[3], space[4]
    for i in active:
        sign = 1.0 if f[i] >= 0.0 else -1.0
        y_scale[i] = sign * max(threshold[i], abs(y[i]))
        h[i] = (y[i] + factor[i] * y_scale[i]) - y[i]
        while h[i] == 0.0:
            factor[i] *= 10.0
            h[i] = (y[i] + factor[i] * y_scale[i]) - y[i]
    calls = 0
    for j in active:
        for i in range(n):
            work[i] = y[i] + (h[j] if i == j else 0.0)
        evaluate(t, work, mode, data, f_new, aux, False)
        calls += 1
        row, top = 0, -1.0
        for i in range(n):
            J[i, j] = f_new[i] - f[i]
            if abs(J[i, j]) > top:
                row, top = i, abs(J[i, j])
        max_diff[j] = abs(J[row, j])
        scale[j] = max(abs(f[row]), abs(f_new[row]))
    for j in active:
        if not max_diff[j] < JAC_DIFF_REJECT * scale[j]:
            continue
        new_factor = JAC_INCREASE * factor[j]
        h_new = (y[j] + new_factor * y_scale[j]) - y[j]
        for i in range(n):
            work[i] = y[i] + (h_new if i == j else 0.0)
        evaluate(t, work, mode, data, f_new, aux, False)
        calls += 1
        row, top = 0, -1.0
        for i in range(n):
            column[i] = f_new[i] - f[i]
            if abs(column[i]) > top:
                row, top = i, abs(column[i])
        max_diff_new = abs(column[row])
        scale_new = max(abs(f[row]), abs(f_new[row]))
        if max_diff[j] * scale_new < max_diff_new * scale[j]:
            factor[j], h[j] = new_factor, h_new
            for i in range(n):
                J[i, j] = column[i]
            scale[j], max_diff[j] = scale_new, max_diff_new
    for j in active:
        for i in range(n):
            J[i, j] /= h[j]
        if max_diff[j] < JAC_DIFF_SMALL * scale[j]:
            factor[j] *= JAC_INCREASE
        elif max_diff[j] > JAC_DIFF_BIG * scale[j]:
            factor[j] *= JAC_DECREASE
        factor[j] = max(factor[j], JAC_MIN_FACTOR)
    return calls


@njit(**_LEAF)
def _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old):
    """SciPy's ``predict_factor`` (NaN for its None)."""
    if math.isnan(error_norm_old) or math.isnan(h_abs_old) or error_norm == 0.0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0.0:
        return math.inf
    return min(1.0, multiplier) * error_norm ** -0.25


@njit(**_LEAF)
def _collocation(t, y, h, Z0, scale, tol, lu_real, piv_real, lu_complex, piv_complex,
                 mode, data, Z, F, W, dW, b_real, b_complex, work, aux, J, active, passive,
                 diagonals, work_real, work_complex):
    """SciPy's ``solve_collocation_system`` (``Z`` the result, from ``Z0``): returns
    ``(converged, n_iter, rate)`` (rate NaN for None)."""
    n = y.size
    m_real = MU_REAL / h
    m_re, m_im = _MR / h, _MI / h  # MU_COMPLEX / h
    for i in range(3):
        for k in range(n):
            W[i, k] = TI[i, 0] * Z0[0, k] + TI[i, 1] * Z0[1, k] + TI[i, 2] * Z0[2, k]
    for i in range(3):
        for k in range(n):
            Z[i, k] = Z0[i, k]
    dW_norm_old, rate = math.nan, math.nan
    converged = False
    k = 0
    for k in range(NEWTON_MAXITER):
        finite = True
        for i in range(3):
            for m in range(n):
                work[m] = y[m] + Z[i, m]
            evaluate(t + h * C[i], work, mode, data, F[i], aux, False)
            for m in range(n):
                if not math.isfinite(F[i, m]):
                    finite = False
        if not finite:
            break
        for m in range(n):
            b_real[m] = (F[0, m] * TI_REAL[0] + F[1, m] * TI_REAL[1]
                         + F[2, m] * TI_REAL[2]) - m_real * W[0, m]
            re = F[0, m] * TI_RE[0] + F[1, m] * TI_RE[1] + F[2, m] * TI_RE[2]
            im = F[0, m] * TI_IM[0] + F[1, m] * TI_IM[1] + F[2, m] * TI_IM[2]
            b_complex[m] = complex(re - (m_re * W[1, m] - m_im * W[2, m]),
                                   im - (m_re * W[2, m] + m_im * W[1, m]))
        block_solve(lu_real, piv_real, b_real, J, active, passive, diagonals[0].real,
                    work_real)
        block_solve(lu_complex, piv_complex, b_complex, J, active, passive, diagonals[1],
                    work_complex)
        for m in range(n):
            dW[0, m] = b_real[m]
            dW[1, m] = b_complex[m].real
            dW[2, m] = b_complex[m].imag
        dW_norm = _norm_stages(dW, scale)
        if not math.isnan(dW_norm_old):
            rate = dW_norm / dW_norm_old
        if not math.isnan(rate) and (rate >= 1.0 or rate ** float(NEWTON_MAXITER - k)
                                     / (1.0 - rate) * dW_norm > tol):
            break
        for i in range(3):
            for m in range(n):
                W[i, m] += dW[i, m]
        for i in range(3):
            for m in range(n):
                Z[i, m] = T[i, 0] * W[0, m] + T[i, 1] * W[1, m] + T[i, 2] * W[2, m]
        if dW_norm == 0.0 or (not math.isnan(rate) and rate / (1.0 - rate) * dW_norm < tol):
            converged = True
            break
        dW_norm_old = dW_norm
    return converged, k + 1, rate


@njit(**_LEAF)
def _factor(J, h, active, lu_real, piv_real, lu_complex, piv_complex):
    """The LU factors of the iteration matrices ``M = MU_REAL / h I - J`` and ``MU_COMPLEX
    / h I - J`` on the ``active`` states (:func:`active_states`): the other states' columns
    of ``J`` are zero, so ``M`` is block lower triangular, its active block (factored here)
    apart and the rest its diagonal (:func:`block_solve`). Returns the two diagonals."""
    m_real = MU_REAL / h
    m_complex = MU_COMPLEX / h
    for i in range(active.size):
        for j in range(active.size):
            lu_real[i, j] = -J[active[i], active[j]]
            lu_complex[i, j] = -J[active[i], active[j]]
        lu_real[i, i] = m_real - J[active[i], active[i]]
        lu_complex[i, i] = m_complex - J[active[i], active[i]]
    lu_factor(lu_real, piv_real)
    lu_factor(lu_complex, piv_complex)
    return m_real, m_complex


@njit(**_LEAF)
def block_solve(lu, piv, b, J, active, passive, diagonal, work):
    """``b`` replaced by the solution of ``M x = b`` for :func:`_factor`'s ``M = diagonal I -
    J``: the active block by its LU factors, then each other state ``p``, whose column of
    ``J`` is zero, from its row ``diagonal x_p - J[p, active] x_active = b_p``."""
    for i in range(active.size):
        work[i] = b[active[i]]
    lu_solve(lu, piv, work)
    for p in passive:
        acc = b[p]
        for i in range(active.size):
            acc += J[p, active[i]] * work[i]
        b[p] = acc / diagonal
    for i in range(active.size):
        b[active[i]] = work[i]


@njit(**_FAST)
def active_states(data, n):
    """The states some derivative reads (:attr:`SimulationModel.active_states`: the
    speeds, travel, sheave speed, distance and controller; the vehicle's speed with a
    traction-limited tyre; a lagging governor's sensed speed, the last state); the work
    and loss integrals are the others."""
    par = data[0]
    found = np.empty(n, np.int64)
    count = 0
    for i in range(n):
        if (i <= 4 or i == 10 or (i == 11 and par[TYRE] != 0.0)
                or (i == n - 1 and par[GOVERNOR_LAG] > 0.0)):
            found[count] = i
            count += 1
    return found[:count].copy()


@njit(**_FAST)
def segment(t0, t_bound, y0, mode, data, rtol, atol, codes, params, directions):
    """Integrate ``mode`` from ``(t0, y0)`` to ``t_bound`` or its first event (the model's
    events of ``codes``, ``params`` and ``directions``, as
    :func:`cvtlab.solvers.compiled_integrate.segment` has them).

    Returns ``(status, t, y, event, counts, ends, t_olds, hs, y_olds, Qs, detail)`` as
    :func:`cvtlab.solvers.compiled_integrate.segment` does, ``counts`` the right-hand-side
    calls (SciPy's ``nfev``: those of the Jacobians not counted), Jacobians and LU
    factorisations; the dense output's ``Qs`` are Radau's (n x 3 per step)."""
    n = y0.size
    n_events = codes.size
    counts = np.zeros(3, np.int64)  # nfev, njev, nlu
    t = t0
    y = y0.copy()
    f = np.empty(n)
    aux = np.empty(N_AUX)
    scratch_y, scratch_dy, scratch_aux = np.empty(n), np.empty(n), np.empty(N_AUX)
    evaluate(t, y, mode, data, f, aux)
    counts[0] = 1
    capacity = 64
    ends, t_olds, hs = np.empty(capacity), np.empty(capacity), np.empty(capacity)
    y_olds, Qs = np.empty((capacity, n)), np.empty((capacity, n, 3))
    count = 0
    if t_bound == t0:  # no step (SciPy's ConstantDenseOutput)
        ends[0], t_olds[0], hs[0] = t0, t0, 1.0
        y_olds[0] = y
        Qs[0] = 0.0
        return (REACHED, t, y, -1, counts, ends[:1], t_olds[:1], hs[:1], y_olds[:1],
                Qs[:1], 0.0)
    # select_initial_step with the error estimator's order 3
    interval = abs(t_bound - t0)
    scale = atol + np.abs(y) * rtol
    d0, d1 = _norm(y, scale), _norm(f, scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, interval)
    f1 = np.empty(n)
    evaluate(t0 + h0, y + h0 * f, mode, data, f1, scratch_aux)
    counts[0] += 1
    d2 = _norm(f1 - f, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 4.0)
    h_abs_next = min(100.0 * h0, h1, interval)
    h_abs_old_next, error_norm_old_next = math.nan, math.nan
    newton_tol = max(10.0 * EPS / rtol, min(0.03, rtol ** 0.5))
    active = active_states(data, n)
    passive = np.array([i for i in range(n) if i not in set(active)], np.int64)
    na = active.size
    J = np.zeros((n, n))  # the passive states' columns stay zero
    jac_space = np.empty((5, n))  # num_jac's increments, scales, differences, a column
    jac_factor = np.full(n, EPS ** 0.5)
    num_jac(t, y, f, atol, jac_factor, J, mode, data, scratch_y, scratch_dy, scratch_aux,
            active, jac_space)
    counts[1] = 1
    current_jac = True
    lu_real, lu_complex = np.empty((na, na)), np.empty((na, na), np.complex128)
    piv_real, piv_complex = np.empty(na, np.int64), np.empty(na, np.int64)
    work_real, work_complex = np.empty(na), np.empty(na, np.complex128)
    diagonals = np.zeros(2, np.complex128)  # of the factored matrices
    have_lu = False
    Z0, Z, F = np.empty((3, n)), np.empty((3, n)), np.empty((3, n))
    W, dW = np.empty((3, n)), np.empty((3, n))
    b_real, b_complex = np.empty(n), np.empty(n, np.complex128)
    y_new, f_new, error, ZE = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    g, g_new = np.empty(n_events), np.empty(n_events)
    for k in range(n_events):
        g[k] = 1.0 if directions[k] < 0 else -1.0  # every event is on its safe side at t0
    while True:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs_next < min_step:
            h_abs, h_abs_old, error_norm_old = min_step, math.nan, math.nan
        else:
            h_abs, h_abs_old, error_norm_old = h_abs_next, h_abs_old_next, error_norm_old_next
        rejected = False
        while True:
            if h_abs < min_step:
                return (STEP_TOO_SMALL, t, y, -1, counts, ends[:count], t_olds[:count],
                        hs[:count], y_olds[:count], Qs[:count], min_step)
            t_new = t + h_abs
            if t_new - t_bound > 0.0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            if count == 0:
                Z0[:] = 0.0
            else:  # the last step's collocation polynomial, extrapolated
                last = count - 1
                for i in range(3):
                    dense_at(t_olds[last], hs[last], y_olds[last], Qs[last], t + h * C[i],
                             Z0[i])
                    for m in range(n):
                        Z0[i, m] -= y[m]
            for m in range(n):
                scale[m] = atol[m] + abs(y[m]) * rtol
            converged = False
            while not converged:
                if not have_lu:
                    diagonals[0], diagonals[1] = _factor(J, h, active, lu_real, piv_real,
                                                         lu_complex, piv_complex)
                    counts[2] += 2
                    have_lu = True
                converged, n_iter, rate = _collocation(
                    t, y, h, Z0, scale, newton_tol, lu_real, piv_real, lu_complex,
                    piv_complex, mode, data, Z, F, W, dW, b_real, b_complex, scratch_y,
                    scratch_aux, J, active, passive, diagonals, work_real, work_complex)
                counts[0] += 3 * n_iter
                if not converged:
                    if current_jac:
                        break
                    num_jac(t, y, f, atol, jac_factor, J, mode, data, scratch_y, scratch_dy,
                            scratch_aux, active, jac_space)
                    counts[1] += 1
                    current_jac = True
                    have_lu = False
            if not converged:
                h_abs *= 0.5
                have_lu = False
                continue
            for m in range(n):
                y_new[m] = y[m] + Z[2, m]
                ZE[m] = (Z[0, m] * E[0] + Z[1, m] * E[1] + Z[2, m] * E[2]) / h
                error[m] = f[m] + ZE[m]
            block_solve(lu_real, piv_real, error, J, active, passive, diagonals[0].real,
                        work_real)
            for m in range(n):
                scale[m] = atol[m] + max(abs(y[m]), abs(y_new[m])) * rtol
            error_norm = _norm(error, scale)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if rejected and error_norm > 1.0:
                for m in range(n):
                    scratch_y[m] = y[m] + error[m]
                evaluate(t, scratch_y, mode, data, error, scratch_aux, False)
                counts[0] += 1
                for m in range(n):
                    error[m] += ZE[m]
                block_solve(lu_real, piv_real, error, J, active, passive,
                            diagonals[0].real, work_real)
                error_norm = _norm(error, scale)
            if error_norm > 1.0:
                factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
                h_abs *= max(MIN_FACTOR, safety * factor)
                have_lu = False
                rejected = True
            else:
                break
        recompute_jac = n_iter > 2 and rate > 1e-3
        factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
        factor = min(MAX_FACTOR, safety * factor)
        if not recompute_jac and factor < 1.2:
            factor = 1.0
        else:
            have_lu = False
        evaluate(t_new, y_new, mode, data, f_new, aux)  # aux: the events at t_new
        counts[0] += 1
        if recompute_jac:
            num_jac(t_new, y_new, f_new, atol, jac_factor, J, mode, data, scratch_y,
                    scratch_dy, scratch_aux, active, jac_space)
            counts[1] += 1
            current_jac = True
        else:
            current_jac = False
        h_abs_old_next, error_norm_old_next = h_abs_next, error_norm
        h_abs_next = h_abs * factor
        if count == ends.size:
            ends, t_olds, hs, y_olds, Qs = _grow(ends, t_olds, hs, y_olds, Qs)
        ends[count], t_olds[count], hs[count] = t_new, t, t_new - t
        y_olds[count] = y
        for m in range(n):  # Q = Z^T P
            for j in range(3):
                Qs[count, m, j] = Z[0, m] * P[0, j] + Z[1, m] * P[1, j] + Z[2, m] * P[2, j]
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
                    root = _brent(k, t, t_new, t0, count - 1, t_olds, hs, y_olds,
                                  Qs, mode, data, codes, params, directions, scratch_y,
                                  scratch_dy, scratch_aux)
                    if math.isnan(root):
                        return (NO_ROOT, t, y, k, counts, ends[:count], t_olds[:count],
                                hs[:count], y_olds[:count], Qs[:count], t_new)
                    if root < best:
                        best, fired = root, k
            if fired >= 0:
                y_event = np.empty(n)
                step = step_of(ends, count, best)
                dense_at(t_olds[step], hs[step], y_olds[step], Qs[step], best, y_event)
                t_far = _past_event(fired, best, y_event, t0, ends, count,
                                    t_olds, hs, y_olds, Qs, mode, data, codes, params,
                                    directions, scratch_dy, scratch_aux)
                return (EVENT, t_far, y_event, fired, counts, ends[:count], t_olds[:count],
                        hs[:count], y_olds[:count], Qs[:count], 0.0)
            g[:] = g_new
        t = t_new
        y[:] = y_new
        f[:] = f_new
        if t >= t_bound:
            return (REACHED, t, y, -1, counts, ends[:count], t_olds[:count], hs[:count],
                    y_olds[:count], Qs[:count], 0.0)


def on(rhs, event):
    """:func:`segment` compiled from its own code on another right-hand side and other event
    functions (jitted functions of the signatures of :func:`~cvtlab.solvers.compiled_rhs.
    evaluate` and :func:`~cvtlab.solvers.compiled_integrate.event_value`): every kernel
    that calls them rebuilt with those in their place (not cached). For testing the
    integrator on systems of known behaviour (``tests/test_compiled.py``)."""
    from cvtlab.solvers import compiled_integrate

    names = {"evaluate": rhs, "event_value": event}
    names["_event_at"] = _rebuilt(compiled_integrate._event_at, names)
    for name in ("_brent", "_past_event"):
        names[name] = _rebuilt(getattr(compiled_integrate, name), names)
    names["active_states"] = _every_state
    names["num_jac"] = _rebuilt(num_jac, names)
    names["_collocation"] = _rebuilt(_collocation, names)
    return _rebuilt(segment, names)


@njit
def _every_state(data, n):
    """Every state active (a test system's, for :func:`on`)."""
    return np.arange(n)


def _rebuilt(kernel, names):
    """``kernel`` (a numba dispatcher) jitted anew with the globals ``names`` replaced."""
    py = kernel.py_func
    scope = dict(py.__globals__)
    scope.update(names)
    options = {k: v for k, v in kernel.targetoptions.items() if k not in ("cache", "nopython")}
    return njit(**options)(types.FunctionType(py.__code__, scope, py.__name__,
                                              py.__defaults__, py.__closure__))
