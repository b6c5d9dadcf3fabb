"""The auxiliary values of the time-domain model on many output points at once.

:meth:`SimulationModel.evaluate` works on one point (plain floats, for the integrator);
the output grid of a run has thousands. :func:`segment_aux` computes the same quantities
for all the points of one segment (one hybrid mode) with numpy, from the CvtModel's
vectorised methods: the same equations, term by term (``tests/test_simulate.py`` holds the
two to 1e-9 on every example and shift model). The ``lag`` model's sheave rate needs a
root search per point; there the scalar path is used.
"""

from __future__ import annotations

import numpy as np

from cvtlab.solvers.simulate_model import IDLE_BAND, IDLE_THROTTLE
from cvtlab.solvers.simulate_state import (
    CONTROL,
    FREE,
    LIMIT,
    SHEAVE_AT_REST,
    SHEAVE_SPEED,
    SLIP,
    TRAVEL,
    VEHICLE_SPEED,
    W_E,
    W_S,
)

NAMES = ("we", "ws", "s", "sd", "R", "v", "r_p", "slip", "cap", "tau_b", "T_e", "throttle",
         "F_av", "F_req", "F_s", "F_road", "T_L", "F_t", "N_t", "tyre_slip")


def _slopes(model, tables, s):
    """Slopes of tables over travel on the grid segment holding each ``s``."""
    t = model.travel
    k = np.clip(np.searchsorted(t, s, side="right") - 1, 0, t.size - 2)
    width = t[k + 1] - t[k]
    return [(table[k + 1] - table[k]) / width for table in tables]


def _throttle(sim, t, v, integral, case):
    step = sim.steps[case]
    if step.hold_speed is not None:
        (kp, ki), speed = step.cruise_gains, step.hold_speed
        return np.clip(kp * (speed - v) + ki * integral, 0.0, 1.0)
    table = step.throttle
    if not isinstance(table, tuple):
        return np.full(t.shape, float(table))
    local = t - sim.schedule[case]
    return np.interp(local, [p[0] for p in table], [p[1] for p in table])


def _engine_torque(sim, we, throttle, governor_speed=None):
    motor = sim.engine_override
    if motor is not None:
        if callable(motor):
            return np.array([float(motor(w)) for w in we])
        return np.full(we.shape, float(motor))
    if sim.idle_control:
        idle = IDLE_THROTTLE * (sim.idle_speed - we) / (IDLE_BAND * sim.idle_speed)
        throttle = np.where(idle > throttle, np.minimum(idle, IDLE_THROTTLE), throttle)
    if governor_speed is not None:  # a lagging governor: its cut at the speed it senses
        engine = sim.built.engine
        return engine.open_torque(we, throttle * engine.governor_share(governor_speed))
    return sim.built.engine.torque(we, throttle)


def _required(cvt, tau, we, s, direction):
    return np.asarray(cvt.sheave_force_required(np.maximum(tau, 0.0), we, s, direction),
                      float)


def _rate_one_way(cvt, F_av, tau0, g, we, s, direction, c):
    """``c x = F_av - F_req(tau0 + g x)`` in one direction (vectorised)."""
    if cvt.thrust_model == "uniform" and cvt.torsion_preload >= 0.0:
        base = _required(cvt, np.zeros_like(s), we, s, direction)
        slope = _required(cvt, np.ones_like(s), we, s, direction) - base
        x = (F_av - base - slope * tau0) / (c + slope * g)
        return np.where(tau0 + g * x < 0.0, (F_av - base) / c, x)
    f0 = _required(cvt, tau0, we, s, direction)
    delta = 1e-6 * np.maximum(np.abs(tau0), 1.0)
    slope = (_required(cvt, tau0 + delta, we, s, direction) - f0) / delta
    x0, h0 = np.zeros_like(s), f0 - F_av
    x1 = -h0 / (c + g * slope)
    for _ in range(2):
        h1 = c * x1 + _required(cvt, tau0 + g * x1, we, s, direction) - F_av
        same = (h1 == h0) | (x1 == x0)
        with np.errstate(divide="ignore", invalid="ignore"):
            x2 = np.where(same, x1, x1 - h1 * (x1 - x0) / (h1 - h0))
        x0, x1, h0 = x1, x2, h1
    return x1


def _rate(sim, F_av, tau0, g, we, s):
    """The overdamped sheave's rate with its dead band (:meth:`_rate_overdamped`)."""
    cvt, c = sim.model, sim.damping
    up = _rate_one_way(cvt, F_av, tau0, g, we, s, 1.0, c)
    if not sim.hysteresis:
        return up
    down = _rate_one_way(cvt, F_av, tau0, g, we, s, -1.0, c)
    return np.where(up > 0.0, up, np.where(down < 0.0, down, 0.0))


