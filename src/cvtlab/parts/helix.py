"""The torque-sensing secondary: helix (torque feedback cam) force law.

Plain SI floats or numpy arrays (N, N*m, m, rad), broadcast together; scalars in give
``float`` out. Nothing iterates, so a solver can call these on thousands of points at once.

Conventions
-----------
* **Travel** ``x >= 0`` is the axial opening of the moving secondary sheave: 0 = closed
  (largest belt radius, low ratio), growing as the belt climbs down (upshift).
* **Helix angle** ``theta_h`` is measured from the plane normal to the shaft, so a cam
  torque ``T_cam`` reacted at ramp radius ``r_h`` pushes the sheave closed with
  ``T_cam / (r_h tan theta_h)``: a lower angle gives more clamp (thesis section 2.2.3;
  ``Secondary.helix_angle``).
* **Twist** ``phi``: opening by ``dx`` turns the moving sheave against the cam by
  ``dphi = dx / (r_h tan theta_h)`` (frictionless kinematics, the virtual-work dual of the
  force law). The torsion spring winds up by this twist.

Force law (docs/physics.md, "Secondary")::

    T_torsion = kappa (phi0 + phi(x))                      (not shared)
    T_cam     = s tau_s + T_torsion,    s = torque_share (0.5: the moving sheave's half)
    F_s       = T_cam / (r_h tan(theta_h(x) - d rho)) + F0 + k x,   rho = atan(mu_h)

with ``d = +1`` opening (upshift: button friction resists the belt opening the sheave, so
the belt must push harder and the clamp is higher), ``d = -1`` closing (backshift: friction
eats into the cam's push). Thesis section 2.2.3: plain buttons mu_h ~ 0.10, Teflon-coated
cams ~ 0.05, roller secondaries ~ 0. With ``s = 0.5``, no torsion spring, no axial spring and
no friction, ``F_s`` at ``tau_s = T * SR`` is thesis eq 13 (= eq 2), see
:func:`thesis_side_force`.

Layout. The thesis (section 2.2.3) describes Arctic Cat's *reverse cam* secondary, the
cam outboard of the sheave, with "no huge operational advantage". In the quasi-static law
only the ramp angle, its radius, the torque share and the springs enter; moving the cam
outboard mirrors the ramp, not the balance. The law is therefore layout-independent and
takes no ``layout`` argument.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cvtlab.errors import SetupError

__all__ = ["HelixProfile", "secondary_clamp_force", "thesis_side_force", "torsion_torque"]

_DEG = 180.0 / np.pi


def _arrays(*args):
    """Float arrays of ``args`` and whether all of them were scalars."""
    return all(np.ndim(a) == 0 for a in args), [np.asarray(a, dtype=float) for a in args]


def _out(x, scalar):
    return float(x) if scalar else x


def _first(bad, *values):
    """The values at the first element where ``bad`` holds (for error messages)."""
    bad = np.asarray(bad)
    idx = tuple(int(i[0]) for i in np.nonzero(bad)) if bad.ndim else ()
    return [float(np.broadcast_to(v, bad.shape)[idx]) for v in values]


@dataclass(frozen=True)
class HelixProfile:
    """Helix angle as a function of sheave travel: one angle, or segments over the travel.

    Parameters
    ----------
    angles : float or sequence of float
        Ramp angle(s) in rad, each in (0, pi/2), in the order the buttons meet them as the
        sheave opens. A progressive 40-36 helix is ``(radians(40), radians(36))``
        (docs/validation.md, case 4: Polaris 34-44 deg, progressive 40-36 and 38-36-34).
    breaks : sequence of float, optional
        Travel (m) where segment ``i`` ends and ``i + 1`` begins; ``len(angles) - 1`` of
        them, increasing and positive.
    transition : float, optional
        Width (m) of a linear blend of the angle centred on each break (0: a sharp corner;
        the new segment's angle applies from the break on). Must fit between the breaks.

    Notes
    -----
    For ``x < 0`` (a solver probing past the closed stop) the first angle is extended.
    :meth:`twist` is closed form per piece: ``dx cot(theta) / r_h`` on a constant piece and
    ``ln(sin theta(x) / sin theta_a) / (r_h theta')`` on a blend of slope ``theta'``.
    """

    angles: float | tuple[float, ...]
    breaks: tuple[float, ...] = ()
    transition: float = 0.0
    _x0: np.ndarray = field(init=False, repr=False, compare=False)
    _a0: np.ndarray = field(init=False, repr=False, compare=False)
    _slope: np.ndarray = field(init=False, repr=False, compare=False)
    _inv_slope: np.ndarray = field(init=False, repr=False, compare=False)
    _cot0: np.ndarray = field(init=False, repr=False, compare=False)
    _c0: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        angles = tuple(float(a) for a in np.atleast_1d(self.angles))
        breaks = tuple(float(b) for b in np.atleast_1d(self.breaks))
        w = float(self.transition)
        key = "secondary.helix"
        if not all(0.0 < a < np.pi / 2 for a in angles):
            raise SetupError("helix angles must be in (0, 90) deg, given in rad", key=key,
                             value=angles)
        if len(breaks) != len(angles) - 1:
            raise SetupError(f"{len(angles)} helix angles need {len(angles) - 1} breaks",
                             key=key, value=breaks)
        gaps = np.diff((0.0, *breaks))  # each must hold the blends at its ends
        room = np.full(gaps.shape, w)
        room[:1] = w / 2  # the first gap starts at x = 0, not at a blend
        if not w >= 0.0 or np.any(gaps <= 0.0) or np.any(gaps < room):
            raise SetupError("helix breaks must be positive and increasing, and the "
                             "transition must fit between them (m)", key=key,
                             value=(breaks, w))
        object.__setattr__(self, "angles", angles)
        object.__setattr__(self, "breaks", breaks)
        # pieces (start, angle at start, slope dtheta/dx); the last one runs to +inf
        pieces = [(0.0, angles[0], 0.0)]
        for b, a_prev, a_next in zip(breaks, angles[:-1], angles[1:], strict=True):
            if w > 0.0:
                pieces.append((b - w / 2, a_prev, (a_next - a_prev) / w))
            pieces.append((b + w / 2, a_next, 0.0))
        x0, a0, slope = (np.array(v) for v in zip(*pieces, strict=True))
        with np.errstate(divide="ignore"):
            inv = np.where(slope != 0.0, 1.0 / slope, 0.0)
        values = dict(_x0=x0, _a0=a0, _slope=slope, _inv_slope=inv, _cot0=1.0 / np.tan(a0))
        for name, v in values.items():
            object.__setattr__(self, name, v)
        # r_h * twist at each piece start: the pieces before it, integrated in closed form
        k = np.arange(x0.size - 1)
        done = self._cot_integral(k, np.diff(x0))
        object.__setattr__(self, "_c0", np.concatenate(([0.0], np.cumsum(done))))

    def _cot_integral(self, k, dx):
        """``int cot(theta) dx`` over the first ``dx >= 0`` of piece ``k`` (closed form)."""
        a0, slope = self._a0[k], self._slope[k]
        half = 0.5 * slope * dx  # ln(sin a / sin a0) = log1p(2 cos(mid) sin(half) / sin a0)
        blend = np.log1p(2.0 * np.cos(a0 + half) * np.sin(half) / np.sin(a0)) * self._inv_slope[k]
        return np.where(slope != 0.0, blend, dx * self._cot0[k])

    def _piece(self, x):
        k = np.clip(np.searchsorted(self._x0, x, side="right") - 1, 0, None)
        dx = np.maximum(x - self._x0[k], 0.0)  # 0 for x < 0 (k = 0): the callers extend
        return k, dx

    def angle(self, travel):
        """Helix angle (rad) at sheave travel ``travel`` (m)."""
        scalar, (x,) = _arrays(travel)
        if self._x0.size == 1:
            return _out(np.full_like(x, self._a0[0]), scalar)
        k, dx = self._piece(x)
        return _out(self._a0[k] + self._slope[k] * dx, scalar)

    def twist(self, travel, helix_radius):
        """Turn of the moving sheave against the cam, ``int_0^x dx / (r_h tan theta_h)``, rad.

        Parameters
        ----------
        travel : float or array_like
            Sheave travel x, m.
        helix_radius : float or array_like
            Ramp radius r_h, m.
        """
        scalar, (x, r) = _arrays(travel, helix_radius)
        if self._x0.size == 1:
            return _out(x * self._cot0[0] / r, scalar)
        k, dx = self._piece(x)
        inside = self._cot_integral(k, dx) + np.minimum(x, 0.0) * self._cot0[0]  # x < 0: first
        return _out((self._c0[k] + inside) / r, scalar)


def torsion_torque(travel, *, helix: HelixProfile, helix_radius, torsion_rate, torsion_preload):
    """Torsion-spring torque ``kappa (phi0 + phi(x))`` between moving sheave and cam, N*m.

    Parameters
    ----------
    travel : float or array_like
        Sheave travel x, m.
    helix : HelixProfile
        The cam; gives the twist ``phi(x)`` (module conventions).
    helix_radius : float or array_like
        Ramp radius r_h, m.
    torsion_rate : float or array_like
        kappa, N*m/rad.
    torsion_preload : float or array_like
        phi0, the spring's twist at x = 0 (pretension hole), rad; about 1/3 turn is typical
        (docs/validation.md, case 6).
    """
    return torsion_rate * (torsion_preload + helix.twist(travel, helix_radius))


def secondary_clamp_force(secondary_torque, travel, *, helix: HelixProfile, helix_radius,
                          torque_share=0.5, torsion_rate, torsion_preload, spring_rate,
                          spring_preload, helix_friction=0.0, direction=1):
    """Axial clamp force of the secondary sheave on the belt, N.

    ``F = (s tau_s + T_torsion) / (r_h tan(theta_h(x) - d atan(mu_h))) + F0 + k x`` (module
    docstring; docs/physics.md, "Secondary"; thesis eq 13 is the ``s tau_s`` term).

    Parameters
    ----------
    secondary_torque : float or array_like
        tau_s, torque the belt delivers to the secondary, N*m (engine torque times the
        ratio, less losses).
    travel : float or array_like
        Sheave travel x, m (0 = closed).
    helix : HelixProfile
        Ramp angle(s) over the travel.
    helix_radius : float or array_like
        r_h, radius the buttons/rollers ride the ramp at, m.
    torque_share : float or array_like, optional
        s, share of tau_s that the moving sheave carries through the cam (0.5: each sheave
        face takes half the belt torque).
    torsion_rate, torsion_preload : float or array_like
        kappa (N*m/rad) and phi0 (rad) of the torsion spring; its torque acts in full on
        the cam (it is not split with the belt torque).
    spring_rate, spring_preload : float or array_like
        Axial spring rate k (N/m) and its force F0 at x = 0 (N).
    helix_friction : float or array_like, optional
        mu_h, button-on-ramp friction coefficient (~0.10 plain, ~0.05 Teflon, ~0 rollers).
    direction : {1, -1, 0} or array_like, optional
        d: +1 opening (upshift), -1 closing (backshift), 0 ignores friction.

    Returns
    -------
    float or numpy.ndarray
        Clamp force, N. A negative cam torque (overrun beyond the torsion preload) lifts
        the buttons off the ramp: the cam term is then 0 (backside ramps not modelled).

    Raises
    ------
    SetupError
        The cam self-locks (``theta_h - rho <= 0`` opening, ``theta_h + rho >= 90 deg``
        closing), ``helix_radius <= 0``, ``helix_friction < 0`` or a bad ``direction``.
    """
    _, (tau, x, r, mu, d) = _arrays(secondary_torque, travel, helix_radius,
                                         helix_friction, direction)
    if (r <= 0.0).any():
        raise SetupError("helix radius must be positive (m)", key="secondary.helix_radius",
                         value=_first(r <= 0.0, r)[0])
    if (mu < 0.0).any():
        raise SetupError("helix friction must be >= 0", key="secondary.helix_friction",
                         value=_first(mu < 0.0, mu)[0])
    if not (d.item() in (1.0, -1.0, 0.0) if d.ndim == 0 else
            ((d == 1.0) | (d == -1.0) | (d == 0.0)).all()):
        raise SetupError("direction must be +1 (opening), -1 (closing) or 0", key="direction",
                         value=_first((d != 1.0) & (d != -1.0) & (d != 0.0), d)[0])
    theta = helix.angle(x)
    rho = np.arctan(mu)
    lead = theta - d * rho
    locked = (lead <= 0.0) | (lead >= np.pi / 2)
    if locked.any():
        t, m, dd, xx = _first(locked, theta, mu, d, x)
        raise SetupError(
            f"the helix self-locks: angle {t * _DEG:.4g} deg, friction {m:.4g} (friction "
            f"angle {np.arctan(m) * _DEG:.4g} deg), direction {dd:+.0f}, travel "
            f"{xx * 1e3:.4g} mm; the effective angle theta -/+ atan(mu) must lie in (0, 90) deg",
            key="secondary.helix_angle", value=f"{t * _DEG:.4g} deg")
    cam = np.maximum(torque_share * tau
                     + torsion_torque(x, helix=helix, helix_radius=r, torsion_rate=torsion_rate,
                                      torsion_preload=torsion_preload), 0.0)
    force = cam / (r * np.tan(lead)) + spring_preload + spring_rate * x
    return _out(force, np.ndim(force) == 0)


def thesis_side_force(torque, shift_ratio, ramp_radius, ramp_angle):
    """Thesis eq 13 (= eq 2) in SI: ``SF = T * SR / (2 r tan(alpha))``, N.

    The SI-float twin of :func:`cvtlab.equations.secondary_side_force` (which takes pint
    quantities and explains the printed ``*12``). ``T`` is the engine (primary) torque, N*m,
    ``SR`` the shift ratio, ``r`` the ramp radius, m, ``alpha`` the ramp angle, rad. It is
    :func:`secondary_clamp_force` at ``tau_s = T * SR`` with ``torque_share = 0.5`` and no
    springs or friction. Validation/README.md case 3: 25.4 N*m, ratio 3.9, 46.04 mm,
    33 deg give 372 lbf.
    """
    scalar, (t, sr, r, a) = _arrays(torque, shift_ratio, ramp_radius, ramp_angle)
    if np.any(r <= 0.0) or np.any((a <= 0.0) | (a >= np.pi / 2)):
        raise SetupError("ramp radius must be > 0 and ramp angle in (0, 90) deg (rad)",
                         key="secondary.helix", value=(float(np.min(r)), float(np.min(a))))
    return _out(t * sr / (2.0 * r * np.tan(a)), scalar)
