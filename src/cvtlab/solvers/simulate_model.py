"""The time-domain CVT model: states, hybrid modes and the right-hand side.

This module holds the physics of :mod:`cvtlab.solvers.simulate` (the integrator loop, the
result and the summary live there). Everything is plain SI floats.

States (``y``)
--------------
``omega_e`` engine (= primary) speed, rad/s; ``omega_s`` secondary speed, rad/s (the vehicle
is geared rigidly to it: ``v = omega_s r_w / G``); ``s`` primary sheave travel, m, between the
ratio stops ``low_travel .. high_travel``; ``s_dot`` sheave speed, m/s (a state only with a
moving-sheave mass); distance, m; five energy integrals, J (engine work, road-load work, belt
slip loss, driveline loss, shift work); the integral of the cruise controller; with a
traction-limited tyre also the vehicle speed, m/s, and the tyre slip loss, J.

Inertias
--------
``J_e(s) = J_engine + J_primary + J_fw(s)``: the flyweights' moment of inertia about the
shaft from the CvtModel table (``flyweight_inertia``), so their angular momentum changes as
they fly out: ``d(J_e omega_e)/dt = T_e - tau_b``, i.e. ``J_e omega_e' = T_e - tau_b -
J_fw'(s) s' omega_e``. The energy they hand to the sheave, ``(1/2) J_fw' s' omega_e^2`` (the
energy form of the flyweight force ``F_fw = (1/2) omega^2 dJ/ds``, docs/physics.md), is booked as
*shift work*. ``J_v = J_secondary + (J_driveline + m r_w^2) / G^2`` on the secondary shaft.
The belt (mass ``m_b``) moves along its path at ``v_b = omega_s r_s`` in every mode (the
belt slips on the primary, never on the secondary); its momentum ``m_b v_b`` has no
variable-inertia term: ``m_b v_b' = f_p - f_s`` with the friction pulls ``f_p`` (primary)
and ``f_s`` (secondary). Kinetic energy:
``KE = (1/2) J_e(s) omega_e^2 + (1/2) J_v omega_s^2 + (1/2) m_b (omega_s r_s)^2``.

Belt: hybrid stick/slip
-----------------------
*Slipping* (engagement, overload): the primary passes its kinetic-friction capacity
``tau_b = sigma cap``, ``cap = 2 mu r_p max(F_avail, 0) / cos(beta)``
(:meth:`CvtModel.primary_capacity`), ``sigma`` the sign of the slip ``omega_e - R omega_s``::

    J_e omega_e'                 = T_e - tau_b - J_fw' s' omega_e
    (J_v + m_b r_s^2) omega_s'   = R tau_b - T_load - m_b r_s r_s' s' omega_s

Before engagement ``F_avail < 0``: the clutch is open, ``cap = 0``, no torque passes (the same
equations). The belt locks when the slip speed crosses zero and the torque it must then
carry is within the capacity (Karnopp stick test); otherwise it keeps slipping with the sign
of that torque. *Locked*: ``omega_e = R(s) omega_s`` so
``omega_e' = R a + R'(s) s' omega_s`` (``a = omega_s'``; the ``R' s'`` term is the moving
ratio). With ``f_s r_s = J_v a + T_load`` and ``f_p = m_b (r_s a + r_s' s' omega_s) + f_s``,
the engine equation gives one speed DOF::

    (J_e R + m_b r_p r_s + J_v / R) a = T_e - T_load / R - K s',
    K = omega_s (J_e R' + J_fw' R + m_b r_p r_s')
    tau_b = f_p r_p = (m_b r_p r_s + J_v / R) a + m_b r_p r_s' omega_s s' + T_load / R

It unlocks when ``|tau_b|`` exceeds the capacity. With a massless sheave the shift speed
depends on the belt torque, so the stick test can contradict itself (locking needs more than
the capacity, slipping would reverse the slip at once); the belt then stays at zero slip with
``tau_b = sigma cap`` and the ratio moving as fast as that allows, ``s' = (sigma cap - tau_0)
/ g`` (belt mode ``limit``, left when the sheave law's own rate needs no more than the capacity,
or when slipping becomes consistent). The road-load torque on the secondary is
``T_load = F_road r_w / (G eta)`` (:meth:`Drive.load_torque`): the driveline efficiency
``eta`` enters as a torque loss, booked as the driveline loss ``(1/eta - 1) F_road v``.
A vehicle at rest whose drive torque cannot beat the standstill load (grade) is *held*
(brakes, static friction: it does not roll back) until ``R tau_b > T_load(0)``.

Tyre: rigid or traction-limited
-------------------------------
By default the tyre is rigid (above). With ``vehicle.tire_friction``
(:mod:`cvtlab.solvers.simulate_tyre`, docs/tyre.md) the tyres *grip* (the equations above;
the event ``tyre_spin`` fires when ``F_need = m a_v + F_road`` exceeds ``mu_peak N``) or
*spin* (``Mode.tyre = sign(u - v)``): two more states, the vehicle speed ``v`` and the tyre
slip loss; the same belt equations with ``J_v -> J_rot`` (the rotating parts without the
vehicle's mass) and ``T_load = (F_t + (1/eta - 1) F_road) r_w / G``, ``F_t = sigma mu_slip N``;
``m v' = F_t - F_road(v)``; the event ``tyre_grip`` when the slip speed crosses zero.

Shift dynamics (``shift_model``)
--------------------------------
``"force"`` (default): an overdamped, massless moving sheave, ``c s' = F_avail - F_req``,
``F_req = CvtModel.primary_required(tau_b, omega_e, s, sign(s'))``. When locked, ``tau_b``
itself depends on ``s'`` (the engine's inertia torque through the moving ratio), so ``s'``
solves ``c s' = F_avail - F_req(tau_0 + g s')`` with ``tau_0`` the belt torque at ``s' = 0``
and ``g = W - Q K / P``: exact for the ``uniform`` closure (piecewise linear in torque), two
secant steps for ``creep``. The engine inertia adds an effective damping ``g dF_req/dtau``,
often larger than ``c``. With helix friction ``F_req(+1) > F_req(-1)``: between the two
the sheave sticks (``s' = 0``, the upshift/backshift hysteresis). The stops are events; at a
stop ``s' = 0`` until the force pulls the sheave off it.
``"quasi_static"``: the same with ``c`` set for a 1 ms time constant against the sheave's
force stiffness (its overdamped limit: locked, the sheave then sits on its force balance with
the actual belt torque, the lag set by the inertias alone); stiff, integrated with LSODA.
``"lag"``: ``s' = (s_eq - s) / T`` toward the equilibrium travel ``s_eq``: locked, the
balance at the current *vehicle* speed with the engine at ``R(s) omega_s`` giving its torque
(the quasi-static ``accelerate`` curve's definition; at fixed engine speed part of the balance
is unstable where the flyweight coefficient rises steeply, and the lag would slide on it);
slipping, the balance at the current engine speed with the belt carrying its capacity. The
first root from ``s`` in the direction of the force; a root search per call.
``"fixed"``: the sheave held at ``fixed_travel`` (default: the low stop), a fixed ratio.
``sheave_mass > 0`` (with ``"force"``): ``m s'' + c s' = F_avail - F_req``, ``s'`` a state,
plastic impacts at the stops.

Fast path
---------
:class:`FastPieces` tabulates what the right-hand side needs on the CvtModel's travel grid
(radii, wraps, secondary travel, flyweight coefficient and inertia, spring force) as Python
lists and evaluates with :mod:`math`: linear interpolation exactly like ``np.interp``, the
helix law (angle, twist, torsion) exactly at the interpolated secondary travel, the belt
closure (``uniform`` in closed form, ``creep`` by the same safeguarded Halley iteration as
:func:`cvtlab.physics.belt.solve_tensions`), the engine table and the road load. It agrees
with the vectorised :class:`~cvtlab.physics.cvt.CvtModel` / :class:`Drive` methods to
rounding (tests: 1e-9); :class:`ModelPieces` calls those methods directly (``pieces="model"``),
~20x slower, kept as the reference path.
"""

