"""Primary-clutch flyweight force models, reduced to tables over sheave travel.

Physics (docs/physics.md, "Primary"). In the frame rotating with
the clutch at ``omega`` the flyweights' kinetic energy is ``(1/2) omega^2 J(s)`` with
``J = sum over arms of (m r^2 + own inertia)`` about the shaft axis, so the generalised
axial force on the moving sheave's travel ``s`` (energy method / virtual work) is::

    F_fw = (1/2) omega^2 dJ/ds          (= n m omega^2 r_cg dr_cg/ds for point masses)

Every model is therefore a table over travel of ``force_coefficient = F_fw / omega^2``
(kg m), ``cg_radius`` and ``inertia = J`` (:class:`FlyweightTable`). Arms are rigid
bodies in the meridional (axial, radial) plane: with the arm's base line ``u`` at angle
``theta`` from the shaft axis and ``v`` normal to it, a material point sits at radius
``r = r_pivot + u sin(theta) + v cos(theta)``, hence per arm::

    J(theta) = m r_p^2 + 2 r_p (S_u sin + S_v cos) + I_uu sin^2 + 2 I_uv sin cos + I_vv cos^2

with first/second moments ``S``, ``I`` about the pivot. Without second moments the arm
is a point mass at its c.g. (its own, angle-dependent inertia about the c.g. neglected).

The thesis (docs/thesis.md; its section 2.2.3: "Contact Angle",
"Engagement Phase", "Transition Phase", "Shift Curve Phase", Figures 15/16) describes
the same force in lever form: the contact angle of the roller on the cam decides how
much of the centrifugal force ``m r omega^2`` becomes shift force;
:func:`pivot_arm_force_lever` computes that form and equals the energy form.

Builders: :func:`point_mass_table`, :func:`pivot_arm_table` (roller arm on a ramp: GX9,
cinder; Terps convention) and :func:`cam_face_table` (snowmobile cam-face flyweight).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from cvtlab.constants import INCH, POUND
from cvtlab.errors import SetupError
from cvtlab.numerics import CubicHermite, Pchip
from cvtlab.parts.ramp import RampProfile, circular_segment, linear_segment, solve_roller_contact

#: kg*m^2 per lb*in^2 (the thesis's SolidWorks unit).
LB_IN2 = POUND * INCH**2


@dataclass(frozen=True, eq=False)
class FlyweightTable:
    """Flyweight force law on a uniform travel grid (all arms together).

    Attributes
    ----------
    travel : ndarray
        Sheave travel grid, m, uniform from 0 to the maximum travel.
    cg_radius : ndarray
        Radius of one arm's centre of gravity, m.
    force_coefficient : ndarray
        ``F_fw / omega^2`` = ``(1/2) dJ/ds``, kg m (positive closes the sheave).
    inertia : ndarray
        ``J``: all arms' moment of inertia about the shaft axis, kg m^2.
    model : str
        ``"point_mass"``, ``"pivot_arm"`` or ``"cam_face"``.
    arm_angle, contact_position, contact_angle, residual : ndarray or None
        Arm angle from the shaft axis (rad), contact x on the ramp/face (m), contact
        angle (normal from radial, rad; > 0 drives the sheave closed) and the roller
        tangency residual (m), for the linkage models.

    Notes
    -----
    Between grid points the coefficient and radius are PCHIP interpolants (C1, no
    overshoot; smooth enough for Newton) and ``J`` a cubic Hermite spline whose slope is
    ``2 * force_coefficient`` at the nodes, so ``force`` stays the energy derivative.
    Travel outside [0, max] is clipped to the ends (sheave against its stop).
    """

    travel: np.ndarray
    cg_radius: np.ndarray
    force_coefficient: np.ndarray
    inertia: np.ndarray
    model: str
    arm_angle: np.ndarray | None = None
    contact_position: np.ndarray | None = None
    contact_angle: np.ndarray | None = None
    residual: np.ndarray | None = None

    def __post_init__(self):
        t = np.asarray(self.travel, float)
        if t.ndim != 1 or t.size < 2 or t[0] != 0.0 or not np.all(np.diff(t) > 0) or \
                not np.allclose(np.diff(t), t[-1] / (t.size - 1), rtol=1e-9, atol=0):
            raise SetupError("travel must be a uniform grid starting at 0 m",
                             key="flyweights.travel", value=t[:3].tolist())
        for name in ("travel", "cg_radius", "force_coefficient", "inertia", "arm_angle",
                     "contact_position", "contact_angle", "residual"):
            if getattr(self, name) is None:
                continue
            a = np.array(getattr(self, name), float)
            if a.shape != t.shape or not np.all(np.isfinite(a)):
                raise SetupError(f"{name} must be {t.size} finite values",
                                 key=f"flyweights.{name}", value=a.shape)
            a.flags.writeable = False
            object.__setattr__(self, name, a)
        object.__setattr__(self, "_coef", Pchip(t, self.force_coefficient))
        object.__setattr__(self, "_radius", Pchip(t, self.cg_radius))
        object.__setattr__(self, "_J", CubicHermite(t, self.inertia,
                                                    2.0 * self.force_coefficient))

    def __repr__(self) -> str:
        return (f"FlyweightTable({self.model}: {self.travel.size} points, travel 0.."
                f"{self.max_travel * 1e3:.4g} mm, F/w^2 {self.force_coefficient[0]:.4g}.."
                f"{self.force_coefficient[-1]:.4g} kg m)")

    @property
    def max_travel(self) -> float:
        """Largest travel of the table, m."""
        return float(self.travel[-1])

    def _clip(self, travel):
        return np.clip(np.asarray(travel, float), 0.0, self.max_travel)

    def coefficient(self, travel):
        """``F_fw / omega^2`` at ``travel`` (m), kg m."""
        return self._coef(self._clip(travel))

    def coefficient_slope(self, travel):
        """d(coefficient)/ds, kg (for Newton Jacobians); 0 outside the table."""
        t = np.asarray(travel, float)
        inside = (t >= 0.0) & (t <= self.max_travel)
        return np.where(inside, self._coef.derivative()(self._clip(t)), 0.0)

    def force(self, omega, travel):
        """Axial flyweight force ``omega^2 * coefficient(travel)``, N (broadcasts)."""
        return np.asarray(omega, float) ** 2 * self.coefficient(travel)

    def radius(self, travel):
        """C.g. radius of one arm, m."""
        return self._radius(self._clip(travel))

    def total_inertia(self, travel):
        """All arms' moment of inertia about the shaft axis, kg m^2."""
        return self._J(self._clip(travel))

    def speed_for_force(self, force, travel=0.0):
        """Clutch speed (rad/s) at which the flyweights push ``force`` (N) at ``travel``.

        With ``force`` = the spring preload at travel 0 this is the engagement speed,
        ``omega = sqrt(F_spring / coefficient)`` (thesis: engagement when the
        flyweight force equals the pretension, eq 15).
        """
        c = self.coefficient(travel)
        if np.any(c <= 0):
            raise SetupError("the flyweights push no closing force at this travel",
                             key="flyweights.travel", value=travel)
        return np.sqrt(np.asarray(force, float) / c)