def segment_aux(sim, times, states, mode) -> dict | None:
    """Auxiliary values (dict of arrays, :data:`NAMES`) at ``times`` with ``states``
    (N_STATES x n) in ``mode``; None where only the scalar path can (``lag``)."""
    if sim.shift_model == "lag" or not hasattr(sim.pieces, "_values"):
        return None
    belt, sign, held, sheave, direction, case, engaged, tyre = mode
    cvt = sim.model
    s = states[TRAVEL]
    ws = states[W_S]
    r_p, r_s = cvt.at(cvt.primary_radius, s), cvt.at(cvt.secondary_radius, s)
    jfw = cvt.at(cvt.flyweight_inertia, s)
    drp, drs, djfw = _slopes(cvt, (cvt.primary_radius, cvt.secondary_radius,
                                   cvt.flyweight_inertia), s)
    R = r_s / r_p
    dR = (drs * r_p - r_s * drp) / (r_p * r_p)
    u = ws * sim.rw_over_G
    law = sim.built.vehicle.tire
    conditions = sim.cases[case]
    grade = sim.built.vehicle.grade if conditions.grade is None else conditions.grade
    if tyre:
        v = states[VEHICLE_SPEED]
        F_road = np.asarray(sim.built.road_load(v, conditions), float)
        F_t = law.sliding_force(tyre, sim.vehicle_mass, grade, F_road)
        T_L = (F_t + sim.loss_share * F_road) * sim.rw_over_G
        Jv = sim.J_rot
    else:
        v = u
        F_road = np.asarray(sim.built.road_load(v, conditions), float)
        T_L = F_road * sim.load_factor
        Jv = sim.Jv
    locked = belt != SLIP
    we = R * ws if locked else states[W_E]
    throttle = _throttle(sim, times, v, states[CONTROL], case)
    T_e = _engine_torque(sim, we, throttle, None if sim.governor_index is None
                         else states[sim.governor_index])
    F_av = np.asarray(cvt.primary_available(we, s), float)
    if not engaged:
        F_av = np.minimum(F_av, 0.0)
    cap = np.maximum(sim.k_cap * r_p * F_av, 0.0) if sim.belt_slip else np.full(s.shape,
                                                                                 np.inf)
    J_e, m_b = sim.J0 + jfw, sim.belt_mass
    a = zeros = np.zeros_like(s)
    frozen = sheave != FREE or not engaged
    massive = sim.sheave_mass > 0.0
    if not locked:
        tau_b = sign * cap
        if frozen:
            sd = zeros
        elif massive:
            sd = states[SHEAVE_SPEED]
        else:
            sd = _rate(sim, F_av, tau_b, zeros, we, s)
        if not held and law is not None:
            a = (R * tau_b - T_L - m_b * r_s * drs * sd * ws) / (Jv + m_b * r_s * r_s)
    else:
        K = ws * (J_e * dR + djfw * R + m_b * r_p * drs)
        Pm = J_e * R + m_b * r_p * r_s + Jv / R
        Q = m_b * r_p * r_s + Jv / R
        W = m_b * r_p * drs * ws
        rhs0 = T_e - T_L / R
        if held:
            sd, tau_b = zeros, T_e
        else:
            tau0 = Q * rhs0 / Pm + T_L / R
            g = W - Q * K / Pm
            if frozen:
                sd = zeros
            elif massive:
                sd = states[SHEAVE_SPEED]
            else:
                sd = _rate(sim, F_av, tau0, g, we, s)
            if belt == LIMIT:
                sd = (sign * cap - tau0) / g
            a = (rhs0 - K * sd) / Pm
            tau_b = Q * a + W * sd + T_L / R
    d_req = (np.full(s.shape, float(direction)) if massive else
             np.where(np.abs(sd) <= SHEAVE_AT_REST, float(direction),
                      np.where(sd > 0.0, 1.0, -1.0)))
    F_req = _required(cvt, tau_b, we, s, d_req)
    F_s = np.asarray(cvt.secondary_clamp(np.maximum(R * tau_b, 0.0), s, d_req), float)
    if law is None:
        F_t = N_t = zeros
    elif tyre:
        N_t = np.abs(F_t) / law.slip_friction
    else:
        dv = a * sim.rw_over_G
        F_t = sim.vehicle_mass * dv + F_road
        N_t = law.normal_load(sim.vehicle_mass, grade, dv)
    return {"we": we, "ws": ws, "s": s, "sd": sd, "R": R, "v": v, "r_p": r_p,
            "slip": we - R * ws, "cap": cap, "tau_b": tau_b, "T_e": T_e, "throttle": throttle,
            "F_av": F_av, "F_req": F_req, "F_s": F_s, "F_road": F_road, "T_L": T_L,
            "F_t": F_t, "N_t": N_t, "tyre_slip": u - v}
