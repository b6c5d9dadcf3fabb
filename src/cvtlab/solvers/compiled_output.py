"""The compiled output of a time-domain run: the result's columns on the output grid, and a
segment's states at one time (numba; the optional ``fast`` extra).

The twin of the reference's output assembly for the compiled path
(:func:`cvtlab.solvers.simulate_output.reference_columns` and
:func:`~cvtlab.solvers.simulate_output.derive_columns`), one pass over each segment's grid
points (:func:`grid_segment`) that writes each point's columns at once: the states from
the segment's dense output (Shampine's interpolant, as
:class:`~cvtlab.solvers.integrate.DenseSolution`), the auxiliary values from the compiled
right-hand side (:func:`cvtlab.solvers.compiled_rhs.evaluate`, the scalar twin of the
vectorised :func:`cvtlab.solvers.simulate_columns.segment_aux`), the belt's tight and slack
tensions from creep theory at the secondary clamp (:meth:`CvtModel.belt_state`'s
``solve_tensions``, by the same safeguarded Halley iteration, started from the exponent
extrapolated from the previous grid points':
:func:`~cvtlab.solvers.compiled_rhs.creep_solve_from`) and the columns derived from them.
Only the values the columns hold are stored (one table row per float column,
:data:`ROWS`), not the states and auxiliary vectors themselves. The grid's points are cut
into chunks, each with its own scratch and its own warm start (:func:`grid_chunk`), run in
turn (:func:`grid_chunks`) or on numba's threads (:func:`grid_chunks_threaded`) with the
same values. Besides: a segment's states at one time (for the summary's root searches).

Only :mod:`cvtlab.solvers.simulate_compiled` imports this module (it imports numba).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from cvtlab.solvers.compiled_integrate import dense_at, step_of
from cvtlab.solvers.compiled_rhs import (
    A_CAP,
    A_CAP_SIGNED,
    A_FAV,
    A_FREQ,
    A_FROAD,
    A_FS,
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
    N_AUX,
    RW_OVER_G,
    TAN_S,
    TYRE,
    creep_iterate,
    creep_result,
    creep_start,
    evaluate,
    geometry,
    leaf,
    secondary_clamp,
    throttle_at,
)
from cvtlab.solvers.simulate_state import (
    DISTANCE,
    E_DRIVELINE,
    E_ENGINE,
    E_ROAD,
    E_SHIFT,
    E_SLIP,
    E_TYRE,
)


@leaf
def tension_inputs(a, par, helix, geo):
    """What the belt's (tight, slack) tensions at the auxiliary values ``a`` are solved
    from: creep theory at the secondary clamp (:meth:`CvtModel.belt_state`,
    ``solve_tensions``): the clamp the helix gives the belt torque ``|tau_b|`` (upshift
    direction) sets the tension level, the pull ``|tau_b| / r_p`` their split, plus the
    centrifugal tension ``m' (omega_e r_p)^2``. Returns ``(tc, S, D, theta)``: the
    centrifugal tension and the creep closure's arguments
    (:func:`~cvtlab.solvers.compiled_rhs.creep_solve_from`'s); the tensions are ``tc + u
    + diff`` and ``tc + u`` of its ``(u, diff, ...)``."""
    torque = abs(a[A_TAU])
    r_p, r_s = geo[0], geo[1]
    tc = par[M_PER_LENGTH] * (a[A_WE] * r_p) ** 2
    f_s = secondary_clamp(torque * (r_s / r_p), 1, geo, par, helix)
    return tc, 2.0 * par[TAN_S] * f_s, torque / r_p, geo[3]


#: The float rows of :func:`grid_table`'s table, by the result's column names: first the
#: columns a summary-only run keeps (:data:`SUMMARY_ROWS` of them, the traction-limited
#: tyre's slip loss last), then the others of a full run (:data:`FULL_ROWS` in all without a
#: tyre), then the tyre's (:data:`FULL_TYRE_ROWS`). ``belt_locked``, ``vehicle_held`` and
#: ``tire_spinning`` are the rows of the integer table (:data:`FLAGS`).
ROWS = ("engine_speed_rpm", "secondary_speed_rpm", "wheel_speed_rpm", "vehicle_speed_mps",
        "vehicle_speed_kmh", "distance_m", "cvt_ratio", "sheave_travel_mm", "slip_speed_mps",
        "throttle", "primary_capacity_nm", "primary_clamp_n", "engine_work_j", "road_work_j",
        "slip_loss_j", "driveline_loss_j", "shift_work_j", "tire_slip_loss_j",
        "sheave_speed_mm_s", "engine_torque_nm", "belt_torque_nm", "primary_required_clamp_n",
        "secondary_clamp_n", "road_load_n", "engine_power_kw", "ground_power_kw",
        "slip_loss_kw", "kinetic_energy_j", "belt_pull_n", "belt_tight_tension_n",
        "belt_slack_tension_n", "tire_slip_speed_mps", "tire_traction_n", "tire_normal_load_n",
        "tire_traction_coefficient", "wheel_surface_speed_mps", "tire_slip_loss_kw")
SUMMARY_ROWS, FULL_ROWS, FULL_TYRE_ROWS = 18, 31, len(ROWS)
FLAGS = ("belt_locked", "vehicle_held", "tire_spinning")
# the constants grid_table reads
(K_RPM, K_REDUCTION, K_EFFICIENCY, K_J0, K_JV, K_BELT_MASS, K_VEHICLE_MASS, K_TYRE,
 N_CONSTANTS) = range(9)


@leaf
def interp_row(x, travel, values, slopes, col, j):
    """``np.interp(x, travel, values[:, col])`` at one ``x``, by numba's own arithmetic
    (numpy's ``arr_interp``: the end values outside the table and at its last point, the
    table's value on a grid point, else ``slope (x - x_j) + f_j`` with the slope of the grid
    segment, ``slopes`` being ``np.diff(values, axis=0) / np.diff(travel)``: those numpy
    computes; NaN stays NaN) and the segment found by a walk from the previous point's
    ``j`` (the one segment ``x_j <= x < x_j+1`` whatever the search): ``(value, j)``."""
    n = travel.size
    if x != x:
        return x, j
    if x < travel[0]:
        return values[0, col], j
    if x > travel[n - 1]:
        return values[n - 1, col], j
    while j > 0 and travel[j] > x:
        j -= 1
    while j + 1 < n and travel[j + 1] <= x:
        j += 1
    if j == n - 1 or travel[j] == x:
        return values[j, col], j
    slope = slopes[j, col]
    value = slope * (x - travel[j]) + values[j, col]
    if value != value:  # NaN one way: the other (numpy >= 1.17)
        value = slope * (x - travel[j + 1]) + values[j + 1, col]
        if value != value and values[j, col] == values[j + 1, col]:
            value = values[j, col]
    return value, j


@leaf
def grid_segment(grid, lo, hi, ends, t_olds, hs, y_olds, Qs, mode, data, constants, table,
                 y, dy, a, full):
    """The output grid's points ``lo:hi`` (those of one segment, in ``mode``; its steps
    ``ends`` ... ``Qs`` as :func:`cvtlab.solvers.compiled_integrate.segment` returns them)
    in one pass, each point's columns (:data:`ROWS`) into ``table``: the states from the
    dense output (Shampine's interpolant of the step holding it), the right-hand side's
    auxiliary values there, the belt's (tight, slack) tensions (the creep closure started
    from the exponent extrapolated from the previous three points', :func:`_guess`;
    each point's closure is begun at the next point and carried on between that point's
    own steps, which do not depend on it, so their latencies overlap) and the
    derived columns, the arithmetic of :func:`cvtlab.solvers.simulate_output.
    derive_columns` in its order (the kinetic energy with the flyweight inertia and
    secondary radius interpolated as ``CvtModel.at`` does: :func:`interp_row`; the tyre's
    columns only with a traction-limited tyre); a row number is the column's place in
    :data:`ROWS`. ``y``, ``dy``, ``a`` are scratch. Not ``full``: only the
    :data:`SUMMARY_ROWS`, from the auxiliary values of :func:`summary_aux`, no tensions.
    (A kernel without reference counting: the views it takes per point cost nothing.)"""
    par, travel, values, slopes, helix = data[0], data[1], data[2], data[3], data[4]
    rpm, reduction, eta = constants[K_RPM], constants[K_REDUCTION], constants[K_EFFICIENCY]
    J0, Jv, m_b = constants[K_J0], constants[K_JV], constants[K_BELT_MASS]
    mass, tyre = constants[K_VEHICLE_MASS], constants[K_TYRE] != 0.0
    unlocked = 1.0 - (1.0 if mode[0] != BELT_SLIP_CODE else 0.0)
    mu = par[MU_S]
    last = before = earlier = -1.0  # the previous three points' exponents (< 0: none)
    tc = S = D = theta = 0.0  # the previous point's tension_inputs
    started = creep_start(S, D, theta, mu, -1.0)
    j_fw = j_rs = 0  # the travel grid's segments of the previous point
    for p in range(lo, hi):
        if full and p > lo:
            # the previous point's creep closure (a chain of expm1 and divisions: each
            # point's start is the previous ones' result): its first Halley step issued
            # before this point's independent work, the others after its right-hand side,
            # the tensions after its derived columns
            started = creep_start(S, D, theta, mu, _guess(last, before, earlier))
        t = grid[p]
        j = step_of(ends, ends.size, t)
        dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], t, y)
        table[5, p], table[12, p], table[13, p] = y[DISTANCE], y[E_ENGINE], y[E_ROAD]
        table[14, p], table[15, p], table[16, p] = y[E_SLIP], y[E_DRIVELINE], y[E_SHIFT]
        if tyre:
            table[17, p] = y[E_TYRE]
        if full:
            evaluate(t, y, mode, data, dy, a, False)
        else:
            summary_aux(t, y, mode, data, a)
        we, ws, v, s = a[A_WE], a[A_WS], a[A_V], a[A_S]
        table[0, p], table[1, p], table[2, p] = we / rpm, ws / rpm, ws / reduction / rpm
        table[3, p], table[4, p], table[6, p], table[7, p] = v, v * 3.6, a[A_R], s * 1e3
        table[8, p], table[9, p], table[10, p] = a[A_RP] * a[A_SLIP], a[A_THROTTLE], a[A_CAP]
        f_av = a[A_FAV]
        table[11, p] = f_av if f_av >= 0.0 or f_av != f_av else 0.0  # np.maximum(F_av, 0)
        if not full:
            continue
        if p > lo:
            started = creep_iterate(started)  # the previous closure's further steps
        R, tau, slip = a[A_R], a[A_TAU], a[A_SLIP]
        table[18, p], table[19, p], table[20, p] = a[A_SD] * 1e3, a[A_TE], tau
        table[21, p], table[22, p], table[23, p] = a[A_FREQ], a[A_FS], a[A_FROAD]
        table[24, p] = a[A_TE] * we / 1e3
        table[25, p] = R * tau * ws * eta / 1e3
        table[26, p] = tau * slip * unlocked / 1e3
        jfw, j_fw = interp_row(s, travel, values, slopes, 7, j_fw)
        r_s, j_rs = interp_row(s, travel, values, slopes, 1, j_rs)
        ke = (J0 + jfw) * (we * we) + (Jv + m_b * (r_s * r_s)) * (ws * ws)
        if tyre:
            ke = ke + mass * (v * v)
        table[27, p] = 0.5 * ke
        table[28, p] = tau / a[A_RP]
        if tyre:
            traction, normal, tread = a[A_FT], a[A_NT], a[A_TYRE_SLIP]
            table[31, p], table[32, p], table[33, p] = tread, traction, normal
            table[34, p] = traction / (normal if normal > 0.0 else math.nan)
            table[35, p] = v + tread
            table[36, p] = traction * tread / 1e3
        if p > lo:
            earlier, before, last = before, last, _tensions(table, p - 1, tc, S, D, theta,
                                                            mu, started)
        tc, S, D, theta = tension_inputs(a, par, helix, geometry(s, par, travel, values,
                                                                 slopes))
    if full and hi > lo:
        _tensions(table, hi - 1, tc, S, D, theta, mu,
                  creep_iterate(creep_start(S, D, theta, mu, _guess(last, before, earlier))))


@leaf
def _guess(last, before, earlier):
    """The creep closure's start at a grid point: the exponent extrapolated from the
    previous three points' by the parabola through them (``3 last - 3 before + earlier``:
    on the 10 ms grid it is within the stopping rule's 1e-7 at most points, one Halley
    step where the line through two takes two at half of them), else the line through the
    previous two, else the previous one (where there are fewer points or the extrapolation
    is negative; < 0: none)."""
    if earlier >= 0.0 and before >= 0.0 and last >= 0.0:
        parabola = 3.0 * last - 3.0 * before + earlier
        if parabola >= 0.0:
            return parabola
    if before >= 0.0 and last >= 0.0 and 2.0 * last - before >= 0.0:
        return 2.0 * last - before
    return last


@leaf
def _tensions(table, p, tc, S, D, theta, mu, state):
    """The belt's tight and slack tensions of point ``p`` into ``table`` from its
    :func:`tension_inputs` and the creep closure's iterated ``state``; returns the
    converged exponent (the next points' start)."""
    u, diff, _, x = creep_result(S, D, theta, mu, state)
    slack = tc + u
    table[29, p], table[30, p] = slack + diff, slack
    return x


@leaf
def summary_aux(t, y, mode, data, a):
    """The auxiliary values a summary-only run's columns read (speeds, travel, ratio,
    radii, throttle, clamp, capacity, slip), by the right-hand side's own operations in
    its order (:func:`cvtlab.solvers.compiled_rhs.evaluate`), so the same bits, without
    its forces and derivatives."""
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
def grid_table(p0, p1, grid, starts, first, modes, ends, t_olds, hs, y_olds, Qs, data,
               constants, table, flags, y, dy, a, full):
    """:func:`grid_segment` over the grid points ``p0:p1`` of a run in one call: the
    segments (their start times ``starts``, modes ``modes``, steps ``first[k]:first[k + 1]``
    of the run's ``ends`` ... ``Qs``, as :func:`cvtlab.solvers.compiled_hybrid.run` returns
    them) each take the points from their start to the next one's (``searchsorted(starts,
    t, "right") - 1``, as :func:`cvtlab.solvers.simulate_result.dense_states` finds them),
    with the per-segment warm start of the creep closure (begun afresh at ``p0``);
    ``flags`` (3 x m integers) gets the belt locked, the vehicle held and the tyre spinning
    of each point's mode (:data:`FLAGS`); ``full`` as :func:`grid_segment`'s."""
    n_seg = starts.size
    k = 0
    start = p0
    while start < p1:
        while k + 1 < n_seg and starts[k + 1] <= grid[start]:
            k += 1  # the last segment starting at or before the point
        stop = start + 1
        while stop < p1 and (k + 1 >= n_seg or starts[k + 1] > grid[stop]):
            stop += 1
        lo, hi = first[k], first[k + 1]
        mode = modes[k]
        grid_segment(grid, start, stop, ends[lo:hi], t_olds[lo:hi], hs[lo:hi], y_olds[lo:hi],
                     Qs[lo:hi], mode, data, constants, table, y, dy, a, full)
        locked = 1 if mode[0] != BELT_SLIP_CODE else 0
        held = 1 if mode[2] != 0 else 0
        spinning = 1 if mode[7] != 0 else 0
        for q in range(start, stop):
            flags[0, q], flags[1, q], flags[2, q] = locked, held, spinning
        start = stop


#: Floats per row of a chunk's scratch (:func:`grid_chunks`): 512 bytes, so that no two
#: threads' scratch rows share a cache line (N_AUX and the states fit in it).
SCRATCH = 64


@leaf
def grid_chunk(c, chunks, grid, starts, first, modes, ends, t_olds, hs, y_olds, Qs, data,
               constants, table, flags, scratch, full):
    """:func:`grid_table` on the chunk ``chunks[c]:chunks[c + 1]`` of the grid points, with
    the scratch rows ``scratch[c]`` (chunks x 3 x :data:`SCRATCH`)."""
    n = y_olds.shape[1]
    grid_table(chunks[c], chunks[c + 1], grid, starts, first, modes, ends, t_olds, hs, y_olds,
               Qs, data, constants, table, flags, scratch[c, 0, :n], scratch[c, 1, :n],
               scratch[c, 2, :N_AUX], full)


@leaf
def grid_chunks(chunks, grid, starts, first, modes, ends, t_olds, hs, y_olds, Qs, data,
                constants, table, flags, scratch, full):
    """Every chunk of the grid points in turn (:func:`grid_chunk`): the very values of
    :func:`grid_chunks_threaded`, which runs them at once."""
    for c in range(chunks.size - 1):
        grid_chunk(c, chunks, grid, starts, first, modes, ends, t_olds, hs, y_olds, Qs, data,
                   constants, table, flags, scratch, full)


@njit(cache=True, parallel=True)
def grid_chunks_threaded(chunks, grid, starts, first, modes, ends, t_olds, hs, y_olds, Qs,
                         data, constants, table, flags, scratch, full):
    """:func:`grid_chunks` with the chunks on numba's threads (``prange``): a chunk reads
    nothing another writes (it has its own scratch rows and its own columns of the tables;
    its creep closure starts afresh), so the values are the same whatever the threads."""
    for c in prange(chunks.size - 1):
        grid_chunk(c, chunks, grid, starts, first, modes, ends, t_olds, hs, y_olds, Qs, data,
                   constants, table, flags, scratch, full)


@njit(cache=True)
def dense_value(ends, t_olds, hs, y_olds, Qs, t):
    """The states at one time ``t`` from a segment's steps."""
    j = step_of(ends, ends.size, t)
    y = np.empty(y_olds.shape[1])
    dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], t, y)
    return y
