"""Scalar pieces of the time-domain model: what its right-hand side evaluates per call.

:class:`FastPieces` tabulates the :class:`~cvtlab.physics.cvt.CvtModel` on its travel grid
and evaluates with :mod:`math` (linear interpolation exactly like ``np.interp``, the helix law
of :class:`cvtlab.parts.helix.HelixProfile` in closed form, the belt closures, the engine
table, the road load of :meth:`Vehicle.road_load`); :class:`ModelPieces` is the same interface
on the vectorised CvtModel / Drive methods (the modular reference path the fast one is tested
against, ~20x slower). See :mod:`cvtlab.solvers.simulate_model` for the model they feed.
"""

from __future__ import annotations

import bisect
import functools
import math

import numpy as np

from cvtlab.parts.driveline import ROLLING_SMOOTHING


class _ScalarHelix:
    """Helix angle and ``r_h * twist`` at one travel, with :mod:`math` (HelixProfile's
    pieces: constant angles joined by linear blends of width ``transition``)."""

    def __init__(self, profile):
        angles = [float(a) for a in np.atleast_1d(profile.angles)]
        breaks = [float(b) for b in np.atleast_1d(profile.breaks)]
        w = float(profile.transition)
        pieces = [(0.0, angles[0], 0.0)]
        for b, a_prev, a_next in zip(breaks, angles[:-1], angles[1:], strict=True):
            if w > 0.0:
                pieces.append((b - w / 2, a_prev, (a_next - a_prev) / w))
            pieces.append((b + w / 2, a_next, 0.0))
        self.x0 = [p[0] for p in pieces]
        self.a0 = [p[1] for p in pieces]
        self.slope = [p[2] for p in pieces]
        self.cot0 = [1.0 / math.tan(a) for a in self.a0]
        self.single = len(pieces) == 1
        c0 = [0.0]
        for k in range(len(pieces) - 1):
            c0.append(c0[-1] + self._cot_integral(k, self.x0[k + 1] - self.x0[k]))
        self.c0 = c0

    def _cot_integral(self, k, dx):
        slope = self.slope[k]
        if slope == 0.0:
            return dx * self.cot0[k]
        a0 = self.a0[k]
        half = 0.5 * slope * dx
        return math.log1p(2.0 * math.cos(a0 + half) * math.sin(half) / math.sin(a0)) / slope

    def angle(self, x):
        if self.single:
            return self.a0[0]
        k = max(bisect.bisect_right(self.x0, x) - 1, 0)
        return self.a0[k] + self.slope[k] * max(x - self.x0[k], 0.0)

    def twist_length(self, x):
        """``r_h * twist(x)`` = ``int_0^x cot(theta_h) dx``, m."""
        if self.single:
            return x * self.cot0[0]
        k = max(bisect.bisect_right(self.x0, x) - 1, 0)
        inside = self._cot_integral(k, max(x - self.x0[k], 0.0)) + min(x, 0.0) * self.cot0[0]
        return self.c0[k] + inside


def _creep_solve(S, D, theta, mu_eff):
    """Scalar twin of :func:`cvtlab.physics.belt._solve`: (T2 - Tc, T1 - T2, alpha)."""
    Th = mu_eff * theta
    slips = mu_eff * S < D
    if D == 0.0 or slips:
        q = 1.0
    else:
        q = min((mu_eff * S - D) / D, 1e300)
    p = 1.0 + q
    x = 2.0 * Th / (p * (1.0 + math.sqrt(1.0 + 2.0 * Th * (q / p) / p)))
    if q > 0.0:
        x = min(x, math.log1p(Th / q))
    for _ in range(6):
        em = math.expm1(x)
        f = q * em - (Th - x)
        d1 = q * em + (q + 1.0)
        step = f / max(d1 - 0.5 * f * (d1 - 1.0) / d1, 0.5 * d1)
        x = min(max(x - step, 0.0), Th)
        if abs(step) <= 1e-7 * x:
            break
    if slips:
        x = Th
    elif D == 0.0:
        x = 0.0
    diff = mu_eff * S if slips else D
    alpha = theta if slips else x / mu_eff
    if q >= 1.0 and not slips:
        u = (S - diff / mu_eff) / (theta - alpha)
    else:
        u = diff / math.expm1(x)
    return u, diff, alpha