from __future__ import annotations

import bisect
import functools
import math

import numpy as np

from cvtlab.errors import SetupError
from cvtlab.numerics import brent
from cvtlab.solvers.simulate_modes import ModeLogic
from cvtlab.solvers.simulate_pieces import FastPieces, ModelPieces
from cvtlab.solvers.simulate_state import (
    ACTIVE_STATES,
    ACTIVE_STATES_TYRE,
    FREE,
    HIGH,
    LIMIT,
    LOW,
    N_STATES,
    N_STATES_TYRE,
    SHEAVE_AT_REST,
    SLIP,
    STUCK,
    Aux,
)
from cvtlab.solvers.simulate_tyre import ScalarTyre

INF = math.inf

#: Time constant the ``quasi_static`` model sets c for, s.
QUASI_STATIC_TIME_CONSTANT = 1e-3
#: Idle governor: P control of the throttle from 0 at the idle speed to IDLE_THROTTLE at
#: IDLE_BAND below it (an idle air valve: enough to hold idle, not to drive the vehicle).
IDLE_BAND = 0.05
IDLE_THROTTLE = 0.15


def load_cases(built, experiment):
    """The :class:`~cvtlab.model.Conditions` of each step of ``experiment`` (grade, extra
    force and snow carried from step to step, absolute or changed) and the step start
    times."""
    from cvtlab.model import Conditions

    grade, force, snow = built.vehicle.grade, 0.0, built.vehicle.snow_condition
    cases, starts, t = [], [], 0.0
    for step in experiment.steps:
        grade = step.grade if step.grade is not None else grade + (step.grade_change or 0.0)
        force = step.extra_force if step.extra_force is not None else force + (
            step.force_change or 0.0)
        snow = step.snow_condition or snow
        if not -math.pi / 2 < grade < math.pi / 2:
            raise SetupError("the grade of a step must stay within +-90 deg",
                             key="grade_change", value=f"{math.degrees(grade):.4g} deg")
        cases.append(Conditions(grade=grade, extra_mass=experiment.extra_mass,
                                extra_force=force, snow_condition=snow))
        starts.append(t)
        t += step.duration or 0.0
    return cases, starts


