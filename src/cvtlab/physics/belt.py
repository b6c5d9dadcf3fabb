"""Belt tension and sheave clamp: the quasi-static closure of a rubber V-belt CVT.

Plain SI (N, m, rad, N*m, kg/m, m/s); inputs broadcast with numpy, scalars in give
``float`` (or ``bool``) out. Nothing loops over points: :func:`solve_tensions` takes at most
six vectorised, safeguarded Halley steps, so a shift-curve solver can close thousands of
points per call.

Derivation (docs/physics.md, "Belt closure"; the creep theory of Reynolds and Grashof,
e.g. K. L. Johnson, *Contact Mechanics*, 1985; the V-belt form of the capstan equation in
Shigley's *Mechanical Engineering Design*, flexible elements). A belt element on a sheave of
pitch radius ``r`` spans ``dphi``, carries tension ``T(phi)`` and moves at ``v``; each of the
two flanks (half-angle ``beta`` from the radial plane) pushes on it with ``n dphi`` normal to
the flank. With friction along the belt only (creep theory):

* radial: ``(T - T_c) dphi = 2 n sin(beta) dphi`` with ``T_c = m' v^2``;
* axial thrust on one sheave: ``dF = n cos(beta) dphi``, so
  ``F = (1 / (2 tan beta)) int_wrap (T - T_c) dphi``                              (1)
* along the belt where it creeps: ``dT = +/- 2 mu n dphi = +/- mu' (T - T_c) dphi``,
  ``mu' = mu / sin(beta)``, so ``(T1 - T_c) / (T2 - T_c) = exp(mu' alpha)`` over an active
  arc ``alpha``: the same on both sheaves, since both see the same ``T1``, ``T2``, ``mu'``.

In the active arc ``int (T - T_c) dphi = int dT / mu' = (T1 - T2) / mu'``. The rest of the
wrap (the idle, adhesion arc) sits where the belt *enters* the sheave and keeps the entry
tension. The primary (driver) pulls the belt in from the tight span, the secondary (driven)
takes it from the slack span, so

* ``2 tan(beta) F_p = (T1 - T_c)(theta_p - alpha) + (T1 - T2) / mu'``               (2)
* ``2 tan(beta) F_s = (T2 - T_c)(theta_s - alpha) + (T1 - T2) / mu'``               (3)

``tests/test_belt_closure.py`` checks (2) and (3) against a numerical integration of the
element equations above (idle arc at the entry, exponential creep arc at the exit). No load
(``T1 = T2``, ``alpha = 0``) gives ``F_p / theta_p = F_s / theta_s``. At ``alpha = theta``
the idle term vanishes and (2)/(3) give the gross-slip torque ``2 mu r F / cos(beta)``
(:func:`torque_capacity`). Drive only (``T1 >= T2``): overrun (engine braking) swaps the
roles of the sheaves and is not modelled here.

Consequence worth knowing: at a fixed secondary clamp, ``F_p / F_s`` rises with torque from
``theta_p / theta_s`` to a maximum near half the usable active arc and then falls again; with
equal wraps it is back to exactly 1 at gross slip, where both sheaves need
``(T1 - T2) / (2 mu' tan beta)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from cvtlab.errors import SetupError

__all__ = ["BeltClosure", "TensionState", "centrifugal_tension", "closure",
           "effective_friction", "primary_clamp_required", "slip_margin", "solve_tensions",
           "thrust_from_tension", "torque_capacity"]

_STEPS = 6  # Halley steps; 4 reach 1e-15 for mu' theta_s <= 25 (tests check the residual)
_STEP_TOL = 1e-7  # relative step after which the (cubic) error is far below 1e-15


def _arrays(*args):
    """Float arrays of ``args`` and whether all of them were scalars."""
    return all(np.ndim(a) == 0 for a in args), [np.asarray(a, dtype=float) for a in args]


def _out(x, scalar):
    if not scalar:
        return x
    return bool(x) if np.asarray(x).dtype == bool else float(x)


def _check(ok, message, key, value):
    """Raise :class:`SetupError` naming ``key`` and the first ``value`` where ``ok`` fails."""
    ok = np.asarray(ok)
    if ok.all():
        return
    idx = tuple(int(i[0]) for i in np.nonzero(~ok)) if ok.ndim else ()
    raise SetupError(message, key=key, value=float(np.broadcast_to(value, ok.shape)[idx]))


def _check_pulley(half_angle, friction=None, wrap=None, centrifugal=None):
    _check((half_angle > 0.0) & (half_angle < np.pi / 2), "sheave half-angle must be in "
           "(0, 90) deg (rad)", "half_angle", half_angle)
    if friction is not None:
        _check(friction > 0.0, "belt friction must be > 0", "friction", friction)
    if wrap is not None:
        _check((wrap > 0.0) & (wrap < 2 * np.pi), "wrap angle must be in (0, 2 pi) rad",
               "wrap", wrap)
    if centrifugal is not None:
        _check(centrifugal >= 0.0, "centrifugal tension must be >= 0 (N)", "centrifugal",
               centrifugal)


def effective_friction(friction, half_angle):
    """Wedge-effective friction of a V-belt, ``mu' = mu / sin(beta)`` (dimensionless)."""
    scalar, (mu, b) = _arrays(friction, half_angle)
    return _out(mu / np.sin(b), scalar)


