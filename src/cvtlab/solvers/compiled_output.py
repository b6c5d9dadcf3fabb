"""The compiled output of a time-domain run: auxiliary values and belt tensions on the
output grid (numba; the optional ``fast`` extra).

The twin of the reference's output assembly for the compiled path
(:func:`cvtlab.solvers.simulate_output.reference_columns`): the auxiliary values from the
compiled right-hand side
(:func:`cvtlab.solvers.compiled_rhs.evaluate`, the scalar twin of the vectorised
:func:`cvtlab.solvers.simulate_columns.segment_aux`), and the belt's tight and slack
tensions from creep theory at the secondary clamp (:meth:`CvtModel.belt_state`'s
``solve_tensions``, by the same safeguarded Halley iteration), in one pass over the grid;
and a segment's states at one time (for the summary's root searches).

Only :mod:`cvtlab.solvers.simulate_compiled` imports this module (it imports numba).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cvtlab.solvers.compiled_integrate import dense_at, step_of
from cvtlab.solvers.compiled_rhs import (
    A_S,
    A_TAU,
    A_WE,
    M_PER_LENGTH,
    MU_S,
    N_AUX,
    TAN_S,
    creep_solve,
    evaluate,
    geometry,
    secondary_clamp,
)


@njit(cache=True)
def grid_columns(grid, index, states, modes, data):
    """Auxiliary values (N_AUX x m) and the belt's (tight, slack) tensions (2 x m) at the
    ``m`` times of ``grid`` with ``states`` (n_states x m) there; ``index`` the segment of
    each time, segment ``k`` in mode ``modes[k]``."""
    par, travel, values, slopes, helix = data[0], data[1], data[2], data[3], data[4]
    m, n = grid.size, states.shape[0]
    aux, tensions = np.empty((N_AUX, m)), np.empty((2, m))
    y, dy, a = np.empty(n), np.empty(n), np.empty(N_AUX)
    for p in range(m):
        y[:] = states[:, p]
        evaluate(grid[p], y, modes[index[p]], data, dy, a)
        aux[:, p] = a
        # belt_state(|tau_b|, omega_e, s): the secondary clamp sets the tension level
        torque = abs(a[A_TAU])
        omega = a[A_WE]
        geo = geometry(a[A_S], par, travel, values, slopes)
        r_p, r_s = geo[0], geo[1]
        tc = par[M_PER_LENGTH] * (omega * r_p) ** 2
        f_s = secondary_clamp(torque * (r_s / r_p), 1, geo, par, helix)
        u, diff, _ = creep_solve(2.0 * par[TAN_S] * f_s, torque / r_p, geo[3], par[MU_S])
        tensions[1, p] = tc + u
        tensions[0, p] = tensions[1, p] + diff
    return aux, tensions


@njit(cache=True)
def dense_value(ends, t_olds, hs, y_olds, Qs, t):
    """The states at one time ``t`` from a segment's steps."""
    j = step_of(ends, ends.size, t)
    y = np.empty(y_olds.shape[1])
    dense_at(t_olds[j], hs[j], y_olds[j], Qs[j], t, y)
    return y
