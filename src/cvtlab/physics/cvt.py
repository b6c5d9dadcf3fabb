"""The CVT as the solvers see it: tables over primary sheave travel, and the force balance.

:class:`CvtModel` is built once per setup (:func:`build_cvt_model`). It holds, on a grid
of primary travel ``s`` between the two ratio stops, the belt geometry (pitch radii, wraps,
ratio, secondary travel) and the primary's flyweight coefficient ``C(s) = F_fw / omega^2``
and spring force, and it evaluates at any ``(omega, s)`` — vectorised:

* available primary clamp ``F_avail = C(s) omega^2 - F_spring(s)`` (thesis eq 14, with the
  flyweight force from the energy method, docs/physics.md, "Primary");
* the secondary clamp from the helix law at the secondary travel ``x_s(s)``;
* the belt closure (:mod:`cvtlab.physics.belt`): tensions set by whichever sheave is not
  against a stop, the primary clamp the belt needs, capacities and slip margin.

The quasi-static balance of the primary sheave is ``F_avail(omega, s) = F_p,req(tau_p,
omega, s)``; its residual is :meth:`CvtModel.residual`. Travel tables are interpolated
linearly on 801 nodes (the geometry's second derivative makes that error < 1e-9 relative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cvtlab import geometry
from cvtlab.errors import SetupError
from cvtlab.parts.helix import HelixProfile, secondary_clamp_force
from cvtlab.physics import belt as belt_closure


@dataclass(frozen=True)
class BeltState:
    """Belt closure at solved points (arrays, SI)."""

    primary_available: np.ndarray  #: F_fw - F_spring, N
    primary_required: np.ndarray  #: clamp the belt needs at the primary, N
    secondary_clamp: np.ndarray  #: helix + spring clamp, N
    tight_tension: np.ndarray  #: T1, N
    slack_tension: np.ndarray  #: T2, N
    centrifugal_tension: np.ndarray  #: m' v^2, N
    active_arc: np.ndarray  #: rad
    slip_margin: np.ndarray  #: 1 - alpha / min(wrap): 1 no load, 0 at gross slip
    primary_capacity: np.ndarray  #: 2 mu r_p F_avail / cos(beta), N m
    secondary_capacity: np.ndarray  #: 2 mu r_s F_s / cos(beta), N m
    secondary_slips: np.ndarray  #: the secondary's clamp cannot hold the pull (creep theory)


@dataclass(frozen=True)
class CvtModel:
    """Tables over primary travel plus the parameters of the force laws (SI floats).

    Build with :func:`build_cvt_model`. ``travel`` runs from the low-ratio stop
    (``travel[0]``, where the primary sheave first clamps the belt) to the high-ratio stop.
    """

    travel: np.ndarray
    primary_radius: np.ndarray
    secondary_radius: np.ndarray
    primary_wrap: np.ndarray
    secondary_wrap: np.ndarray
    secondary_travel: np.ndarray
    flyweight_coefficient: np.ndarray
    flyweight_inertia: np.ndarray
    spring_force: np.ndarray
    primary_half_angle: float
    secondary_half_angle: float
    belt_friction: float
    belt_mass_per_length: float
    helix: HelixProfile
    helix_radius: float
    torque_share: float
    torsion_rate: float
    torsion_preload: float
    secondary_spring_rate: float
    secondary_spring_preload: float
    helix_friction: float
    low_limited_by: str
    high_limited_by: str
    thrust_model: str = "creep"
    sheave_friction: float = 0.0
    deadzone_coefficient: np.ndarray = field(default_factory=lambda: np.zeros(0))
    deadzone_spring: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ratio: np.ndarray = field(init=False)
    #: the tables the force balance reads, one row each (:meth:`tables_at`), and the slopes
    #: of their segments (a last zero column for the high stop)
    tables: np.ndarray = field(init=False, repr=False, compare=False)
    slopes: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "ratio", self.secondary_radius / self.primary_radius)
        tables = np.stack([self.primary_radius, self.secondary_radius, self.primary_wrap,
                           self.secondary_wrap, self.secondary_travel,
                           self.flyweight_coefficient, self.spring_force])
        slopes = np.zeros(tables.shape)
        slopes[:, :-1] = np.diff(tables, axis=1) / np.diff(self.travel)
        object.__setattr__(self, "tables", tables)
        object.__setattr__(self, "slopes", slopes)

    @property
    def low_travel(self) -> float:
        return float(self.travel[0])

    @property
    def high_travel(self) -> float:
        return float(self.travel[-1])

    def at(self, table, s):
        """A table over travel (one of this model's arrays) at travel ``s``, linear."""
        return np.interp(s, self.travel, table)

    def tables_at(self, s):
        """``(r_p, r_s, theta_p, theta_s, x_s, C, F_spring)`` at travel ``s``, one search for
        all seven: bit for bit :meth:`at` of each (:func:`numpy.interp`'s formula on the
        segment its search finds; the end values outside the stops)."""
        x = np.maximum(np.asarray(s, dtype=float), self.travel[0])  # NaN stays NaN
        j = np.searchsorted(self.travel, x, side="right") - 1
        return self.slopes[:, j] * (x - self.travel[j]) + self.tables[:, j]

    def geometry_at(self, s):
        """(r_p, r_s, theta_p, theta_s, x_s, ratio) at primary travel ``s``."""
        r_p, r_s, th_p, th_s, x_s = self.tables_at(s)[:5]
        return r_p, r_s, th_p, th_s, x_s, r_s / r_p

    def ratio_at(self, s):
        return self.at(self.secondary_radius, s) / self.at(self.primary_radius, s)

    def primary_available(self, omega, s):
        """Flyweight force minus pressure-spring force, N (thesis eq 14)."""
        return (self.at(self.flyweight_coefficient, s) * np.square(omega)
                - self.at(self.spring_force, s))

    def closing_speed(self) -> float:
        """Primary speed (rad/s) at which an open clutch closes across its dead zone.

        Open at rest, the moving sheave must cross the dead zone ``0..s_low`` before it
        touches the belt; the flyweights move it only where their force beats the spring
        all the way, ``omega^2 >= max over the dead zone of F_spring(s) / C(s)``. Where that
        ratio falls along the dead zone (a ramp that steepens) the sheave then snaps onto the
        belt with a clamp of ``C(s_low) omega^2 - F_spring(s_low)``: the "grab" of a Baja or
        snowmobile clutch. It opens again only when that clamp is gone (the engagement of
        docs/physics.md, ``F_fw = F_spring`` at the dead zone), a lower speed. Without a dead zone
        (or a ramp that flattens across it) this is that engagement speed.
        """
        at_stop = self.spring_force[0] / self.flyweight_coefficient[0]
        if self.deadzone_coefficient.size == 0:
            return float(math.sqrt(at_stop))
        crossing = self.deadzone_spring / self.deadzone_coefficient
        return float(math.sqrt(max(float(np.max(crossing)), at_stop)))

    def flyweight_speed_for_clamp(self, clamp, s):
        """Primary speed (rad/s) at which the available clamp equals ``clamp``."""
        return np.sqrt((clamp + self.at(self.spring_force, s))
                       / self.at(self.flyweight_coefficient, s))

    def secondary_clamp(self, secondary_torque, s, direction=1.0):
        """Helix + torsion + axial spring clamp at the secondary, N."""
        x_s = self.at(self.secondary_travel, s)
        return secondary_clamp_force(
            np.maximum(secondary_torque, 0.0), x_s, helix=self.helix,
            helix_radius=self.helix_radius, torque_share=self.torque_share,
            torsion_rate=self.torsion_rate, torsion_preload=self.torsion_preload,
            spring_rate=self.secondary_spring_rate, spring_preload=self.secondary_spring_preload,
            helix_friction=self.helix_friction, direction=direction)

    def primary_required(self, primary_torque, omega, s, direction=1.0):
        """Clamp (N) the primary needs so that the belt, tensioned by the secondary, holds.

        Closure (3) then (2) of :mod:`cvtlab.physics.belt` (Euler/capstan creep).
        """
        return self._required(self.tables_at(s), primary_torque, omega, direction)

    def _required(self, tables, primary_torque, omega, direction):
        """:meth:`primary_required` on the rows of :meth:`tables_at`."""
        r_p, r_s, th_p, th_s, x_s = tables[:5]
        ratio = r_s / r_p
        torque = np.maximum(primary_torque, 0.0)
        f_s = secondary_clamp_force(
            np.maximum(torque * ratio, 0.0), x_s, helix=self.helix,
            helix_radius=self.helix_radius, torque_share=self.torque_share,
            torsion_rate=self.torsion_rate, torsion_preload=self.torsion_preload,
            spring_rate=self.secondary_spring_rate, spring_preload=self.secondary_spring_preload,
            helix_friction=self.helix_friction, direction=direction)
        if self.thrust_model == "uniform":
            return uniform_primary_clamp(f_s, th_p, th_s, self.primary_half_angle,
                                          self.secondary_half_angle)
        tc = self.belt_mass_per_length * np.square(omega * r_p)
        state = belt_closure.solve_tensions(f_s, torque / r_p, th_s, self.secondary_half_angle,
                                            self.belt_friction, tc)
        return belt_closure.primary_clamp_required(
            state.tight_tension, state.slack_tension, state.active_arc, th_p,
            self.primary_half_angle, self.belt_friction, tc)

    def sheave_force_required(self, primary_torque, omega, s, direction=1.0):
        """Force (N) the flyweights and spring must put on the moving sheave to move it in
        ``direction``: the clamp the belt needs plus the sheave's sliding friction.

        The friction opposes the motion: it takes from the flyweights when closing the
        sheave (upshift, ``direction`` +1) and from the belt when opening it (backshift, -1).
        """
        return (self.primary_required(primary_torque, omega, s, direction)
                + direction * self.sheave_friction)

    def residual(self, omega, s, primary_torque, direction=1.0):
        """Primary sheave force balance, N: available minus required (0 = equilibrium),
        :meth:`primary_available` - :meth:`sheave_force_required`."""
        tables = self.tables_at(s)
        available = tables[5] * np.square(omega) - tables[6]  # primary_available
        return available - (self._required(tables, primary_torque, omega, direction)
                            + direction * self.sheave_friction)

    def primary_capacity(self, omega, s):
        """Torque (N m) the primary clamp can hold at gross slip: 2 mu r_p F / cos(beta)."""
        r_p = self.at(self.primary_radius, s)
        clamp = np.maximum(self.primary_available(omega, s), 0.0)
        return belt_closure.torque_capacity(r_p, clamp, self.belt_friction,
                                            self.primary_half_angle)

    def belt_state(self, primary_torque, omega, s, direction=1.0, *, tension_from=None):
        """Full belt closure at points; ``tension_from`` per point: 'secondary' (default,
        secondary sheave free), or 'primary' (secondary against its closed/open stop: the
        primary's available clamp sets the tension).

        The tension split (T1, T2, the active arc and the slip margin) always comes from
        creep theory (:func:`cvtlab.physics.belt.solve_tensions`) at the clamp that sets the
        level: it is physical for every clamp (T2 >= T_c) and says where the clamp cannot
        hold the pull (``secondary_slips``). The ``uniform`` closure sets only the primary
        thrust it needs (F_p / theta_p = F_s / theta_s, tan-weighted): a wedge balance
        with no friction in it has no tension split of its own."""
        omega, s, torque = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (
            omega, s, np.maximum(primary_torque, 0.0))))
        r_p, r_s, th_p, th_s, x_s, coefficient, spring = self.tables_at(s)
        ratio = r_s / r_p
        tc = self.belt_mass_per_length * np.square(omega * r_p)
        f_s = secondary_clamp_force(
            np.maximum(torque * ratio, 0.0), x_s, helix=self.helix,
            helix_radius=self.helix_radius, torque_share=self.torque_share,
            torsion_rate=self.torsion_rate, torsion_preload=self.torsion_preload,
            spring_rate=self.secondary_spring_rate, spring_preload=self.secondary_spring_preload,
            helix_friction=self.helix_friction, direction=direction)
        available = coefficient * np.square(omega) - spring  # primary_available
        by_secondary = belt_closure.solve_tensions(f_s, torque / r_p, th_s,
                                                   self.secondary_half_angle,
                                                   self.belt_friction, tc)
        use_primary = (np.zeros(s.shape, bool) if tension_from is None
                       else np.broadcast_to(np.asarray(tension_from) == "primary", s.shape))
        t1, t2, alpha = (np.array(np.broadcast_to(value, s.shape), dtype=float) for value in (
            by_secondary.tight_tension, by_secondary.slack_tension, by_secondary.active_arc))
        if np.any(use_primary):  # solved only where it is used: it bisects 60 times
            k = use_primary
            by_primary = _tensions_from_primary(np.maximum(available[k], 0.0),
                                                torque[k] / r_p[k], th_p[k],
                                                self.primary_half_angle, self.belt_friction,
                                                tc[k])
            t1[k], t2[k], alpha[k] = (by_primary.tight_tension, by_primary.slack_tension,
                                      by_primary.active_arc)
        if self.thrust_model == "uniform":
            required = uniform_primary_clamp(f_s, th_p, th_s, self.primary_half_angle,
                                              self.secondary_half_angle)
        else:
            required = belt_closure.primary_clamp_required(t1, t2, alpha, th_p,
                                                           self.primary_half_angle,
                                                           self.belt_friction, tc)
        cap = 2.0 * self.belt_friction / math.cos(self.primary_half_angle)
        return BeltState(
            primary_available=available, primary_required=required, secondary_clamp=f_s,
            tight_tension=t1, slack_tension=t2, centrifugal_tension=tc, active_arc=alpha,
            slip_margin=1.0 - alpha / np.minimum(th_p, th_s),
            primary_capacity=cap * r_p * np.maximum(available, 0.0),
            secondary_capacity=2.0 * self.belt_friction / math.cos(self.secondary_half_angle)
            * r_s * f_s,
            secondary_slips=np.where(use_primary, False, by_secondary.secondary_slips))


