"""The compiled right-hand side of the time-domain model (numba; the optional ``fast`` extra).

A term-by-term twin of :meth:`cvtlab.solvers.simulate_model.SimulationModel.evaluate` and
of the scalar pieces it calls (:class:`~cvtlab.solvers.simulate_pieces.FastPieces`: travel
grid tables, the helix law, the belt closures, the engine table, the road load;
:class:`~cvtlab.solvers.simulate_tyre.ScalarTyre`): the same operations in the same order,
so the two agree to rounding (``tests/test_compiled.py``) and the integrator, which takes
the same steps on both, gives the same trajectory. Everything is numbers in arrays, packed
by :func:`cvtlab.solvers.simulate_compiled.pack`; the layout is the constants below.

Only :mod:`cvtlab.solvers.simulate_compiled` imports this module (it imports numba), when
the compiled path is first used; the functions are compiled on first call and cached on
disk (``cache=True``), so a later process loads them instead of compiling.

Not covered (the reference path runs those, :func:`cvtlab.solvers.simulate_compiled.
unsupported`): the ``lag`` shift model (a root search per call) and an engine replaced by a
Python callable.
"""

from __future__ import annotations

import math

from numba import njit

from cvtlab.solvers.simulate_state import SHEAVE_AT_REST

#: The decorator of the kernels that allocate no array (the right-hand side and all its
#: pieces, the event functions, the interpolant): compiled without numba's reference
#: counting (``_nrt=False``). With it, every array argument or view of a branchy function
#: costs atomic increments and decrements on each call (~50 ns per call here, most of an
#: evaluation); the arithmetic is the same either way.
leaf = njit(cache=True, _nrt=False)

# ---- the parameter vector ``par`` (pack() fills it) -----------------------------------------
(LOW, HIGH, LAST, LAST_WIDTH, SCALE, TAN_P, TAN_S, MU_P, MU_S, M_PER_LENGTH, R_H, SHARE,
 KAPPA, PHI0, K_S, F0_S, RHO, SHEAVE_FRICTION, CREEP, HELIX_SINGLE, DEN_UP, DEN_DOWN, DEN_ZERO,
 TQ_TOP, TQ_SCALE, TQ_LAST, TRACK, AERO, RW_OVER_G, LOAD_FACTOR, J0, JV, J_ROT, VEHICLE_MASS,
 LOSS_SHARE, BELT_MASS, K_CAP, BELT_SLIP, HYSTERESIS, IDLE_SPEED, IDLE_CONTROL, MOTOR,
 HAS_MOTOR, DAMPING, SHEAVE_MASS, TYRE, TYRE_PEAK, TYRE_SLIDE, TYRE_TRANSFER, TYRE_MASS,
 TYRE_DEN_UP, TYRE_DEN_DOWN, N_STATES, ROLLING_SMOOTHING, IDLE_BAND, IDLE_THROTTLE,
 GOVERNOR_LAG, GOVERNED_SPEED, GOVERNOR_BAND, GOVERNOR_EXPONENT, N_PAR) = range(61)
# mode vector: belt (SLIP, LOCK, LIMIT codes), sign, held, sheave, direction, case, engaged,
# tyre
BELT_SLIP_CODE, BELT_LOCK_CODE, BELT_LIMIT_CODE = 0, 1, 2
SHEAVE_FREE, SHEAVE_LOW, SHEAVE_HIGH, SHEAVE_STUCK, SHEAVE_FIXED = 0, 1, 2, 3, 4
# step table columns: kind (0 constant, 1 table, 2 held speed), constant throttle, kp, ki,
# held speed, start time, first row of its throttle table, rows
(STEP_KIND, STEP_THROTTLE, STEP_KP, STEP_KI, STEP_SPEED, STEP_START, STEP_ROW,
 STEP_ROWS) = range(8)