def _check(value, key: str, *, positive: bool = True) -> float:
    v = float(value)
    if not math.isfinite(v) or (positive and v <= 0.0):
        raise SetupError("expected a finite value > 0" if positive else "expected a finite "
                         "value", key=key, value=value)
    return v


def _count(count) -> int:
    if int(count) != count or count < 1:
        raise SetupError("expected a whole number of arms >= 1", key="count", value=count)
    return int(count)


def point_mass_table(count: int, mass: float, travel, radius, *, own_inertia: float = 0.0,
                     points: int = 401) -> FlyweightTable:
    """Point-mass flyweights whose c.g. radius r(s) is known.

    ``F / omega^2 = n m r dr/ds``; ``J = n (m r^2 + own_inertia)``.

    Parameters
    ----------
    count : int
        Number of arms.
    mass : float
        Mass of one arm, kg.
    travel : float or array_like
        Maximum travel (m) when ``radius`` is a callable, else the travel points of the
        radius table (from 0, increasing).
    radius : callable or array_like
        ``r(s)`` in m: a vectorised callable (``dr/ds`` by central difference, step
        1e-6 of the travel; it is called slightly outside [0, max]) or table values
        (PCHIP, ``dr/ds`` from the PCHIP derivative).
    own_inertia : float
        Constant inertia of one arm about its own c.g., kg m^2 (affects ``inertia`` only).
    points : int
        Grid size.
    """
    n, m = _count(count), _check(mass, "mass")
    if callable(radius):
        smax = _check(np.max(travel), "travel")
        s, h = np.linspace(0.0, smax, points), 1e-6 * smax
        r = np.asarray(radius(s), float) * np.ones_like(s)
        dr = (np.asarray(radius(s + h), float) - np.asarray(radius(s - h), float)) / (2 * h)
    else:
        ts, rs = np.asarray(travel, float), np.asarray(radius, float)
        if ts.ndim != 1 or ts.shape != rs.shape or ts.size < 2 or ts[0] != 0.0 or \
                np.any(np.diff(ts) <= 0):
            raise SetupError("radius table needs >= 2 travel points from 0, increasing",
                             key="travel", value=ts.tolist())
        pc, s = Pchip(ts, rs), np.linspace(0.0, ts[-1], points)
        r, dr = pc(s), pc.derivative()(s)
    if np.any(r <= 0):
        raise SetupError("c.g. radius must be > 0 m", key="radius", value=float(np.min(r)))
    return FlyweightTable(s, r, n * m * r * dr, n * (m * r**2 + own_inertia), "point_mass")