def centrifugal_tension(mass_per_length, belt_speed):
    """Centrifugal tension ``T_c = m' v^2`` (N): the part of the tension that presses nothing.

    Parameters
    ----------
    mass_per_length : float or array_like
        m', kg/m (``Belt.mass_per_length``).
    belt_speed : float or array_like
        Pitch-line speed v, m/s (``omega_p r_p``).
    """
    scalar, (m, v) = _arrays(mass_per_length, belt_speed)
    _check(m >= 0.0, "belt mass per length must be >= 0 (kg/m)", "mass_per_length", m)
    return _out(m * v * v, scalar)


def _thrust(idle, wrap, tan_b, mu_eff, tc, arc, diff):
    return ((idle - tc) * (wrap - arc) + diff / mu_eff) / (2.0 * tan_b)


def thrust_from_tension(idle_tension, wrap, half_angle, centrifugal=0.0, *, active_arc=0.0,
                        tension_difference=0.0, friction=None):
    """Axial thrust of one sheave from the belt tension along its wrap, N.

    Implements (1) of the module docstring, ``F = int_wrap (T - T_c) dphi / (2 tan beta)``,
    in the closed form of the creep closure: an idle arc ``theta - alpha`` at constant
    ``idle_tension`` and an active arc ``alpha`` where the tension changes exponentially by
    ``tension_difference``: ``2 tan(beta) F = (T_idle - T_c)(theta - alpha) + dT / mu'``.
    With the defaults (no load) it is ``F = (T - T_c) theta / (2 tan beta)``.

    Parameters
    ----------
    idle_tension : float or array_like
        Tension in the idle arc, N: the tight tension on the driver (primary), the slack
        tension on the driven (secondary).
    wrap : float or array_like
        Wrap angle theta of the belt on this sheave, rad.
    half_angle : float or array_like
        Sheave face half-angle beta, rad.
    centrifugal : float or array_like, optional
        T_c, N (:func:`centrifugal_tension`).
    active_arc : float or array_like, optional
        alpha, rad, ``0 <= alpha <= theta``.
    tension_difference : float or array_like, optional
        ``T1 - T2 >= 0`` across the active arc, N.
    friction : float or array_like, optional
        Belt-on-sheave friction mu; needed when ``tension_difference`` is not 0.
    """
    scalar, (t, th, b, tc, a, d) = _arrays(idle_tension, wrap, half_angle, centrifugal,
                                           active_arc, tension_difference)
    _check_pulley(b, wrap=th, centrifugal=tc)
    _check((a >= 0.0) & (a <= th), "active arc must be in [0, wrap] (rad)", "active_arc", a)
    _check(d >= 0.0, "tension difference must be >= 0 (N)", "tension_difference", d)
    if friction is None:
        _check(d == 0.0, "a tension difference needs the belt friction", "friction", d)
        mu_eff = np.inf
    else:
        mu = np.asarray(friction, dtype=float)
        _check_pulley(b, friction=mu)
        mu_eff = effective_friction(mu, b)
    return _out(_thrust(t, th, np.tan(b), mu_eff, tc, a, d), scalar)


class TensionState(NamedTuple):
    """Belt state set by the secondary clamp (:func:`solve_tensions`)."""

    tight_tension: float | np.ndarray
    """T1, N: the span the primary pulls in (secondary to primary)."""
    slack_tension: float | np.ndarray
    """T2, N."""
    active_arc: float | np.ndarray
    """alpha, rad: the arc where the tension changes, the same on both sheaves."""
    secondary_slips: bool | np.ndarray
    """The clamp cannot hold the demanded tension difference even with alpha = theta_s."""