def uniform_primary_clamp(secondary_clamp, primary_wrap, secondary_wrap, primary_half_angle,
                           secondary_half_angle):
    """Uniform-tension thrust balance: F_p tan(beta_p) / theta_p = F_s tan(beta_s) / theta_s
    (docs/physics.md, the no-load closure, applied under load too: the thrust each sheave needs
    per radian of wrap is the same, whatever the torque)."""
    return (secondary_clamp * math.tan(secondary_half_angle) / secondary_wrap * primary_wrap
            / math.tan(primary_half_angle))


def _tensions_from_primary(primary_clamp, tension_difference, primary_wrap, half_angle,
                           friction, centrifugal):
    """Tensions when the primary clamp sets the level (the secondary rests on a stop).

    Closure (2) solved for T2: on the primary the idle arc carries T1, so
    2 tan(beta) F_p = (T1 - Tc)(theta_p - alpha) + dT/mu'. Mirror of closure (3) with
    u' = T1 - Tc: (u' - dT) e^{mu' alpha} = u'... solved for alpha by the vectorised
    bracketed root finder (:func:`cvtlab.roots.solve_bracketed`) to 4e-16 of
    alpha, on the points that neither slip nor carry no load.
    """
    from cvtlab.roots import solve_bracketed

    mu_eff = belt_closure.effective_friction(friction, half_angle)
    S = 2.0 * math.tan(half_angle) * np.asarray(primary_clamp, dtype=float)
    D = np.asarray(tension_difference, dtype=float)
    theta = np.asarray(primary_wrap, dtype=float)
    S, D, theta = (np.broadcast_to(v, np.broadcast_shapes(S.shape, D.shape, theta.shape))
                   for v in (S, D, theta))
    slips = S * mu_eff < D
    alpha = np.where(slips, theta, 0.0)
    solve = (D > 0) & ~slips
    if np.any(solve):
        S_k, D_k, theta_k = S[solve], D[solve], theta[solve]

        def excess(a, k):
            # thrust minus S, with T1 - Tc = dT e^{x}/(e^{x}-1) at x = mu' alpha: falls from
            # +inf at alpha -> 0 to dT/mu' - S <= 0 at alpha = theta
            x = mu_eff * a
            return (D_k[k] * np.exp(x) / np.expm1(x) * (theta_k[k] - a) + D_k[k] / mu_eff
                    - S_k[k])

        alpha[solve] = solve_bracketed(excess, np.zeros(S_k.shape), theta_k,
                                       f_low=np.full(S_k.shape, np.inf),
                                       f_high=D_k / mu_eff - S_k, xtol=4e-16,
                                       indexed=True)
    x = mu_eff * alpha
    with np.errstate(divide="ignore", invalid="ignore"):
        u1 = np.where(x > 0, D * np.exp(x) / np.expm1(x), S / np.maximum(theta, 1e-300))
    t1 = centrifugal + u1
    return belt_closure.TensionState(t1, t1 - D, alpha, slips)