# -- rigid arm in the meridional plane ------------------------------------------------
def arm_moments(mass, cg_distance, cg_angle, first_moment, second_moment):
    """(S_u, S_v, I_uu, I_vv, I_uv) of one arm about its pivot, arm frame, from the setup's
    ways of giving them: the c.g. (``cg_distance``, ``cg_angle``) or ``first_moment``
    (``S_u`` or ``(S_u, S_v)``), and ``second_moment`` (None: a point mass at the c.g.;
    ``I_uu``; or ``(I_uu, I_vv, I_uv)``). Refuses moments no rigid body has."""
    if first_moment is not None:
        if cg_distance is not None:
            raise SetupError("give cg_distance or first_moment, not both", key="first_moment",
                             value=first_moment)
        su, sv = (first_moment, 0.0) if np.ndim(first_moment) == 0 else first_moment
    else:
        a = _check(cg_distance, "cg_distance", positive=False)
        su, sv = mass * a * math.cos(cg_angle), mass * a * math.sin(cg_angle)
    if second_moment is None:  # point mass at the c.g.
        iuu, ivv, iuv = su * su / mass, sv * sv / mass, su * sv / mass
    elif np.ndim(second_moment) == 0:
        iuu, ivv, iuv = float(second_moment), sv * sv / mass, su * sv / mass
    else:
        iuu, ivv, iuv = (float(v) for v in second_moment)
    # a body's second moment about the pivot is at least its c.g.'s: I_uu >= S_u^2 / m
    # (parallel axes, Cauchy-Schwarz); less is no rigid body
    if iuu < su * su / mass * (1.0 - 1e-9):
        raise SetupError(
            f"the second moment along the arm, {iuu:.4g} kg*m^2 ({iuu / LB_IN2:.4g} lb*in^2), "
            f"is less than a point mass at the c.g. gives ({su * su / mass:.4g} kg*m^2 = "
            f"{su * su / mass / LB_IN2:.4g} lb*in^2 = m d^2): no body has that; "
            "give the moment about the pivot (parallel axes: I_cg + m d^2)",
            key="primary.flyweight_second_moment", value=f"{iuu:.6g} kg*m^2")
    return float(su), float(sv), iuu, ivv, iuv


#: the last roller-contact solves, by geometry (:func:`_contact`)
_CONTACTS: OrderedDict = OrderedDict()
_CONTACTS_LOCK = threading.Lock()
CONTACTS_KEPT = 32


def _contact(profile, roller_radius, centre, travel, theta_range, keys, linkage) -> dict:
    """:func:`~cvtlab.parts.ramp.solve_roller_contact`, remembered by the geometry it
    depends on: the profile (:attr:`RampProfile.key`), the roller, the linkage's dimensions
    (``linkage``: the numbers ``centre`` is made of), the travels and the angles scanned.
    A sweep or a calibration builds a model per trial, and the flyweight's mass, inertia
    and spring do not move the contact: the same linkage is solved once (the arrays
    returned are read-only; the dict is the caller's). Failures are not remembered."""
    travel = np.asarray(travel, float)
    key = (profile.key, float(roller_radius), linkage, travel.tobytes(),
           tuple(float(t) for t in theta_range))
    with _CONTACTS_LOCK:  # the web app builds models on several threads
        found = _CONTACTS.get(key)
        if found is not None:
            _CONTACTS.move_to_end(key)
            return dict(found)
    found = solve_roller_contact(profile, roller_radius, centre, travel, theta_range, keys)
    for value in found.values():
        value.flags.writeable = False
    with _CONTACTS_LOCK:
        _CONTACTS[key] = found
        while len(_CONTACTS) > CONTACTS_KEPT:
            _CONTACTS.popitem(last=False)
    return dict(found)