# the auxiliary vector, in the order of :data:`cvtlab.solvers.simulate_state.Aux`
(A_WE, A_WS, A_S, A_R, A_V, A_RP, A_RS, A_THROTTLE, A_TE, A_TL, A_TL0, A_FROAD, A_FAV, A_CAP,
 A_CAP_SIGNED, A_TAU, A_SLIP, A_SD, A_A, A_FREQ, A_FS, A_UP, A_DOWN, A_DEMAND, A_DSLIP, A_FT,
 A_NT, A_MARGIN, A_TYRE_SLIP, N_AUX) = range(30)


# ---- FastPieces ----------------------------------------------------------------------------
@leaf
def geometry(s, par, travel, values, slopes):
    """``FastPieces.at``: (r_p, r_s, theta_p, theta_s, x_s, C, F_spring, J_fw, r_p', r_s',
    J_fw') by linear interpolation on the travel grid."""
    if s <= par[LOW]:
        k, u = 0, 0.0
    elif s >= par[HIGH]:
        k, u = int(par[LAST]), par[LAST_WIDTH]
    else:
        k = int((s - par[LOW]) * par[SCALE])
        if k > int(par[LAST]):
            k = int(par[LAST])
        if s < travel[k]:
            k -= 1
        elif s > travel[k + 1]:
            k += 1
        u = s - travel[k]
    v = values[k]
    d = slopes[k]
    return (d[0] * u + v[0], d[1] * u + v[1], d[2] * u + v[2], d[3] * u + v[3],
            d[4] * u + v[4], d[5] * u + v[5], d[6] * u + v[6], d[7] * u + v[7],
            d[0], d[1], d[7])


@leaf
def _piece(x, helix):
    """``max(bisect_right(x0, x) - 1, 0)`` on the helix pieces' starts."""
    x0 = helix[0]
    k = 0
    while k + 1 < x0.size and x0[k + 1] <= x:
        k += 1
    return k


@leaf
def _cot_integral(k, dx, helix):
    """``int cot(theta_h)`` over ``dx`` from the start of piece ``k`` (angle linear in x)."""
    slope = helix[2, k]
    if slope == 0.0:
        return dx * helix[3, k]
    a0 = helix[1, k]
    half = 0.5 * slope * dx
    return math.log1p(2.0 * math.cos(a0 + half) * math.sin(half) / math.sin(a0)) / slope


@leaf
def _twist_length(x, par, helix):
    """``r_h * twist(x)``, m (``_ScalarHelix.twist_length``)."""
    if par[HELIX_SINGLE] != 0.0:
        return x * helix[3, 0]
    k = _piece(x, helix)
    inside = _cot_integral(k, max(x - helix[0, k], 0.0), helix) + min(x, 0.0) * helix[3, 0]
    return helix[4, k] + inside


@leaf
def _den_at(x, direction, par, helix):
    """``r_h tan(theta_h(x) - direction rho)``: the helix's lever against the clamp."""
    if par[HELIX_SINGLE] != 0.0:
        if direction == 1:
            return par[DEN_UP]
        if direction == -1:
            return par[DEN_DOWN]
        return par[DEN_ZERO]
    k = _piece(x, helix)
    angle = helix[1, k] + helix[2, k] * max(x - helix[0, k], 0.0)
    return par[R_H] * math.tan(angle - direction * par[RHO])


@leaf
def _torsion(x, par, helix):
    """The torsion spring's share of the cam force at travel ``x``: it and the helix's
    levers (:func:`_den_at`) depend on ``x`` alone, so :func:`evaluate` computes them once
    and hands them to the clamps (:func:`_clamp`, :func:`_required`) it needs."""
    return par[KAPPA] * (par[PHI0] + _twist_length(x, par, helix) / par[R_H])


@leaf
def _clamp(secondary_torque, torsion, den, x, par):
    """:func:`secondary_clamp` with its torsion term and lever at ``x`` given."""
    cam = par[SHARE] * (secondary_torque if secondary_torque > 0.0 else 0.0) + torsion
    if cam < 0.0:
        cam = 0.0
    return cam / den + par[F0_S] + par[K_S] * x