def build_cvt_model(setup, points: int = 801, thrust_model: str | None = None) -> CvtModel:
    """Tabulate a setup's CVT over primary travel between its ratio stops (``thrust_model``
    overrides the belt's closure)."""
    primary, secondary = setup.primary, setup.secondary
    rr = setup.ratio_range
    tan_p = math.tan(primary.sheave_half_angle)
    tan_s = math.tan(secondary.sheave_half_angle)
    s_low = primary.deadzone + 2.0 * tan_p * (rr.low_primary_radius - primary.min_pitch_radius)
    s_high = primary.deadzone + 2.0 * tan_p * (rr.high_primary_radius - primary.min_pitch_radius)
    travel = np.linspace(s_low, s_high, points)
    r_p = geometry.radius_from_travel(travel, primary.min_pitch_radius,
                                      primary.sheave_half_angle, primary.deadzone)
    r_p = np.clip(r_p, rr.low_primary_radius, rr.high_primary_radius)
    r_s = geometry.secondary_radius(setup.belt.length, setup.layout.center_distance, r_p)
    r_s = np.clip(r_s, min(rr.low_secondary_radius, rr.high_secondary_radius),
                  max(rr.low_secondary_radius, rr.high_secondary_radius))
    th_p, th_s = geometry.wrap_angles(r_p, r_s, setup.layout.center_distance)
    flyweights = primary.flyweights()
    deadzone = np.linspace(0.0, primary.deadzone, 41) if primary.deadzone > 0 else np.zeros(0)
    dz_coefficient = np.asarray(flyweights.coefficient(deadzone), float)
    if np.any(dz_coefficient <= 0.0):
        raise SetupError("the flyweights push no sheave force somewhere in the dead zone, so "
                         "the clutch could never close", key="primary.deadzone",
                         value=primary.deadzone)
    at_low_stop = float(flyweights.coefficient(travel[0]))
    if not at_low_stop > 0.0:
        raise SetupError(
            f"the flyweights push the sheave open at the low-ratio stop (force coefficient "
            f"F/omega^2 = {at_low_stop * 1e3:.3g} g*m <= 0: the c.g. or the cam face leans "
            "the wrong way), so the clutch could never engage; check "
            "primary.flyweight_cg_angle and the ramp", key="primary.flyweight_cg_angle",
            value=f"{math.degrees(primary.flyweight_cg_angle):.4g} deg")
    return CvtModel(
        deadzone_coefficient=dz_coefficient,
        deadzone_spring=np.asarray(primary.spring_force(deadzone), float),
        travel=travel, primary_radius=r_p, secondary_radius=r_s, primary_wrap=th_p,
        secondary_wrap=th_s, secondary_travel=2.0 * tan_s * (secondary.max_pitch_radius - r_s),
        flyweight_coefficient=flyweights.coefficient(travel),
        flyweight_inertia=flyweights.total_inertia(travel),
        spring_force=primary.spring_force(travel),
        primary_half_angle=primary.sheave_half_angle,
        secondary_half_angle=secondary.sheave_half_angle,
        belt_friction=setup.belt.friction, belt_mass_per_length=setup.belt.mass_per_length,
        helix=secondary.helix_profile(), helix_radius=secondary.helix_radius,
        torque_share=secondary.torque_share, torsion_rate=secondary.torsion_rate,
        torsion_preload=secondary.torsion_preload, secondary_spring_rate=secondary.spring_rate,
        secondary_spring_preload=secondary.spring_preload,
        helix_friction=secondary.helix_friction, low_limited_by=rr.low_limited_by,
        high_limited_by=rr.high_limited_by,
        thrust_model=thrust_model or setup.belt.thrust_model,
        sheave_friction=primary.sheave_friction)