def _solve(S, D, theta, mu_eff):
    """Core of :func:`solve_tensions` on validated arrays; ``S = 2 tan(beta) F_s``."""
    Th = mu_eff * theta  # the nondimensional wrap; x = mu' alpha lies in [0, Th]
    slips = mu_eff * S < D
    easy = (D == 0.0) | slips
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = np.where(easy, 1.0, np.minimum((mu_eff * S - D) / D, 1e300))  # >= 0, finite
        # Residual J(x) = q expm1(x) - (Th - x): increasing and convex on [0, Th], so Newton
        # from any x0 with J(x0) >= 0 falls monotonically onto the root; Halley's step is
        # capped at twice Newton's. Two such x0, from expm1(x) >= x + x^2/2 and from
        # Th - x <= Th; take the smaller.
        p = 1.0 + q
        x = np.minimum(2.0 * Th / (p * (1.0 + np.sqrt(1.0 + 2.0 * Th * (q / p) / p))),
                       np.log1p(Th / q))
    for _ in range(_STEPS):
        em = np.expm1(x)
        f = q * em - (Th - x)
        d1 = q * em + (q + 1.0)  # J' >= 1
        # Halley (J'' = q e^x), the step capped at twice Newton's
        step = f / np.maximum(d1 - 0.5 * f * (d1 - 1.0) / d1, 0.5 * d1)
        x = np.minimum(np.maximum(x - step, 0.0), Th)  # safeguard: stay in [0, Th]
        if (np.abs(step) <= _STEP_TOL * x).all():
            break
    x = np.where(slips, Th, np.where(D == 0.0, 0.0, x))
    diff = np.where(slips, mu_eff * S, D)  # slipping: the most the clamp can hold
    alpha = np.where(slips, theta, x / mu_eff)
    with np.errstate(divide="ignore", invalid="ignore"):
        # T2 - T_c: from (3) itself at light load (dT / mu' <= S / 2, alpha <= theta / 2, no
        # cancellation; S / theta at no load), else dT / expm1(mu' alpha)
        u = np.where((q >= 1.0) & ~slips, (S - diff / mu_eff) / (theta - alpha),
                     diff / np.expm1(x))
    return u, diff, alpha, slips


def solve_tensions(secondary_clamp, tension_difference, secondary_wrap, half_angle, friction,
                   centrifugal=0.0):
    """Belt tensions and active arc from the secondary clamp and the transmitted pull.

    Closure (3) of the module docstring: ``2 tan(beta) F_s = (T2 - T_c)(theta_s - alpha) +
    (T1 - T2) / mu'`` with ``T1 - T2`` given and ``(T1 - T_c) / (T2 - T_c) = exp(mu'
    alpha)``. The secondary clamp sets the tension level: the right side rises monotonically
    with ``T2`` (equivalently falls with ``alpha``). In ``x = mu' alpha`` the residual
    ``J(x) = q expm1(x) - (mu' theta_s - x)``, ``q = mu' 2 tan(beta) F_s / (T1 - T2) - 1``,
    is increasing and convex; it is solved by at most 6 vectorised, safeguarded Halley steps
    (each capped at twice the Newton step, kept inside ``[0, mu' theta_s]``) from a start
    that provably lies above the root. 4 steps reach ~1e-15 relative for
    ``mu' theta_s <= 25``, far past real belts (~5 for mu = 0.3, beta = 13 deg).

    Parameters
    ----------
    secondary_clamp : float or array_like
        F_s >= 0, axial clamp of the secondary on the belt, N
        (:func:`cvtlab.parts.helix.secondary_clamp_force`).
    tension_difference : float or array_like
        T1 - T2 >= 0 the belt must carry, N: ``tau_p / r_p = tau_s / r_s``.
    secondary_wrap : float or array_like
        theta_s, rad.
    half_angle : float or array_like
        beta, rad.
    friction : float or array_like
        mu, belt on sheave.
    centrifugal : float or array_like, optional
        T_c, N.

    Returns
    -------
    TensionState
        ``tight_tension``, ``slack_tension``, ``active_arc``, ``secondary_slips``. When the
        secondary slips (``F_s < (T1 - T2) / (2 mu' tan beta)``) they are the limiting
        state: ``alpha = theta_s`` and ``T1 - T2 = 2 mu' tan(beta) F_s``, the most the clamp
        holds, so the returned difference is then *less* than the demand.
    """
    scalar, (F, D, th, b, mu, tc) = _arrays(secondary_clamp, tension_difference,
                                            secondary_wrap, half_angle, friction, centrifugal)
    _check_pulley(b, mu, th, tc)
    _check(F >= 0.0, "secondary clamp must be >= 0 (N)", "secondary_clamp", F)
    _check(D >= 0.0, "tension difference must be >= 0 (N); overrun is not modelled",
           "tension_difference", D)
    u, diff, alpha, slips = _solve(2.0 * np.tan(b) * F, D, th, effective_friction(mu, b))
    values = np.broadcast_arrays(tc + u + diff, tc + u, alpha, slips)
    return TensionState(*(_out(v, scalar) for v in values))