class SimulationModel(ModeLogic):
    """The hybrid ODE of a CVT-driven vehicle (module docstring): parameters, the right-hand
    side per mode, mode decisions and the event functions.

    Parameters
    ----------
    built : Model
        From :func:`cvtlab.model.build_model`: the CVT tables, the engine and vehicle, and
        the model options (shift model, sheave damping and mass, belt slip, idle governor,
        an engine replaced by a motor).
    experiment : Experiment
        The steps of the run: each its throttle (constant, table or a held speed) and load.
    pieces : {"fast", "model"}
        The scalar fast path or the vectorised reference methods.
    """

    def __init__(self, built, experiment, *, pieces="fast"):
        options = built.options
        self.built = built
        self.experiment = experiment
        self.setup = built.setup
        self.model = model = built.cvt
        self.low, self.high = model.low_travel, model.high_travel
        self.travel_tolerance = 1e-9 * (self.high - self.low)
        self.shift_model = shift_model = options.shift_model
        self.sheave_mass = float(built.sheave_mass) if shift_model in (
            "force", "quasi_static") else 0.0
        self.shift_time_constant = float(options.shift_time_constant)
        self.belt_slip = bool(options.belt_slip)
        self.fixed_travel = self.low if options.fixed_travel is None else float(
            options.fixed_travel)
        self.cases, self.schedule = load_cases(built, experiment)
        self.steps = experiment.steps
        if pieces == "fast":
            self.pieces = FastPieces(built, self.cases)
        elif pieces == "model":
            self.pieces = ModelPieces(built, self.cases)
        else:
            raise SetupError("expected 'fast' or 'model'", key="pieces", value=pieces)
        G, r_w = built.reduction, built.wheel_radius
        self.reduction, self.wheel_radius = G, r_w
        self.rw_over_G = r_w / G
        self.load_factor = r_w / (G * built.efficiency)
        self.J0 = built.driver_inertia
        self.Jv = built.driven_inertia(self.cases[0]) + experiment.extra_inertia / G**2
        # traction-limited tyre (two more states, vehicle speed and tyre slip loss): the
        # rotating inertia on the secondary without the vehicle's
        # mass (the spinning wheels'), the mass, and the driveline loss on the road load
        self.vehicle_mass = built.vehicle.mass + experiment.extra_mass
        self.J_rot = built.secondary_inertia + (built.driveline_inertia
                                                + experiment.extra_inertia) / G**2
        self.loss_share = 1.0 / built.efficiency - 1.0
        tire = built.vehicle.tire
        self.tyre = None if tire is None else ScalarTyre(tire, self.vehicle_mass, [
            built.vehicle.grade if c.grade is None else c.grade for c in self.cases])
        self.n_states = N_STATES if self.tyre is None else N_STATES_TYRE
        self.active_states = ACTIVE_STATES if self.tyre is None else ACTIVE_STATES_TYRE
        # a lagging mechanical governor: one more state, the speed its flyweights sense,
        # last (d omega_g / dt = (omega_e - omega_g) / tau); the torque is the open-throttle
        # table x the share the governor leaves at omega_g
        engine = built.engine
        self.governor_lag = float(engine.governor_time_constant)
        self.governor_index = None
        if self.governor_lag > 0.0:
            self.governor_index = self.n_states
            self.active_states = (*self.active_states, self.governor_index)
            self.n_states += 1
            self._governed_speed = float(engine.governed_speed)
            self._governor_band = float(engine.governor_band)
            self._governor_exponent = float(engine.governor_exponent)
        self.belt_mass = built.belt_mass
        self.k_cap = 2.0 * model.belt_friction / math.cos(model.primary_half_angle)
        # helix button friction and the moving sheave's sliding friction both make the
        # clamp the sheave needs depend on its direction: a dead band where it sticks
        self.hysteresis = model.helix_friction > 0.0 or model.sheave_friction > 0.0
        self.idle_speed = built.engine.idle_speed
        motor = options.engine_torque
        self.idle_control = bool(options.idle_control) and motor is None
        self.engine_override = motor
        if motor is not None and not callable(motor):
            self._constant_torque = float(motor)
        # an open clutch (dead zone) first closes at the model's closing speed
        self.engage_speed = built.engage_speed
        if shift_model == "quasi_static":
            self.damping = QUASI_STATIC_TIME_CONSTANT * self._force_stiffness()
        else:
            self.damping = float(built.sheave_damping)

    @functools.cached_property
    def closing_speed(self) -> float:
        """The engine speed at which the clutch closes (:meth:`CvtModel.closing_speed`),
        rad/s: a fact of the model, looked up once for the warnings of every run."""
        return float(self.model.closing_speed())

    # ---- inputs -----------------------------------------------------------------------------
    @property
    def breakpoints(self):
        """Times where an input changes its law (segment boundaries): the step starts and
        the corners of their throttle tables."""
        points = list(self.schedule[1:])
        for start, step in zip(self.schedule, self.steps, strict=True):
            if isinstance(step.throttle, tuple) and step.hold_speed is None:
                points += [start + t for t, _ in step.throttle]
        return sorted(p for p in set(points) if p > 0.0)

    def case_at(self, t):
        return max(bisect.bisect_right(self.schedule, t) - 1, 0)

    def throttle_at(self, t, v, integral, case=None):
        """Throttle command and the cruise controller integral's rate."""
        k = self.case_at(t) if case is None else case
        step = self.steps[k]
        if step.hold_speed is not None:
            (kp, ki), speed = step.cruise_gains, step.hold_speed
            error = speed - v
            raw = kp * error + ki * integral
            u = 0.0 if raw < 0.0 else (1.0 if raw > 1.0 else raw)
            return u, error + (u - raw) / ki
        table = step.throttle
        if not isinstance(table, tuple):
            return table, 0.0
        local = t - self.schedule[k]
        if local <= table[0][0]:
            return table[0][1], 0.0
        if local >= table[-1][0]:
            return table[-1][1], 0.0
        times = [p[0] for p in table]
        j = bisect.bisect_right(times, local) - 1
        f = (local - times[j]) / (times[j + 1] - times[j])
        return table[j][1] + f * (table[j + 1][1] - table[j][1]), 0.0

    def governor_share(self, governor_speed):
        """Share of the open-throttle torque the lagging governor leaves when it senses
        ``governor_speed`` (rad/s); the default exponent 2 as the square ``depth * depth``
        (correctly rounded; ``pow`` is within 0.52 ulp of it and takes five times as long)."""
        depth = 1.0 - (self._governed_speed - governor_speed) / self._governor_band
        depth = 0.0 if depth < 0.0 else (1.0 if depth > 1.0 else depth)
        exponent = self._governor_exponent
        return 1.0 - (depth * depth if exponent == 2.0 else depth ** exponent)

    def engine_torque(self, we, throttle, governor_speed=None):
        """Engine torque, N m; with a lagging governor at the speed it senses
        (``governor_speed``; default: the engine's, its steady state)."""
        if self.engine_override is not None:
            if callable(self.engine_override):
                return float(self.engine_override(we))
            return self._constant_torque
        if self.idle_control:
            # idle governor: P control up to IDLE_THROTTLE at IDLE_BAND below idle
            idle = IDLE_THROTTLE * (self.idle_speed - we) / (IDLE_BAND * self.idle_speed)
            if idle > throttle:
                throttle = IDLE_THROTTLE if idle > IDLE_THROTTLE else idle
        if self.governor_index is not None:
            throttle = throttle * self.governor_share(we if governor_speed is None
                                                      else governor_speed)
        return self.pieces.engine_torque(we, throttle)

    def _force_stiffness(self):
        """Largest |d(F_avail - F_req)/ds| over the travel at the governed speed, N/m."""
        P = self.pieces
        w = self.built.engine.governed_speed
        s = np.linspace(self.low, self.high, 41).tolist()
        f = []
        for x in s:
            geo = P.at(x)
            f.append(P.available(w, x, geo) - P.required(0.0, w, x, 1, geo))
        return max(abs((b - a) / (y - x)) for a, b, x, y in zip(f, f[1:], s, s[1:],
                                                                strict=False))

    # ---- the right-hand side ----------------------------------------------------------------
    def kinetic_energy(self, we, ws, s, v=None):
        """Kinetic energy (J); with a traction-limited tyre the vehicle's own at speed ``v``
        (m/s; default the wheels' rolling speed)."""
        geo = self.pieces.at(s)
        engine = (self.J0 + geo[7]) * we * we
        if self.tyre is None:
            return 0.5 * (engine + (self.Jv + self.belt_mass * geo[1] ** 2) * ws * ws)
        v = ws * self.rw_over_G if v is None else v
        return 0.5 * (engine + (self.J_rot + self.belt_mass * geo[1] ** 2) * ws * ws
                      + self.vehicle_mass * v * v)

    def _rate_overdamped(self, F_av, tau0, g, we, s, geo):
        """Sheave speed of ``c s' = F_av - F_req(tau0 + g s', sign(s'))`` (dead band between
        the upshift and backshift clamps), and the belt torque."""
        P = self.pieces
        c = self.damping
        for direction in ((1, -1) if self.hysteresis else (1,)):
            lin = P.required_linear(we, s, direction, geo)
            if lin is not None:
                A, B = lin
                sd = (F_av - A - B * tau0) / (c + B * g)
                if tau0 + g * sd < 0.0:  # on the torque < 0 piece F_req = A
                    sd = (F_av - A) / c
            else:
                sd = self._rate_nonlinear(F_av, tau0, g, we, s, direction, geo)
            if direction * sd > 0.0 or not self.hysteresis:
                return sd, tau0 + g * sd
        return 0.0, tau0

    def _rate_nonlinear(self, F_av, tau0, g, we, s, direction, geo):
        """``c x = F_av - F_req(tau0 + g x)`` by a Newton step then two secant steps."""
        P = self.pieces
        c = self.damping
        f0 = P.required(tau0, we, s, direction, geo)
        if g == 0.0:
            return (F_av - f0) / c
        delta = 1e-6 * max(abs(tau0), 1.0)
        slope = (P.required(tau0 + delta, we, s, direction, geo) - f0) / delta
        x0, h0 = 0.0, f0 - F_av
        x1 = -h0 / (c + g * slope)
        for _ in range(2):
            h1 = c * x1 + P.required(tau0 + g * x1, we, s, direction, geo) - F_av
            if h1 == h0 or x1 == x0:
                break
            x0, x1, h0 = x1, x1 - h1 * (x1 - x0) / (h1 - h0), h1
        return x1

    def _slip_rate(self, we, s, sign, F_av, tau_b, geo):
        """Sheave speed with the belt slipping (transmitting ``tau_b``)."""
        if self.shift_model == "lag":
            P = self.pieces
            k_cap = self.k_cap * sign

            def residual(x, direction):
                gx = P.at(x)
                f = P.available(we, x, gx)
                return f - P.required(k_cap * gx[0] * f if f > 0.0 else 0.0, we, x, direction,
                                      gx)

            return (self._nearest_root(residual, s) - s) / self.shift_time_constant
        return self._rate_overdamped(F_av, tau_b, 0.0, we, s, geo)[0]

    def _locked_equilibrium(self, ws, s, throttle):
        """``lag``, belt locked: the travel of the quasi-static balance at the current vehicle
        speed, engine at ``R(s) omega_s`` giving its torque (the ``accelerate`` shift curve's
        definition; at fixed vehicle speed the speed-sensing primary makes it stable)."""
        P = self.pieces

        def residual(x, direction):
            gx = P.at(x)
            w = gx[1] / gx[0] * ws
            return P.available(w, x, gx) - P.required(self.engine_torque(w, throttle), w, x,
                                                      direction, gx)

        return self._nearest_root(residual, s)

    def _nearest_root(self, residual, s):
        """The first root of ``residual(x, direction)`` from ``s`` in the direction it
        pushes (the stop if none). The balance can have several roots, some a fraction of a
        millimetre apart, so the search steps geometrically from one travel-grid spacing
        (h, 2h, 4h, ...) and then Brent's method."""
        up = residual(s, 1)
        if up > 0.0:
            direction, end, f0 = 1, self.high, up
        else:
            down = residual(s, -1) if self.hysteresis else up
            if down >= 0.0:
                return s  # inside the helix-friction dead band (or balanced)
            direction, end, f0 = -1, self.low, down
        step = direction * (self.high - self.low) / (self.model.travel.size - 1)
        a = s
        while True:
            b = a + step
            if direction * (b - end) >= 0.0:
                b = end
            fb = residual(b, direction)
            if (fb > 0.0) != (f0 > 0.0) or fb == 0.0:
                lo, hi = (a, b) if a < b else (b, a)
                return brent(lambda x: residual(x, direction), lo, hi, xtol=1e-13,
                             rtol=1e-12)
            if b == end:
                return end
            a, f0 = b, fb
            step *= 2.0

    def evaluate(self, t, y, mode):
        """Derivatives (list) and auxiliary values (:data:`Aux`) at ``(t, y)`` in ``mode``."""
        we, ws, s, sd, x, _, _, _, _, _, integral = y[:N_STATES]
        v = 0.0 if self.tyre is None else y[N_STATES]
        governor = self.governor_index
        w_g = None if governor is None else y[governor]
        belt, sign, held, sheave, direction, case, engaged, tyre = mode
        P = self.pieces
        geo = P.at(s)
        r_p, r_s, jfw, drp, drs, djfw = geo[0], geo[1], geo[7], geo[8], geo[9], geo[10]
        R = r_s / r_p
        dR = (drs * r_p - r_s * drp) / (r_p * r_p)
        u = ws * self.rw_over_G  # the driven wheels' rolling (tread) speed
        if tyre:
            # spinning: the vehicle (speed v, a state) is pushed by the sliding traction; the
            # secondary turns the wheels against it, the driveline loss on the road load
            F_road = P.road_load(v, case)
            F_t, N_t = self.tyre.sliding(tyre, case, F_road)
            T_L = (F_t + self.loss_share * F_road) * self.rw_over_G
            Jv = self.J_rot
        else:
            v = u
            F_road = P.road_load(v, case)
            T_L = F_road * self.load_factor
            Jv = self.Jv
        locked = belt != SLIP
        if locked:
            we = R * ws
        throttle, d_integral = self.throttle_at(t, v, integral, case)
        T_e = self.engine_torque(we, throttle, w_g)
        F_av = P.available(we, s, geo)
        if not engaged and F_av > 0.0:
            F_av = 0.0  # open in its dead zone: the sheave has not reached the belt
        cap_signed = self.k_cap * r_p * F_av if self.belt_slip else INF
        cap = cap_signed if cap_signed > 0.0 else 0.0
        J_e = self.J0 + jfw
        m_b = self.belt_mass
        c = self.damping
        mass = self.sheave_mass
        model = self.shift_model
        sdd = 0.0
        force_up = force_down = math.nan
        frozen = sheave != FREE or not engaged  # low, high, stuck, fixed or open: s' = 0
        if frozen:
            sd = 0.0
        elif model == "lag":
            sd = None  # below
        elif mass == 0.0:
            sd = None  # overdamped: below
        a = 0.0
        tau_demand = dslip = math.nan
        if not locked:
            tau_b = sign * cap
            if sd is None:
                sd = self._slip_rate(we, s, sign, F_av, tau_b, geo)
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
                if sd is None:
                    if model == "lag":
                        sd = (self._locked_equilibrium(ws, s, throttle) - s) \
                            / self.shift_time_constant
                    else:
                        sd, _ = self._rate_overdamped(F_av, tau0, g, we, s, geo)
                if belt == LIMIT:
                    # zero slip with the belt at its capacity: the ratio moves as fast as the
                    # capacity lets it; the demanded rate (and torque) decide when to relock
                    tau_demand = tau0 + g * sd
                    sd = (sign * cap - tau0) / g
                    alt = self._slip_rate(we, s, sign, F_av, sign * cap, geo)
                    dslip = ((T_e - sign * cap - djfw * alt * we) / J_e
                             - R * (R * sign * cap - T_L - m_b * r_s * drs * alt * ws)
                             / (Jv + m_b * r_s * r_s) - dR * alt * ws)
                a = (rhs0 - K * sd) / Pm
                tau_b = Q * a + W * sd + T_L / R
                dwe = R * a + dR * sd * ws
            p_slip = 0.0
        d_req = (direction if mass > 0.0 or abs(sd) <= SHEAVE_AT_REST
                 else (1 if sd > 0.0 else -1))
        if mass > 0.0 and not frozen:
            F_req = P.required(tau_b, we, s, d_req, geo)
            sdd = (F_av - F_req - c * sd) / mass
        else:
            F_req = P.required(tau_b, we, s, d_req, geo)
        if sheave in (LOW, STUCK):
            force_up = F_av - (F_req if d_req == 1 else P.required(tau_b, we, s, 1, geo))
        if sheave in (HIGH, STUCK):
            force_down = F_av - (F_req if d_req == -1 else P.required(tau_b, we, s, -1, geo))
        F_s = P.secondary_clamp(R * tau_b, s, d_req, geo)
        p_road = F_road * v
        if self.tyre is None:
            dy = [dwe, a, sd, sdd, v, T_e * we, p_road, p_slip, T_L * ws - p_road,
                  0.5 * djfw * sd * we * we, d_integral]
            F_t = N_t = 0.0  # rigid tyre: no traction law (the columns leave it out)
            margin = math.nan
        else:
            if tyre:
                dv = (F_t - F_road) / self.vehicle_mass
                p_tyre = F_t * (u - v)  # the tread sliding over the ground
                p_driveline = self.loss_share * F_road * u
                margin = math.nan
            else:
                dv = a * self.rw_over_G
                p_tyre = 0.0
                p_driveline = T_L * ws - p_road
                # gripping: the force the tyres pass, against the peak at this load transfer
                F_t = self.vehicle_mass * dv + F_road
                N_t = self.tyre.normal_load(case, dv)
                margin = self.tyre.peak * N_t - abs(F_t)
            dy = [dwe, a, sd, sdd, v, T_e * we, p_road, p_slip, p_driveline,
                  0.5 * djfw * sd * we * we, d_integral, dv, p_tyre]
        if governor is not None:
            dy.append((we - w_g) / self.governor_lag)
        T_L0 = P.road_load(0.0, case) * self.load_factor
        aux = Aux(we, ws, s, R, v, r_p, r_s, throttle, T_e, T_L, T_L0, F_road, F_av, cap,
                  cap_signed, tau_b, we - R * ws, sd, a, F_req, F_s, force_up, force_down,
                  tau_demand, dslip, F_t, N_t, margin, u - v)
        return dy, aux