def _arm_inertia(theta, mass, r_p, mom):
    su, sv, iuu, ivv, iuv = mom
    s, c = np.sin(theta), np.cos(theta)
    J = mass * r_p**2 + 2 * r_p * (su * s + sv * c) + iuu * s * s + 2 * iuv * s * c + ivv * c * c
    dJ = 2 * r_p * (su * c - sv * s) + (iuu - ivv) * 2 * s * c + 2 * iuv * (c * c - s * s)
    return J, dJ


def _pivot_solve(travel, count, mass, arm_length, pivot_radius, roller_radius, ramp,
                 ramp_offset, cage_radius, cg_distance, cg_angle, first_moment, second_moment,
                 ramp_direction, own_inertia):
    """Solve the Terps linkage at ``travel`` and add the energy-form results."""
    n, m, L = _count(count), _check(mass, "mass"), _check(arm_length, "arm_length")
    r_p, cage = _check(pivot_radius, "pivot_radius"), _check(cage_radius, "cage_radius")
    off = _check(ramp_offset, "ramp_offset", positive=False)
    if ramp_direction not in (1, -1):
        raise SetupError("ramp_direction must be +1 or -1", key="ramp_direction",
                         value=ramp_direction)
    mom = arm_moments(m, L if cg_distance is None and first_moment is None else cg_distance,
                   cg_angle, first_moment, second_moment)

    def centre(theta, s):
        sn, c = np.sin(theta), np.cos(theta)
        X = off + ramp_direction * s - L * c
        return X, cage - r_p - L * sn, L * sn, -L * c, ramp_direction + 0 * X, 0 * X

    keys = {"surface": "ramp", "start": ("ramp_offset", ramp_offset),
            "end": ("max_travel", float(np.max(travel))),
            "interfere": ("cage_radius", cage_radius), "reach": ("arm_length", arm_length)}
    sol = _contact(ramp, _check(roller_radius, "roller_radius"), centre, travel,
                   (-math.pi / 2 + 0.02, math.pi / 2 - 0.02), keys,
                   ("pivot_arm", off, ramp_direction, L, cage, r_p))
    J, dJ = _arm_inertia(sol["theta"], m, r_p, mom)
    a, phi = math.hypot(*mom[:2]) / m, math.atan2(mom[1], mom[0])
    sol.update(J=n * (J + own_inertia), coefficient=0.5 * n * dJ * sol["dtheta_ds"],
               r_cg=r_p + a * np.sin(sol["theta"] + phi), cg_distance=a, cg_angle=phi,
               contact_angle=np.arctan2(ramp_direction * sol["nx"], sol["ny"]), moments=mom,
               count=n, mass=m)
    return sol


