"""The compiled output of a time-domain run: states, auxiliary values and belt tensions on
the output grid, and the summary's moving median (numba; the optional ``fast`` extra).

The twin of the reference's output assembly for the compiled path
(:func:`cvtlab.solvers.simulate_output.reference_columns`), one pass over each segment's
grid points (:func:`grid_segment`): the states from the segment's dense output (Shampine's
interpolant, as :class:`~cvtlab.solvers.integrate.DenseSolution`), the auxiliary values
from the compiled right-hand side (:func:`cvtlab.solvers.compiled_rhs.evaluate`, the
scalar twin of the vectorised :func:`cvtlab.solvers.simulate_columns.segment_aux`), and
the belt's tight and slack tensions from creep theory at the secondary clamp
(:meth:`CvtModel.belt_state`'s ``solve_tensions``, by the same safeguarded Halley
iteration, started from the previous grid points' exponent:
:func:`~cvtlab.solvers.compiled_rhs.creep_solve_from`). Besides: a segment's states at
one time (for the summary's root searches).

Only :mod:`cvtlab.solvers.simulate_compiled` imports this module (it imports numba).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from cvtlab.solvers.compiled_integrate import dense_at, step_of
from cvtlab.solvers.compiled_rhs import (
    A_CAP,
    A_CAP_SIGNED,
    A_FAV,
    A_FT,
    A_NT,
    A_R,
    A_RP,
    A_RS,
    A_S,
    A_SD,
    A_SLIP,
    A_TAU,
    A_TE,
    A_THROTTLE,
    A_TYRE_SLIP,
    A_V,
    A_WE,
    A_WS,
    BELT_SLIP,
    BELT_SLIP_CODE,
    K_CAP,
    M_PER_LENGTH,
    MU_S,
    RW_OVER_G,
    TAN_S,
    TYRE,
    creep_solve_from,
    evaluate,
    geometry,
    leaf,
    secondary_clamp,
    throttle_at,
)


@leaf
def belt_tensions(a, par, helix, geo, guess):
    """The belt's (tight, slack) tensions at the auxiliary values ``a``: creep theory at the
    secondary clamp (:meth:`CvtModel.belt_state`, ``solve_tensions``): the clamp the helix
    gives the belt torque ``|tau_b|`` (upshift direction) sets the tension level, the pull
    ``|tau_b| / r_p`` their split, plus the centrifugal tension ``m' (omega_e r_p)^2``.
    Also the active arc's exponent, the next point's ``guess`` (the creep closure's Halley
    iteration starts there: :func:`~cvtlab.solvers.compiled_rhs.creep_solve_from`; < 0:
    from scratch)."""
    torque = abs(a[A_TAU])
    r_p, r_s = geo[0], geo[1]
    tc = par[M_PER_LENGTH] * (a[A_WE] * r_p) ** 2
    f_s = secondary_clamp(torque * (r_s / r_p), 1, geo, par, helix)
    u, diff, _, x = creep_solve_from(2.0 * par[TAN_S] * f_s, torque / r_p, geo[3], par[MU_S],
                                     guess)
    slack = tc + u
    return slack + diff, slack, x


@leaf
def grid_segment(grid, lo, hi, ends, t_olds, hs, y_olds, Qs, mode, data, states, aux,
                 tensions, y, dy, a, full):
    """The output grid's points ``lo:hi`` (those of one segment, in ``mode``; its steps
    ``ends`` ... ``Qs`` as :func:`cvtlab.solvers.compiled_integrate.segment` returns them)
    in one pass: at each, the states from the dense output (Shampine's interpolant of the
    step holding it) into ``states`` (n_states x m), the right-hand side's auxiliary values
    there into ``aux`` (N_AUX x m) and the belt's (tight, slack) tensions into
    ``tensions`` (2 x m), the creep closure started from the exponent extrapolated
    linearly from the previous two points' (the previous one's when it is the first or the
    extrapolation is negative); ``y``, ``dy``, ``a`` are scratch. Not ``full``: only the
    auxiliary values of :func:`summary_aux`, no tensions. (A kernel without reference
    counting: the views it takes per point cost nothing.)"""
    par, travel, values, slopes, helix = data[0], data[1], data[2], data[3], data[4]
    last = before = -1.0  # the previous two points' exponents (< 0: none)
    for p in range(lo, hi):
        t = grid[p]
        j = step_of(ends, ends.size, t)
        dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], t, y)
        for i in range(y.size):
            states[i, p] = y[i]
        if not full:
            summary_aux(t, y, mode, data, a)
            for i in SUMMARY_AUX:
                aux[i, p] = a[i]
            continue
        evaluate(t, y, mode, data, dy, a)
        for i in range(a.size):
            aux[i, p] = a[i]
        geo = geometry(a[A_S], par, travel, values, slopes)
        guess = last
        if before >= 0.0 and last >= 0.0 and 2.0 * last - before >= 0.0:
            guess = 2.0 * last - before
        before = last
        tensions[0, p], tensions[1, p], last = belt_tensions(a, par, helix, geo, guess)


#: The auxiliary values :func:`summary_aux` gives.
SUMMARY_AUX = (A_WE, A_WS, A_S, A_R, A_V, A_RP, A_RS, A_THROTTLE, A_FAV, A_CAP_SIGNED, A_CAP,
               A_SLIP)


@leaf
def summary_aux(t, y, mode, data, a):
    """The auxiliary values a summary-only run's columns read (:data:`SUMMARY_AUX`:
    speeds, travel, ratio, radii, throttle, clamp, capacity, slip), by the right-hand
    side's own operations in its order (:func:`cvtlab.solvers.compiled_rhs.evaluate`), so
    the same bits, without its forces and derivatives."""
    par, travel, values, slopes, steps, table = data[0], data[1], data[2], data[3], data[7], \
        data[8]
    we, ws, s, integral = y[0], y[1], y[2], y[10]
    v = y[11] if par[TYRE] != 0.0 else 0.0
    geo = geometry(s, par, travel, values, slopes)
    r_p, r_s = geo[0], geo[1]
    R = r_s / r_p
    if mode[7] == 0:
        v = ws * par[RW_OVER_G]  # gripping: the vehicle at the wheels' rolling speed
    if mode[0] != BELT_SLIP_CODE:
        we = R * ws
    throttle, _ = throttle_at(t, v, integral, mode[5], steps, table)
    F_av = geo[5] * we * we - geo[6]
    if mode[6] == 0 and F_av > 0.0:
        F_av = 0.0
    cap_signed = par[K_CAP] * r_p * F_av if par[BELT_SLIP] != 0.0 else math.inf
    a[A_WE], a[A_WS], a[A_S], a[A_R], a[A_V], a[A_RP], a[A_RS] = we, ws, s, R, v, r_p, r_s
    a[A_THROTTLE], a[A_FAV], a[A_CAP_SIGNED] = throttle, F_av, cap_signed
    a[A_CAP] = cap_signed if cap_signed > 0.0 else 0.0
    a[A_SLIP] = we - R * ws


@leaf
def grid_run(grid, starts, first, modes, ends, t_olds, hs, y_olds, Qs, data, states, aux,
             tensions, flags, y, dy, a, full):
    """:func:`grid_segment` over a whole run in one call: the segments (their start times
    ``starts``, modes ``modes``, steps ``first[k]:first[k + 1]`` of the run's ``ends`` ...
    ``Qs``, as :func:`cvtlab.solvers.compiled_hybrid.run` returns them) each take the grid
    points from their start to the next one's (``searchsorted(starts, t, "right") - 1``,
    as :func:`cvtlab.solvers.simulate_result.dense_states` finds them), with the same
    per-segment warm start of the creep closure; ``flags`` (3 x m) gets the belt locked,
    the vehicle held and the tyre spinning of each point's mode; ``full`` as
    :func:`grid_segment`'s."""
    n_seg, m = starts.size, grid.size
    k = start = 0
    while start < m:
        while k + 1 < n_seg and starts[k + 1] <= grid[start]:
            k += 1  # the last segment starting at or before the point
        stop = start + 1
        while stop < m and (k + 1 >= n_seg or starts[k + 1] > grid[stop]):
            stop += 1
        lo, hi = first[k], first[k + 1]
        mode = modes[k]
        grid_segment(grid, start, stop, ends[lo:hi], t_olds[lo:hi], hs[lo:hi], y_olds[lo:hi],
                     Qs[lo:hi], mode, data, states, aux, tensions, y, dy, a, full)
        locked = 1.0 if mode[0] != BELT_SLIP_CODE else 0.0
        held = 1.0 if mode[2] != 0 else 0.0
        spinning = 1.0 if mode[7] != 0 else 0.0
        for q in range(start, stop):
            flags[0, q], flags[1, q], flags[2, q] = locked, held, spinning
        start = stop