def _primary_clamp(t1, t2, alpha, theta_p, tan_b, mu_eff, tc):
    return _thrust(t1, theta_p, tan_b, mu_eff, tc, np.minimum(alpha, theta_p), t1 - t2)


def primary_clamp_required(tight_tension, slack_tension, active_arc, primary_wrap, half_angle,
                           friction, centrifugal=0.0):
    """Primary clamp that holds the belt state, N: closure (2) of the module docstring.

    ``2 tan(beta) F_p = (T1 - T_c)(theta_p - alpha) + (T1 - T2) / mu'``: the primary's idle
    arc carries the tight tension. If ``alpha > theta_p`` the primary cannot hold the tension
    ratio at any clamp (it slips); the value is then the gross-slip clamp
    ``(T1 - T2) / (2 mu' tan beta)`` (alpha clipped to theta_p).

    Parameters
    ----------
    tight_tension, slack_tension : float or array_like
        T1 >= T2, N (:func:`solve_tensions`).
    active_arc : float or array_like
        alpha, rad.
    primary_wrap : float or array_like
        theta_p, rad.
    half_angle, friction : float or array_like
        beta (rad) and mu.
    centrifugal : float or array_like, optional
        T_c, N.
    """
    scalar, (t1, t2, a, th, b, mu, tc) = _arrays(tight_tension, slack_tension, active_arc,
                                                 primary_wrap, half_angle, friction,
                                                 centrifugal)
    _check_pulley(b, mu, th, tc)
    _check(t1 >= t2, "tight tension must be >= slack tension (N)", "tight_tension", t1)
    _check(a >= 0.0, "active arc must be >= 0 (rad)", "active_arc", a)
    return _out(_primary_clamp(t1, t2, a, th, np.tan(b), effective_friction(mu, b), tc),
                scalar)


def torque_capacity(radius, clamp, friction, half_angle):
    """Gross-slip torque of a sheave, ``2 mu r F / cos(beta)``, N*m (docs/physics.md, "Capacity").

    Closure (2)/(3) at ``alpha = theta``: the idle term vanishes and
    ``T1 - T2 = 2 mu' tan(beta) F = 2 mu F / cos(beta)``, independent of the wrap and of
    T_c. The secondary's clamp grows with its torque through the helix (self-energising);
    this is the capacity at a *given* clamp.
    """
    scalar, (r, F, mu, b) = _arrays(radius, clamp, friction, half_angle)
    _check_pulley(b, mu)
    return _out(2.0 * mu * r * F / np.cos(b), scalar)


def slip_margin(active_arc, primary_wrap, secondary_wrap):
    """``1 - alpha / min(theta_p, theta_s)``: 1 = no load, 0 = gross slip, < 0 slipping.

    The active arc is common to both sheaves, so the smaller wrap slips first (the primary
    in low ratio, the secondary in overdrive).
    """
    scalar, (a, tp, ts) = _arrays(active_arc, primary_wrap, secondary_wrap)
    return _out(1.0 - a / np.minimum(tp, ts), scalar)