def pivot_arm_table(count: int, mass: float, arm_length: float, pivot_radius: float,
                    roller_radius: float, ramp: RampProfile, ramp_offset: float,
                    cage_radius: float, max_travel: float, *, cg_distance: float | None = None,
                    cg_angle: float = 0.0, first_moment=None, second_moment=None,
                    ramp_direction: int = 1, own_inertia: float = 0.0,
                    points: int = 401) -> FlyweightTable:
    """Pivoting arms with a roller at the tip riding a ramp (GX9 / Polaris / cinder).

    Terps Racing convention (docs/validation.md, the Terps 2024 car)::

        r (radial)                    cage_radius
        ^  ______________________________|______ cage; ramp surface r = r_cage - h(x)
        |        \\__ h(x), h' < 0         x -->  (ramp x runs back toward the pivot)
        |           (roller)  r_roller
        |               \\ L (arm), angle theta1 from the shaft axis
        |       pivot o--+  at radius pivot_radius, axial ramp_offset + d from x = 0
        +------------------------------------------------> z (shaft axis)

    Roller centre = pivot + L (cos theta1 axial, sin theta1 radial); contact at
    ``x = ramp_offset + d - L cos theta1 - r_roller cos theta2`` and
    ``pivot_radius + L sin theta1 + r_roller sin theta2 = cage_radius - h(x)``, theta2
    the angle of the ramp normal. theta1(d) is solved by roller-circle tangency with the
    surface (closest-point distance = roller radius, so convex corners are rolled over).

    Parameters
    ----------
    count, mass : int, float
        Arms, and mass of one arm (kg).
    arm_length, pivot_radius, roller_radius, cage_radius : float
        Pivot to roller centre; radii of the pivot, the roller and the cage; m.
    ramp : RampProfile
        Height h(x) measured inward from ``cage_radius``.
    ramp_offset : float
        Axial distance from the ramp's x = 0 to the pivot at travel 0, m.
    max_travel : float
        Largest sheave travel d, m.
    cg_distance, cg_angle : float, optional
        C.g. at ``cg_distance`` (default ``arm_length``) from the pivot along the arm
        rotated by ``cg_angle``: ``r_cg = pivot_radius + cg_distance sin(theta1 + cg_angle)``.
    first_moment : float or (float, float), optional
        ``(S_u, S_v)`` about the pivot, kg m (instead of cg_distance/cg_angle).
    second_moment : float or (float, float, float), optional
        ``I_uu`` or ``(I_uu, I_vv, I_uv)`` about the pivot, kg m^2: the arm as a rigid
        body. Default: point mass at the c.g.
    ramp_direction : {1, -1}
        +1: the pivot-to-ramp-origin distance grows with travel (``ramp_offset + d``),
        as in the Terps formula and in cinder's case (its ``ramp_axial_direction = -1``
        is the ramp's x axis pointing back toward the pivot, the same layout); -1 for a
        layout where the travel brings them together.
    own_inertia : float
        Constant inertia per arm added to J (e.g. out of plane), kg m^2.
    points : int
        Grid size.

    Raises
    ------
    SetupError
        The roller cannot reach the ramp (``arm_length``), overlaps it with the arm
        folded (``cage_radius``) or runs off its start (``ramp_offset``) or end
        (``max_travel``).
    """
    s = np.linspace(0.0, _check(max_travel, "max_travel"), points)
    sol = _pivot_solve(s, count, mass, arm_length, pivot_radius, roller_radius, ramp,
                       ramp_offset, cage_radius, cg_distance, cg_angle, first_moment,
                       second_moment, ramp_direction, own_inertia)
    return FlyweightTable(s, sol["r_cg"], sol["coefficient"], sol["J"], "pivot_arm",
                          sol["theta"], sol["x"], sol["contact_angle"], sol["residual"])