#: The result's columns :func:`output_table` computes, by row (the others are the states',
#: the auxiliary values' and the tensions' own rows).
DERIVED = ("engine_speed_rpm", "secondary_speed_rpm", "wheel_speed_rpm", "vehicle_speed_kmh",
           "sheave_travel_mm", "sheave_speed_mm_s", "slip_speed_mps", "primary_clamp_n",
           "engine_power_kw", "ground_power_kw", "slip_loss_kw", "kinetic_energy_j",
           "belt_pull_n", "tire_traction_coefficient", "wheel_surface_speed_mps",
           "tire_slip_loss_kw")
# the constants output_table reads
(K_RPM, K_REDUCTION, K_EFFICIENCY, K_J0, K_JV, K_BELT_MASS, K_VEHICLE_MASS, K_TYRE,
 N_CONSTANTS) = range(9)


@njit(cache=True)
def output_table(aux, flags, travel, flyweight_inertia, secondary_radius, constants, out,
                 full):
    """The result's derived columns (:data:`DERIVED`, rows of ``out``) from the auxiliary
    values and mode flags on the grid: the arithmetic of
    :func:`cvtlab.solvers.simulate_output.derive_columns` in its order (the kinetic energy
    with the flyweight inertia and secondary radius interpolated as ``CvtModel.at`` does,
    the tyre's columns only with a traction-limited tyre). Not ``full``: only the rows a
    summary-only run keeps (speeds, travel, slip speed, clamp: from :func:`summary_aux`'s
    values)."""
    rpm, reduction, eta = constants[K_RPM], constants[K_REDUCTION], constants[K_EFFICIENCY]
    J0, Jv, m_b = constants[K_J0], constants[K_JV], constants[K_BELT_MASS]
    mass, tyre = constants[K_VEHICLE_MASS], constants[K_TYRE] != 0.0
    m = aux.shape[1]
    jfw = np.interp(aux[A_S], travel, flyweight_inertia) if full else np.empty(0)
    r_s = np.interp(aux[A_S], travel, secondary_radius) if full else np.empty(0)
    for p in range(m):
        we, ws, v = aux[A_WE, p], aux[A_WS, p], aux[A_V, p]
        out[0, p], out[1, p], out[2, p] = we / rpm, ws / rpm, ws / reduction / rpm
        out[3, p], out[4, p] = v * 3.6, aux[A_S, p] * 1e3
        out[6, p] = aux[A_RP, p] * aux[A_SLIP, p]
        f_av = aux[A_FAV, p]
        out[7, p] = f_av if f_av >= 0.0 or f_av != f_av else 0.0  # np.maximum(F_av, 0.0)
    if not full:
        return
    for p in range(m):
        we, ws, R, v = aux[A_WE, p], aux[A_WS, p], aux[A_R, p], aux[A_V, p]
        tau, slip = aux[A_TAU, p], aux[A_SLIP, p]
        out[5, p] = aux[A_SD, p] * 1e3
        out[8, p] = aux[A_TE, p] * we / 1e3
        out[9, p] = R * tau * ws * eta / 1e3
        out[10, p] = tau * slip * (1.0 - flags[0, p]) / 1e3
        ke = (J0 + jfw[p]) * (we * we) + (Jv + m_b * (r_s[p] * r_s[p])) * (ws * ws)
        if tyre:
            ke = ke + mass * (v * v)
        out[11, p] = 0.5 * ke
        out[12, p] = tau / aux[A_RP, p]
        if tyre:
            traction, normal, tread = aux[A_FT, p], aux[A_NT, p], aux[A_TYRE_SLIP, p]
            out[13, p] = traction / (normal if normal > 0.0 else math.nan)
            out[14, p] = v + tread
            out[15, p] = traction * tread / 1e3


@njit(cache=True)
def dense_value(ends, t_olds, hs, y_olds, Qs, t):
    """The states at one time ``t`` from a segment's steps."""
    j = step_of(ends, ends.size, t)
    y = np.empty(y_olds.shape[1])
    dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], t, y)
    return y