@leaf
def secondary_clamp(secondary_torque, direction, geo, par, helix):
    """Helix + torsion + axial spring clamp at the secondary, N."""
    x = geo[4]
    return _clamp(secondary_torque, _torsion(x, par, helix), _den_at(x, direction, par, helix),
                  x, par)


@leaf
def _creep_halley_step(q, Th, x):
    """One safeguarded Halley step of the creep closure's exponent equation ``q (e^x - 1) =
    Th - x`` from ``x``: ``(x_new, expm1(x), step, unclamped x_new)``, the new exponent
    clamped to ``[0, Th]``."""
    em = math.expm1(x)
    f = q * em - (Th - x)
    d1 = q * em + (q + 1.0)
    step = f / max(d1 - 0.5 * f * (d1 - 1.0) / d1, 0.5 * d1)
    moved = x - step
    return min(max(moved, 0.0), Th), em, step, moved


@leaf
def creep_solve(S, D, theta, mu_eff):
    """Creep closure at one sheave (``simulate_pieces._creep_solve``): (T2 - Tc, T1 - T2,
    alpha), the safeguarded Halley iteration of :func:`cvtlab.physics.belt.solve_tensions`."""
    Th = mu_eff * theta
    slips = mu_eff * S < D
    if slips:
        x, q = Th, 1.0  # gross slip: the whole arc is active
    elif D == 0.0:
        x, q = 0.0, 1.0  # no pull: no active arc
    else:
        # the active arc's exponent: the Halley iteration of the reference (which runs it,
        # and then discards its result, in the two cases above as well)
        q = min((mu_eff * S - D) / D, 1e300)
        p = 1.0 + q
        x = 2.0 * Th / (p * (1.0 + math.sqrt(1.0 + 2.0 * Th * (q / p) / p)))
        if q > 0.0:
            x = min(x, math.log1p(Th / q))
        for _ in range(6):
            x, _, step, _ = _creep_halley_step(q, Th, x)
            if abs(step) <= 1e-7 * x:
                break
    diff = mu_eff * S if slips else D
    alpha = theta if slips else x / mu_eff
    if q >= 1.0 and not slips:
        u = (S - diff / mu_eff) / (theta - alpha)
    else:
        u = diff / math.expm1(x)
    return u, diff, alpha


@leaf
def creep_solve_from(S, D, theta, mu_eff, guess):
    """:func:`creep_solve` with the Halley iteration started from ``guess`` (the active
    arc's exponent at a nearby point, e.g. the previous output grid point's; < 0: none),
    for the output tensions (not the right-hand side): ``(u, diff, alpha, x)``, ``x`` the
    converged exponent to pass on (-1 where there is no iteration: gross slip, no pull).

    The same iteration and stopping rule from a better start: it converges cubically, so
    the result agrees with :func:`creep_solve`'s to rounding, in one or two steps instead
    of three (and no start-up sqrt and log1p). The last step's ``expm1`` is carried over to
    the converged exponent (``expm1(x - h) = expm1(x) + (expm1(x) + 1) expm1(-h)``, the
    latter by its series: ``|h| <= 1e-7 x``) instead of evaluated again. Where the warm
    iteration does not converge in 4 steps, :func:`creep_solve` itself is run.

    It is :func:`creep_start` (the first step), :func:`creep_iterate` (the others) and
    :func:`creep_result` (the tension): a caller with other work may do some of it between
    them, while a step's ``expm1`` and divisions are under way."""
    return creep_result(S, D, theta, mu_eff,
                        creep_iterate(creep_start(S, D, theta, mu_eff, guess)))