def pivot_arm_force_lever(count: int, mass: float, arm_length: float, pivot_radius: float,
                          roller_radius: float, ramp: RampProfile, ramp_offset: float,
                          cage_radius: float, travel: float, *, omega: float = 1.0,
                          cg_distance: float | None = None, cg_angle: float = 0.0,
                          first_moment=None, second_moment=None,
                          ramp_direction: int = 1) -> dict:
    """Lever (statics) form of the pivot-arm force at one travel - the thesis's view.

    The centrifugal force ``m omega^2 r_cg`` (radial, at the c.g.) has moment
    ``M = m omega^2 r_cg * a cos(theta1 + cg_angle)`` about the pivot (plus the couple
    ``omega^2 [(I'_uu - I'_vv) sin cos + I'_uv cos 2theta]`` of a rigid arm's inertia about
    its c.g.). The ramp pushes the roller along the contact normal; its line of action
    has moment arm ``l_N`` about the pivot, so ``N = M / l_N`` and the sheave gets the
    normal force's axial part, ``F = N sin(contact angle)``: the contact angle
    (normal from radial = surface from the shaft axis) converts centrifugal force to
    shift force. Same parameters as :func:`pivot_arm_table`.

    Returns
    -------
    dict
        ``force`` (N), ``normal_force`` (N), ``centrifugal_force`` (N), ``centrifugal_moment``
        (N m), ``normal_lever`` (m), ``contact_angle`` (rad), ``arm_angle`` (rad),
        ``cg_radius`` (m).
    """
    sol = _pivot_solve(np.array([float(travel)]), count, mass, arm_length, pivot_radius,
                       roller_radius, ramp, ramp_offset, cage_radius, cg_distance, cg_angle,
                       first_moment, second_moment, ramp_direction, 0.0)
    th, a, phi, nx, ny, cx = (sol[k] if np.ndim(sol[k]) == 0 else sol[k][0] for k in (
        "theta", "cg_distance", "cg_angle", "nx", "ny", "x"))
    xp, yp = ramp_offset + ramp_direction * travel, cage_radius - pivot_radius
    lever_n = (cx - xp) * ny - (float(ramp.height(cx)) - yp) * nx  # (C - pivot) x n
    r_cg = sol["r_cg"][0]
    m, (su, sv, iuu, ivv, iuv) = sol["mass"], sol["moments"]
    f_c = m * omega**2 * r_cg
    couple = (iuu - ivv - (su * su - sv * sv) / m) * math.sin(th) * math.cos(th) + \
        (iuv - su * sv / m) * math.cos(2 * th)
    moment = f_c * a * math.cos(th + phi) + omega**2 * couple
    normal = -moment / lever_n
    return {"force": sol["count"] * ramp_direction * normal * nx, "normal_force": normal,
            "centrifugal_force": f_c, "centrifugal_moment": moment, "normal_lever": lever_n,
            "contact_angle": math.atan2(ramp_direction * nx, ny), "arm_angle": th,
            "cg_radius": r_cg}


def cam_face_table(count: int, mass: float, pivot_radius: float, roller_axial: float,
                   roller_radius_position: float, roller_radius: float,
                   cam_profile: RampProfile, max_travel: float, *, cg_distance: float,
                   cg_angle: float, second_moment=None, own_inertia: float = 0.0,
                   points: int = 401) -> FlyweightTable:
    r"""Snowmobile flyweights whose cam face rolls on a spider roller (thesis Fig. 15/16).

    Meridional plane of the moving sheave; z along the shaft from the weight's pivot
    toward the spider, r radial; theta < 0 while the weight hangs inward from its pin::

        r ^  pivot o------------------ pivot_radius (pin on the moving sheave)
          |         \ *  c.g.: cg_distance from the pivot, cg_angle toward +v
          |          \    (o)  roller on the spider, centre (roller_axial + s,
          |    arm u  \  /        roller_radius_position); it touches the face
          |            \/   face v = f(u) on the +v (spider) side of the base line u
          +----------------------------------------------> z (pivot -> spider)

    Arm frame: ``e_u = (cos theta, sin theta)``, ``e_v = (-sin theta, cos theta)``; a face
    point is ``pivot + u e_u + f(u) e_v``; the roller centre stays at v > 0. Closing the
    sheave by s moves the roller away from the pivot axially by s; the weight swings out
    (theta grows) and the contact rolls from the heel toward the tip through the
    engagement area A, transition B and shift curve C (:func:`thesis_flyweight_profile`).
    "Tucking under" (thesis, Engagement Phase): with the c.g. straight below the pivot
    (theta + cg_angle = -90 deg) dr_cg/dtheta = 0 and engagement needs infinite speed.
    theta(s) is solved by tangency as in :func:`pivot_arm_table`.

    Parameters
    ----------
    count, mass : int, float
        Weights, and mass of one weight (kg).
    pivot_radius, roller_radius : float
        Radius of the weight's pin and of the roller, m.
    roller_axial, roller_radius_position : float
        Roller centre at travel 0: axial distance from the pivot toward the spider, and
        radius, m.
    cam_profile : RampProfile
        Face height v above the base line vs u from the pivot, m.
    max_travel : float
        m.
    cg_distance, cg_angle : float
        C.g. from the pivot (m) and its angle from the base line toward +v (rad).
    second_moment, own_inertia, points
        As in :func:`pivot_arm_table`.
    """
    n, m, r_p = _count(count), _check(mass, "mass"), _check(pivot_radius, "pivot_radius")
    qr = _check(roller_radius_position, "roller_radius_position") - r_p
    qz0 = _check(roller_axial, "roller_axial", positive=False)
    mom = arm_moments(m, cg_distance, cg_angle, None, second_moment)

    def centre(theta, s):
        qz = qz0 + s
        c, sn = np.cos(theta), np.sin(theta)
        U, V = qz * c + qr * sn, -qz * sn + qr * c
        return U, V, V, -U, c + 0 * s, -sn + 0 * s

    s = np.linspace(0.0, _check(max_travel, "max_travel"), points)
    # scan from the roller straight "above" the pin (v axis) to the base line (v = 0):
    # the roller centre is taken to stay on the face side of the base line
    tq = (math.atan2(qr, qz0), math.atan2(qr, qz0 + s[-1]))
    keys = {"surface": "cam face", "start": ("cam_profile", cam_profile.start),
            "end": ("cam_profile", cam_profile.end),
            "interfere": ("roller_radius_position", roller_radius_position),
            "reach": ("roller_axial", roller_axial)}
    sol = _contact(cam_profile, _check(roller_radius, "roller_radius"), centre, s,
                   (min(tq) - math.pi / 2, max(tq)), keys, ("cam_face", qz0, qr))
    th = sol["theta"]
    J, dJ = _arm_inertia(th, m, r_p, mom)
    nz = sol["nx"] * np.cos(th) - sol["ny"] * np.sin(th)
    nr = sol["nx"] * np.sin(th) + sol["ny"] * np.cos(th)
    r_cg = r_p + cg_distance * np.sin(th + cg_angle)
    return FlyweightTable(s, r_cg, 0.5 * n * dJ * sol["dtheta_ds"], n * (J + own_inertia),
                          "cam_face", th, sol["x"], np.arctan2(nz, nr), sol["residual"])