class FastPieces:
    """Scalar evaluation of the model for the right-hand side, derived from the
    :class:`~cvtlab.model.Model` (its CvtModel tables, engine table and road-load
    coefficients; nothing is read from the setup).

    ``at(s)`` returns the geometry tuple ``(r_p, r_s, theta_p, theta_s, x_s, C, F_spring,
    J_fw, dr_p/ds, dr_s/ds, dJ_fw/ds)`` by linear interpolation on the CvtModel's travel
    grid (values as ``np.interp``; the slopes those of the grid segment, the end segment's
    beyond the stops). ``cases`` are the :class:`~cvtlab.model.Conditions` of the run's
    load cases.
    """

    def __init__(self, built, cases):
        model = built.cvt
        travel = np.asarray(model.travel, float)
        tables = [model.primary_radius, model.secondary_radius, model.primary_wrap,
                  model.secondary_wrap, model.secondary_travel, model.flyweight_coefficient,
                  model.spring_force, model.flyweight_inertia]
        tables = np.array([np.asarray(t, float) for t in tables])
        slopes = np.diff(tables, axis=1) / np.diff(travel)
        self._low, self._high = float(travel[0]), float(travel[-1])
        self._last = travel.size - 2
        self._last_width = float(travel[-1] - travel[-2])
        self._scale = (travel.size - 1) / (self._high - self._low)
        self._arrays = (travel, np.ascontiguousarray(tables.T), np.ascontiguousarray(slopes.T))
        self.thrust_model = model.thrust_model
        self._tan_p, self._tan_s = math.tan(model.primary_half_angle), math.tan(
            model.secondary_half_angle)
        self._mu_eff_p = model.belt_friction / math.sin(model.primary_half_angle)
        self._mu_eff_s = model.belt_friction / math.sin(model.secondary_half_angle)
        self._m_per_length = model.belt_mass_per_length
        self._helix = _ScalarHelix(model.helix)
        self._r_h = model.helix_radius
        self._share = model.torque_share
        self._kappa, self._phi0 = model.torsion_rate, model.torsion_preload
        self._k_s, self._f0_s = model.secondary_spring_rate, model.secondary_spring_preload
        self._rho = math.atan(model.helix_friction)
        self._sheave_friction = model.sheave_friction
        # single-angle helix: r_h tan(theta -/+ rho) is a constant per direction
        a = self._helix.a0[0]
        self._den = {d: self._r_h * math.tan(a - d * self._rho) for d in (1, -1, 0)}
        engine = built.engine
        # with a lagging governor the open-throttle table: the evaluation multiplies it by
        # the share the governor leaves at the speed it senses (a state)
        grid = np.asarray(engine.speeds, float)
        torque = np.asarray(engine.torques if engine.open_torques is None
                            else engine.open_torques, float)
        slope = np.diff(torque) / np.diff(grid)
        self._engine = np.vstack((grid, torque, np.append(slope, 0.0)))
        self._tq_top = float(grid[-1])
        self._tq_scale = (grid.size - 1) / self._tq_top
        self._tq_last = grid.size - 2
        vehicle = built.vehicle
        self._track = vehicle.track_speed_drag
        self._aero = vehicle.drag_term
        self._cases = [vehicle.load_terms(case) for case in cases]

    # the tables as Python lists for the scalar evaluation (math on floats, no numpy per
    # call): built on first use, so a model that only exports them (the compiled path)
    # does not pay for them
    @functools.cached_property
    def _t(self):
        return self._arrays[0].tolist()

    @functools.cached_property
    def _values(self):
        return [tuple(col) for col in self._arrays[1].tolist()]

    @functools.cached_property
    def _slopes(self):
        return [tuple(col) for col in self._arrays[2].tolist()]

    @functools.cached_property
    def _tq_grid(self):
        return self._engine[0].tolist()

    @functools.cached_property
    def _tq(self):
        return self._engine[1].tolist()

    @functools.cached_property
    def _tq_slope(self):
        return self._engine[2, :-1].tolist()

    def export(self) -> dict:
        """What the pieces evaluate with, as plain numbers and float arrays (for the compiled
        path, :func:`cvtlab.solvers.simulate_compiled.pack`): the travel grid and its
        ``tables`` (n x 8: the columns of :meth:`at`) and ``slopes`` ((n - 1) x 8), the helix
        pieces (rows x0, angle, slope, cot, cumulative cot integral), the engine table (rows
        speed, torque, slope), the load terms per case (rolling, constant) and the scalars."""
        helix = self._helix
        return {
            "travel": self._arrays[0], "tables": self._arrays[1],
            "slopes": self._arrays[2], "low": self._low, "high": self._high,
            "last": self._last, "last_width": self._last_width, "scale": self._scale,
            "tan_p": self._tan_p, "tan_s": self._tan_s, "mu_eff_p": self._mu_eff_p,
            "mu_eff_s": self._mu_eff_s, "mass_per_length": self._m_per_length,
            "helix_radius": self._r_h, "torque_share": self._share,
            "torsion_rate": self._kappa, "torsion_preload": self._phi0,
            "spring_rate": self._k_s, "spring_preload": self._f0_s, "rho": self._rho,
            "sheave_friction": self._sheave_friction, "creep": self.thrust_model != "uniform",
            "helix_single": helix.single, "den_up": self._den[1], "den_down": self._den[-1],
            "den_zero": self._den[0],
            "helix": np.array([helix.x0, helix.a0, helix.slope, helix.cot0, helix.c0]),
            "engine": self._engine, "torque_top": self._tq_top, "torque_scale": self._tq_scale,
            "torque_last": self._tq_last, "track": self._track, "aero": self._aero,
            "cases": np.array(self._cases, float).reshape(-1, 2)}

    def at(self, s):
        """Geometry tuple at travel ``s`` (see the class docstring)."""
        if s <= self._low:
            k, u = 0, 0.0
        elif s >= self._high:
            k, u = self._last, self._last_width
        else:
            t = self._t
            k = int((s - self._low) * self._scale)
            if k > self._last:
                k = self._last
            if s < t[k]:
                k -= 1
            elif s > t[k + 1]:
                k += 1
            u = s - t[k]
        v = self._values[k]
        d = self._slopes[k]
        return (d[0] * u + v[0], d[1] * u + v[1], d[2] * u + v[2], d[3] * u + v[3],
                d[4] * u + v[4], d[5] * u + v[5], d[6] * u + v[6], d[7] * u + v[7],
                d[0], d[1], d[7])

    def available(self, omega, s, geo):
        """Flyweight force minus spring force, N (may be < 0: clutch open)."""
        return geo[5] * omega * omega - geo[6]

    def _den_at(self, x, direction):
        helix = self._helix
        if helix.single:
            return self._den[direction]
        return self._r_h * math.tan(helix.angle(x) - direction * self._rho)

    def secondary_clamp(self, secondary_torque, s, direction, geo):
        """Helix + torsion + axial spring clamp at the secondary, N."""
        x = geo[4]
        cam = (self._share * (secondary_torque if secondary_torque > 0.0 else 0.0)
               + self._kappa * (self._phi0 + self._helix.twist_length(x) / self._r_h))
        if cam < 0.0:
            cam = 0.0
        return cam / self._den_at(x, direction) + self._f0_s + self._k_s * x

    def required(self, torque, omega, s, direction, geo):
        """Force (N) the flyweights must give the moving sheave to move it in ``direction``:
        the clamp the belt needs (:meth:`CvtModel.primary_required`) plus the sheave's
        sliding friction against that direction (the quasi-static balance of
        :meth:`CvtModel.residual`)."""
        r_p, r_s, th_p, th_s = geo[0], geo[1], geo[2], geo[3]
        tau = torque if torque > 0.0 else 0.0
        f_s = self.secondary_clamp(tau * (r_s / r_p), s, direction, geo)
        friction = direction * self._sheave_friction
        if self.thrust_model == "uniform":
            return f_s * self._tan_s / th_s * th_p / self._tan_p + friction
        tc = self._m_per_length * (omega * r_p) ** 2
        u, diff, alpha = _creep_solve(2.0 * self._tan_s * f_s, tau / r_p, th_s, self._mu_eff_s)
        t2 = tc + u
        t1 = t2 + diff
        return ((t1 - tc) * (th_p - min(alpha, th_p)) + (t1 - t2) / self._mu_eff_p) / (
            2.0 * self._tan_p) + friction

    def required_linear(self, omega, s, direction, geo):
        """``(A, B)`` with ``F_req = A + B max(tau, 0)`` exactly (``uniform`` closure, torsion
        preload >= 0), else None."""
        if self.thrust_model != "uniform":
            return None
        x = geo[4]
        torsion = self._kappa * (self._phi0 + self._helix.twist_length(x) / self._r_h)
        if torsion < 0.0:
            return None
        den = self._den_at(x, direction)
        gain = self._tan_s / geo[3] * geo[2] / self._tan_p
        return (gain * (torsion / den + self._f0_s + self._k_s * x)
                + direction * self._sheave_friction,
                gain * self._share * (geo[1] / geo[0]) / den)

    def engine_torque(self, omega, throttle):
        """Full-throttle table x throttle, N m (as :meth:`EngineModel.torque`)."""
        if omega > self._tq_top:
            return 0.0
        if omega <= 0.0:
            return throttle * self._tq[0]
        k = int(omega * self._tq_scale)
        if k > self._tq_last:
            k = self._tq_last
        g = self._tq_grid
        if omega < g[k]:
            k -= 1
        elif omega > g[k + 1]:
            k += 1
        return throttle * (self._tq_slope[k] * (omega - g[k]) + self._tq[k])

    def road_load(self, v, case):
        """Road load, N (:meth:`VehicleModel.road_load` of the case)."""
        if v < 0.0:
            v = 0.0
        rolling, constant = self._cases[case]
        return (rolling * math.tanh(v / ROLLING_SMOOTHING) + self._track * v
                + self._aero * v * v + constant)