@leaf
def creep_start(S, D, theta, mu_eff, guess):
    """The first Halley step of :func:`creep_solve_from`: its state ``(warm, converged, q,
    Th, x, em, step, moved)`` (``warm`` False: gross slip, no pull or no guess, nothing
    iterated; ``converged``: the step met the stopping rule)."""
    Th = mu_eff * theta
    if mu_eff * S < D or D == 0.0 or not guess >= 0.0:
        return False, False, 0.0, Th, 0.0, 0.0, 0.0, 0.0
    q = min((mu_eff * S - D) / D, 1e300)
    x, em, step, moved = _creep_halley_step(q, Th, guess if guess < Th else Th)
    return True, abs(step) <= 1e-7 * x, q, Th, x, em, step, moved


@leaf
def creep_iterate(state):
    """:func:`creep_solve_from`'s further steps from :func:`creep_start`'s ``state``, to
    the stopping rule or four steps in all; the state after them."""
    warm, converged, q, Th, x, em, step, moved = state
    if not warm or converged:
        return state
    for _ in range(3):
        x, em, step, moved = _creep_halley_step(q, Th, x)
        if abs(step) <= 1e-7 * x:
            return True, True, q, Th, x, em, step, moved
    return True, False, q, Th, x, em, step, moved


@leaf
def creep_result(S, D, theta, mu_eff, state):
    """:func:`creep_solve_from`'s ``(u, diff, alpha, x)`` from the iteration's final
    ``state`` (:func:`creep_iterate`'s): from its exponent where it converged, else
    :func:`creep_solve`'s."""
    warm, converged, q, _, x, em, step, moved = state
    if not warm or not converged:
        u, diff, alpha = creep_solve(S, D, theta, mu_eff)
        if mu_eff * S < D or D == 0.0:
            return u, diff, alpha, -1.0
        return u, diff, alpha, alpha * mu_eff
    alpha = x / mu_eff
    if q >= 1.0:
        u = (S - D / mu_eff) / (theta - alpha)
    else:
        if x == moved:
            h = -step
            em = em + (em + 1.0) * (h * (1.0 + h * (0.5 + h * (1.0 / 6.0))))
        else:
            em = math.expm1(x)
        u = D / em
    return u, D, alpha, x


@leaf
def _required(torque, omega, direction, torsion, den, geo, par):
    """:func:`required` with the torsion term and the lever in ``direction`` given (see
    :func:`_torsion`), and the secondary clamp it took: ``(F_req, F_s)``."""
    r_p, r_s, th_p, th_s = geo[0], geo[1], geo[2], geo[3]
    tau = torque if torque > 0.0 else 0.0
    f_s = _clamp(tau * (r_s / r_p), torsion, den, geo[4], par)
    friction = direction * par[SHEAVE_FRICTION]
    if par[CREEP] == 0.0:
        return f_s * par[TAN_S] / th_s * th_p / par[TAN_P] + friction, f_s
    tc = par[M_PER_LENGTH] * (omega * r_p) ** 2
    u, diff, alpha = creep_solve(2.0 * par[TAN_S] * f_s, tau / r_p, th_s, par[MU_S])
    t2 = tc + u
    t1 = t2 + diff
    return ((t1 - tc) * (th_p - min(alpha, th_p)) + (t1 - t2) / par[MU_P]) / (
        2.0 * par[TAN_P]) + friction, f_s


@leaf
def required(torque, omega, direction, geo, par, helix):
    """``FastPieces.required``: the clamp the belt needs from the primary plus the sheave's
    sliding friction against ``direction``, N."""
    x = geo[4]
    return _required(torque, omega, direction, _torsion(x, par, helix),
                     _den_at(x, direction, par, helix), geo, par)[0]


@leaf
def _required_linear(direction, torsion, den, geo, par):
    """``(exact, A, B)`` with ``F_req = A + B max(tau, 0)`` (uniform closure, torsion >= 0;
    the torsion term and the lever in ``direction`` given, see :func:`_torsion`)."""
    if par[CREEP] != 0.0:
        return False, 0.0, 0.0
    x = geo[4]
    if torsion < 0.0:
        return False, 0.0, 0.0
    gain = par[TAN_S] / geo[3] * geo[2] / par[TAN_P]
    return (True, gain * (torsion / den + par[F0_S] + par[K_S] * x)
            + direction * par[SHEAVE_FRICTION], gain * par[SHARE] * (geo[1] / geo[0]) / den)