@dataclass(frozen=True)
class BeltClosure:
    """Everything the closure gives at each point (:func:`closure`); SI, arrays or floats."""

    centrifugal_tension: float | np.ndarray  #: T_c = m' v^2, N
    tight_tension: float | np.ndarray  #: T1, N
    slack_tension: float | np.ndarray  #: T2, N
    active_arc: float | np.ndarray  #: alpha, rad
    primary_clamp: float | np.ndarray  #: F_p the primary needs to hold this state, N
    secondary_clamp: float | np.ndarray  #: F_s given, N
    primary_capacity: float | np.ndarray  #: 2 mu r_p F_p / cos(beta), N*m
    secondary_capacity: float | np.ndarray  #: 2 mu r_s F_s / cos(beta), N*m
    transmitted_torque: float | np.ndarray  #: (T1 - T2) r_p, N*m (< demand if slipping)
    slip_margin: float | np.ndarray  #: 1 - alpha / min(theta_p, theta_s)
    secondary_slips: bool | np.ndarray  #: F_s cannot hold the demand (alpha = theta_s)
    primary_slips: bool | np.ndarray  #: alpha > theta_p: no primary clamp can hold it

    @property
    def clamp_ratio(self):
        """F_p / F_s, the thrust ratio."""
        return self.primary_clamp / self.secondary_clamp


def closure(primary_torque, primary_radius, secondary_radius, primary_wrap, secondary_wrap,
            belt_speed, mass_per_length, half_angle, friction, secondary_clamp):
    """The whole belt closure at given clamp, torque and geometry, in one call.

    ``T_c = m' v^2``; ``T1 - T2 = tau_p / r_p`` (the belt is lossless, so
    ``tau_s = tau_p r_s / r_p``); tensions and active arc from the secondary clamp by
    :func:`solve_tensions` (closure (3)); the primary clamp that holds them by
    :func:`primary_clamp_required` (closure (2)); capacities by :func:`torque_capacity`
    (the primary's at its required clamp, the secondary's at ``F_s``); and
    :func:`slip_margin`.

    Parameters
    ----------
    primary_torque : float or array_like
        tau_p >= 0 delivered to the belt by the primary, N*m.
    primary_radius, secondary_radius : float or array_like
        Pitch radii r_p, r_s, m.
    primary_wrap, secondary_wrap : float or array_like
        theta_p, theta_s, rad (:func:`cvtlab.geometry.wrap_angles`).
    belt_speed : float or array_like
        v, m/s.
    mass_per_length : float or array_like
        m', kg/m.
    half_angle, friction : float or array_like
        beta (rad), mu.
    secondary_clamp : float or array_like
        F_s, N (helix force law).

    Returns
    -------
    BeltClosure
    """
    scalar, (tau, rp, rs, tp, ts, v, m, b, mu, F) = _arrays(
        primary_torque, primary_radius, secondary_radius, primary_wrap, secondary_wrap,
        belt_speed, mass_per_length, half_angle, friction, secondary_clamp)
    _check_pulley(b, mu, tp)
    _check_pulley(b, wrap=ts)
    _check(rp > 0.0, "primary radius must be > 0 (m)", "primary_radius", rp)
    _check(rs > 0.0, "secondary radius must be > 0 (m)", "secondary_radius", rs)
    _check(m >= 0.0, "belt mass per length must be >= 0 (kg/m)", "mass_per_length", m)
    _check(tau >= 0.0, "primary torque must be >= 0 (N*m); overrun is not modelled",
           "primary_torque", tau)
    _check(F >= 0.0, "secondary clamp must be >= 0 (N)", "secondary_clamp", F)
    tc = m * v * v
    tan_b, mu_eff = np.tan(b), effective_friction(mu, b)
    u, diff, alpha, s_slips = _solve(2.0 * tan_b * F, tau / rp, ts, mu_eff)
    t2 = tc + u
    t1 = t2 + diff
    fp = _primary_clamp(t1, t2, alpha, tp, tan_b, mu_eff, tc)
    to_cap = 2.0 * mu / np.cos(b)
    values = dict(centrifugal_tension=tc, tight_tension=t1, slack_tension=t2,
                  active_arc=alpha, primary_clamp=fp, secondary_clamp=F,
                  primary_capacity=to_cap * rp * fp, secondary_capacity=to_cap * rs * F,
                  transmitted_torque=diff * rp, slip_margin=1.0 - alpha / np.minimum(tp, ts),
                  secondary_slips=s_slips, primary_slips=alpha > tp)
    shape = np.broadcast_shapes(*(np.shape(x) for x in (tau, rp, rs, tp, ts, v, m, b, mu, F)))
    return BeltClosure(**{k: _out(np.broadcast_to(x, shape), scalar)
                          for k, x in values.items()})