def thesis_flyweight_profile() -> dict:
    """A plausible 2004 Arctic Cat-like flyweight and clutch for :func:`cam_face_table`.

    Only the mass is the thesis's: 0.12 lb (SolidWorks mass properties, section
    "SolidWorks Computer Modeling"); the c.g. 0.735 in from the pivot at 15 deg toward
    the face is its centre of mass (X 0.71, Y 0.19 in) read as if the SolidWorks origin
    were the pivot. Everything else is an ESTIMATE chosen as typical of snowmobile
    primaries: 3 weights; pivot pin at 2.5 in; spider roller 0.6 in in diameter, its
    centre 0.56 in outboard of the pivot and at 2.39 in radius; 1.0 in of sheave travel;
    a face (height above the arm's base line, u from the pivot) of

    * A, engagement, u = 8..18 mm: straight at 36 deg, 0.075 in high at u = 8 mm;
    * B, transition, u = 18..24 mm: circular, 36 -> 28 deg;
    * C, shift curve, u = 24..40 mm: circular, 28 -> 14 deg.

    With these the weight hangs at -65 deg at rest and swings to -42 deg at full travel,
    the roller rolls from u = 13 mm (inside A) to 34 mm, ``F/omega^2`` falls
    monotonically from 3.39e-3 to 1.54e-3 kg m (steep engagement area, flatter shift
    curve: the shift runs at a higher speed than engagement) and a 120 lbf preload
    engages at about 3790 rpm.

    Returns
    -------
    dict
        ``profile`` (RampProfile), ``phases`` ({"A"|"B"|"C": (u_start, u_end)} in m),
        ``arguments`` (the other :func:`cam_face_table` arguments) and ``source``.
    """
    d = math.radians
    profile = RampProfile([linear_segment(0.010, angle=d(36.0)),
                           circular_segment(0.006, d(36.0), d(28.0)),
                           circular_segment(0.016, d(28.0), d(14.0))],
                          start=0.008, start_height=0.075 * INCH,
                          name="thesis-like cam face (estimated)")
    arguments = {"count": 3, "mass": 0.12 * POUND, "pivot_radius": 2.5 * INCH,
                 "roller_axial": 0.56 * INCH, "roller_radius_position": 2.39 * INCH,
                 "roller_radius": 0.3 * INCH, "max_travel": 1.0 * INCH,
                 "cg_distance": math.hypot(0.71, 0.19) * INCH,
                 "cg_angle": math.atan2(0.19, 0.71)}
    return {"profile": profile,
            "phases": {"A": (0.008, 0.018), "B": (0.018, 0.024), "C": (0.024, 0.040)},
            "arguments": arguments,
            "source": "mass and c.g.: seed thesis (SolidWorks); all other numbers estimated"}