@leaf
def engine_torque(omega, throttle, par, engine, governor_speed):
    """The idle governor, a constant motor, or the full-throttle table x throttle, N m
    (with a lagging governor the open-throttle table x the share it leaves at the speed
    it senses, ``governor_speed``)."""
    if par[HAS_MOTOR] != 0.0:
        return par[MOTOR]
    if par[IDLE_CONTROL] != 0.0:
        idle = par[IDLE_THROTTLE] * (par[IDLE_SPEED] - omega) / (
            par[IDLE_BAND] * par[IDLE_SPEED])
        if idle > throttle:
            throttle = par[IDLE_THROTTLE] if idle > par[IDLE_THROTTLE] else idle
    if par[GOVERNOR_LAG] > 0.0:
        depth = 1.0 - (par[GOVERNED_SPEED] - governor_speed) / par[GOVERNOR_BAND]
        depth = 0.0 if depth < 0.0 else (1.0 if depth > 1.0 else depth)
        exponent = par[GOVERNOR_EXPONENT]
        # pow(1, e) = 1 and pow(+-0, e > 0) = +-0 exactly (1 - power is the same): the
        # governor fully closed or not acting costs no pow; the default exponent 2 is the
        # square (SimulationModel.governor_share's arithmetic)
        if depth == 1.0:
            power = 1.0
        elif depth == 0.0 and exponent > 0.0:
            power = 0.0
        elif exponent == 2.0:
            power = depth * depth
        else:
            power = depth ** exponent
        throttle = throttle * (1.0 - power)
    if omega > par[TQ_TOP]:
        return 0.0
    if omega <= 0.0:
        return throttle * engine[1, 0]
    last = int(par[TQ_LAST])
    k = int(omega * par[TQ_SCALE])
    if k > last:
        k = last
    if omega < engine[0, k]:
        k -= 1
    elif omega > engine[0, k + 1]:
        k += 1
    return throttle * (engine[2, k] * (omega - engine[0, k]) + engine[1, k])


@leaf
def road_load(v, case, par, cases):
    """Road load, N (rolling resistance smoothed at rest, track drag, aero, grade)."""
    if v < 0.0:
        v = 0.0
    z = v / par[ROLLING_SMOOTHING]
    if z != 0.0:  # tanh(+-0) = +-0 exactly: at rest no tanh
        z = math.tanh(z)
    return cases[case, 0] * z + par[TRACK] * v + par[AERO] * v * v + cases[case, 1]


@leaf
def throttle_at(t, v, integral, case, steps, table):
    """Throttle command and the cruise controller integral's rate (``throttle_at``)."""
    kind = steps[case, STEP_KIND]
    if kind == 2.0:
        kp, ki, speed = steps[case, STEP_KP], steps[case, STEP_KI], steps[case, STEP_SPEED]
        error = speed - v
        raw = kp * error + ki * integral
        u = 0.0 if raw < 0.0 else (1.0 if raw > 1.0 else raw)
        return u, error + (u - raw) / ki
    if kind == 0.0:
        return steps[case, STEP_THROTTLE], 0.0
    first, rows = int(steps[case, STEP_ROW]), int(steps[case, STEP_ROWS])
    last = first + rows - 1
    local = t - steps[case, STEP_START]
    if local <= table[0, first]:
        return table[1, first], 0.0
    if local >= table[0, last]:
        return table[1, last], 0.0
    j = first
    while j + 1 <= last and table[0, j + 1] <= local:
        j += 1
    f = (local - table[0, j]) / (table[0, j + 1] - table[0, j])
    return table[1, j] + f * (table[1, j + 1] - table[1, j]), 0.0