class ModelPieces:
    """The same interface as :class:`FastPieces`, evaluated by the vectorised CvtModel and
    Model methods (the modular reference path; slow)."""

    def __init__(self, built, cases):
        self.model = model = built.cvt
        self.built = built
        self.cases = list(cases)
        self.thrust_model = model.thrust_model
        self._tables = (model.primary_radius, model.secondary_radius, model.flyweight_inertia)

    def at(self, s):
        m = self.model
        r_p, r_s, th_p, th_s, x_s, _ = (float(v) for v in m.geometry_at(s))
        t = m.travel
        k = int(np.clip(np.searchsorted(t, s, side="right") - 1, 0, t.size - 2))
        slopes = [float((a[k + 1] - a[k]) / (t[k + 1] - t[k])) for a in self._tables]
        return (r_p, r_s, th_p, th_s, x_s, float(m.at(m.flyweight_coefficient, s)),
                float(m.at(m.spring_force, s)), float(m.at(m.flyweight_inertia, s)), *slopes)

    def available(self, omega, s, geo):
        return float(self.model.primary_available(omega, s))

    def secondary_clamp(self, secondary_torque, s, direction, geo):
        return float(self.model.secondary_clamp(secondary_torque, s, direction))

    def required(self, torque, omega, s, direction, geo):
        return float(self.model.sheave_force_required(torque, omega, s, direction))

    def required_linear(self, omega, s, direction, geo):
        return None

    def engine_torque(self, omega, throttle):
        return float(self.built.engine.open_torque(omega, throttle))

    def road_load(self, v, case):
        return float(self.built.road_load(np.asarray(v), self.cases[case]))