# ---- the sheave's rate (overdamped) -------------------------------------------------------
@leaf
def _rate_nonlinear(F_av, tau0, g, we, direction, torsion, den, geo, par):
    """``c x = F_av - F_req(tau0 + g x)`` by a Newton step then two secant steps."""
    c = par[DAMPING]
    f0 = _required(tau0, we, direction, torsion, den, geo, par)[0]
    if g == 0.0:
        return (F_av - f0) / c
    delta = 1e-6 * max(abs(tau0), 1.0)
    slope = (_required(tau0 + delta, we, direction, torsion, den, geo, par)[0] - f0) / delta
    x0, h0 = 0.0, f0 - F_av
    x1 = -h0 / (c + g * slope)
    for _ in range(2):
        h1 = c * x1 + _required(tau0 + g * x1, we, direction, torsion, den, geo, par)[0] - F_av
        if h1 == h0 or x1 == x0:
            break
        x0, x1, h0 = x1, x1 - h1 * (x1 - x0) / (h1 - h0), h1
    return x1


@leaf
def rate_overdamped(F_av, tau0, g, we, torsion, den_up, den_down, geo, par):
    """Sheave speed of ``c s' = F_av - F_req(tau0 + g s', sign(s'))`` (the dead band between
    the upshift and backshift clamps with helix or sheave friction), and the belt torque
    (the torsion term and the levers up and down given, see :func:`_torsion`)."""
    c = par[DAMPING]
    hysteresis = par[HYSTERESIS] != 0.0
    for direction in (1, -1):
        den = den_up if direction == 1 else den_down
        exact, A, B = _required_linear(direction, torsion, den, geo, par)
        if exact:
            sd = (F_av - A - B * tau0) / (c + B * g)
            if tau0 + g * sd < 0.0:  # on the torque < 0 piece F_req = A
                sd = (F_av - A) / c
        else:
            sd = _rate_nonlinear(F_av, tau0, g, we, direction, torsion, den, geo, par)
        if direction * sd > 0.0 or not hysteresis:
            return sd, tau0 + g * sd
    return 0.0, tau0


# ---- the right-hand side ------------------------------------------------------------------
@leaf
def evaluate(t, y, mode, data, dy, aux, events=True):
    """``SimulationModel.evaluate``: the derivatives into ``dy`` and the auxiliary values
    (:data:`Aux` order) into ``aux`` at ``(t, y)`` in ``mode``. ``data`` is the tuple of
    :func:`~cvtlab.solvers.simulate_compiled.pack`. Not ``events``: the values only the
    mode logic reads are left NaN (the net force off a stop, the limited belt's demanded
    torque and slip rate, each a clamp solve more; no derivative reads them), for the calls
    that read the derivatives (an integrator's stages, its Jacobian) or the columns."""
    par, travel, values, slopes, helix, engine, cases, steps, table = data
    tyre_model = par[TYRE] != 0.0
    we, ws, s, sd, integral = y[0], y[1], y[2], y[3], y[10]
    v = y[11] if tyre_model else 0.0
    lagging = par[GOVERNOR_LAG] > 0.0
    w_g = y[int(par[N_STATES]) - 1] if lagging else 0.0  # the governor's state is last
    belt, sign, held, sheave = mode[0], mode[1], mode[2] != 0, mode[3]
    direction, case, engaged, tyre = mode[4], mode[5], mode[6] != 0, mode[7]
    geo = geometry(s, par, travel, values, slopes)
    r_p, r_s, jfw, drp, drs, djfw = geo[0], geo[1], geo[7], geo[8], geo[9], geo[10]
    R = r_s / r_p
    dR = (drs * r_p - r_s * drp) / (r_p * r_p)
    # the clamps' parts that depend on the travel alone, once (every call needs them)
    x_s = geo[4]
    torsion = _torsion(x_s, par, helix)
    den_up, den_down = _den_at(x_s, 1, par, helix), _den_at(x_s, -1, par, helix)
    rw_over_G = par[RW_OVER_G]
    u = ws * rw_over_G  # the driven wheels' rolling (tread) speed
    F_t = N_t = 0.0
    if tyre != 0:
        # spinning: the vehicle (speed v, a state) is pushed by the sliding traction
        F_road = road_load(v, case, par, cases)
        base, upright = cases[case, 2], cases[case, 3]
        denominator = par[TYRE_DEN_UP] if tyre == 1 else par[TYRE_DEN_DOWN]
        load = (base - par[TYRE_TRANSFER] * F_road) / denominator if denominator > 0.0 \
            else upright
        load = 0.0 if load < 0.0 else (upright if load > upright else load)
        F_t, N_t = tyre * par[TYRE_SLIDE] * load, load
        T_L = (F_t + par[LOSS_SHARE] * F_road) * rw_over_G
        Jv = par[J_ROT]
    else:
        v = u
        F_road = road_load(v, case, par, cases)
        T_L = F_road * par[LOAD_FACTOR]
        Jv = par[JV]
    locked = belt != BELT_SLIP_CODE
    if locked:
        we = R * ws
    throttle, d_integral = throttle_at(t, v, integral, case, steps, table)
    T_e = engine_torque(we, throttle, par, engine, w_g)
    F_av = geo[5] * we * we - geo[6]
    if not engaged and F_av > 0.0:
        F_av = 0.0  # open in its dead zone: the sheave has not reached the belt
    cap_signed = par[K_CAP] * r_p * F_av if par[BELT_SLIP] != 0.0 else math.inf
    cap = cap_signed if cap_signed > 0.0 else 0.0
    J_e = par[J0] + jfw
    m_b = par[BELT_MASS]
    c = par[DAMPING]
    mass = par[SHEAVE_MASS]
    sdd = 0.0
    force_up = force_down = math.nan
    frozen = sheave != SHEAVE_FREE or not engaged  # on a stop, stuck, fixed or open: s' = 0
    known = True  # s' a state (moving-sheave mass), else computed below
    if frozen:
        sd = 0.0
    elif mass == 0.0:
        known = False
    a = 0.0
    tau_demand = dslip = math.nan
    if not locked:
        tau_b = sign * cap
        if not known:
            sd = rate_overdamped(F_av, tau_b, 0.0, we, torsion, den_up, den_down, geo,
                                 par)[0]
        dwe = (T_e - tau_b - djfw * sd * we) / J_e
        if not held:
            a = (R * tau_b - T_L - m_b * r_s * drs * sd * ws) / (Jv + m_b * r_s * r_s)
        p_slip = tau_b * (we - R * ws)
        dslip = dwe - R * a - dR * sd * ws
    else:
        K = ws * (J_e * dR + djfw * R + m_b * r_p * drs)
        Pm = J_e * R + m_b * r_p * r_s + Jv / R
        Q = m_b * r_p * r_s + Jv / R
        W = m_b * r_p * drs * ws
        rhs0 = T_e - T_L / R
        if held:
            sd = 0.0
            tau_b = T_e
            dwe = 0.0
        else:
            tau0 = Q * rhs0 / Pm + T_L / R  # belt torque at s' = 0
            g = W - Q * K / Pm  # d tau_b / d s' through the engine's inertia
            if not known:
                sd = rate_overdamped(F_av, tau0, g, we, torsion, den_up, den_down, geo,
                                     par)[0]
            if belt == BELT_LIMIT_CODE:
                # zero slip with the belt at its capacity: the ratio moves as fast as the
                # capacity lets it; the demanded rate (and torque) decide when to relock
                if events:
                    tau_demand = tau0 + g * sd
                sd = (sign * cap - tau0) / g
                if events:
                    alt = rate_overdamped(F_av, sign * cap, 0.0, we, torsion, den_up,
                                          den_down, geo, par)[0]
                    dslip = ((T_e - sign * cap - djfw * alt * we) / J_e
                             - R * (R * sign * cap - T_L - m_b * r_s * drs * alt * ws)
                             / (Jv + m_b * r_s * r_s) - dR * alt * ws)
            a = (rhs0 - K * sd) / Pm
            tau_b = Q * a + W * sd + T_L / R
            dwe = R * a + dR * sd * ws
        p_slip = 0.0
    d_req = (direction if mass > 0.0 or abs(sd) <= SHEAVE_AT_REST
             else (1 if sd > 0.0 else -1))
    den_req = den_up if d_req == 1 else (den_down if d_req == -1 else
                                         _den_at(x_s, d_req, par, helix))
    F_req, F_s = _required(tau_b, we, d_req, torsion, den_req, geo, par)
    if mass > 0.0 and not frozen:
        sdd = (F_av - F_req - c * sd) / mass
    if events and (sheave == SHEAVE_LOW or sheave == SHEAVE_STUCK):
        force_up = F_av - (F_req if d_req == 1 else
                           _required(tau_b, we, 1, torsion, den_up, geo, par)[0])
    if events and (sheave == SHEAVE_HIGH or sheave == SHEAVE_STUCK):
        force_down = F_av - (F_req if d_req == -1 else
                             _required(tau_b, we, -1, torsion, den_down, geo, par)[0])
    if not tau_b > 0.0:
        # the clamp _required took is at max(tau_b, 0) (r_s / r_p), the same bits as
        # R tau_b where tau_b > 0; elsewhere the helix's secondary torque is R tau_b's
        F_s = _clamp(R * tau_b, torsion, den_req, x_s, par)
    p_road = F_road * v
    margin = math.nan
    dy[0], dy[1], dy[2], dy[3], dy[4] = dwe, a, sd, sdd, v
    dy[5], dy[6], dy[7], dy[9], dy[10] = T_e * we, p_road, p_slip, \
        0.5 * djfw * sd * we * we, d_integral
    if not tyre_model:
        dy[8] = T_L * ws - p_road
    else:
        if tyre != 0:
            dv = (F_t - F_road) / par[VEHICLE_MASS]
            p_tyre = F_t * (u - v)  # the tread sliding over the ground
            dy[8] = par[LOSS_SHARE] * F_road * u
        else:
            dv = a * rw_over_G
            p_tyre = 0.0
            dy[8] = T_L * ws - p_road
            # gripping: the force the tyres pass, against the peak at this load transfer
            F_t = par[VEHICLE_MASS] * dv + F_road
            base, upright = cases[case, 2], cases[case, 3]
            load = base + par[TYRE_TRANSFER] * par[TYRE_MASS] * dv
            N_t = 0.0 if load < 0.0 else (upright if load > upright else load)
            margin = par[TYRE_PEAK] * N_t - abs(F_t)
        dy[11], dy[12] = dv, p_tyre
    if lagging:
        dy[int(par[N_STATES]) - 1] = (we - w_g) / par[GOVERNOR_LAG]
    aux[A_WE], aux[A_WS], aux[A_S], aux[A_R], aux[A_V] = we, ws, s, R, v
    aux[A_RP], aux[A_RS], aux[A_THROTTLE], aux[A_TE], aux[A_TL] = r_p, r_s, throttle, T_e, T_L
    aux[A_TL0] = road_load(0.0, case, par, cases) * par[LOAD_FACTOR]
    aux[A_FROAD], aux[A_FAV], aux[A_CAP], aux[A_CAP_SIGNED] = F_road, F_av, cap, cap_signed
    aux[A_TAU], aux[A_SLIP], aux[A_SD], aux[A_A] = tau_b, we - R * ws, sd, a
    aux[A_FREQ], aux[A_FS], aux[A_UP], aux[A_DOWN] = F_req, F_s, force_up, force_down
    aux[A_DEMAND], aux[A_DSLIP], aux[A_FT], aux[A_NT] = tau_demand, dslip, F_t, N_t
    aux[A_MARGIN], aux[A_TYRE_SLIP] = margin, u - v
