"""What a tuner does to a flyweight arm, as mass properties: rivets and set screws added,
material drilled or ground off, and the cam face ground (thesis section 2.2.3: "as little as
twenty-five thousandths of an inch off the cam can change engine speeds by as much as 500
RPMs").

Each change updates the arm's mass, its first moment (the c.g.) and its second moments about
the pivot together, and so the flyweight force law of :mod:`cvtlab.parts.flyweights`, which
depends on nothing else: in the arm frame (``u`` along the arm from the pivot, ``v`` normal
to it, the pivot pin along ``w``; cam_face: ``v`` toward the face side)::

    m'   = m + sum m_add - rho t A_removed
    S'   = S + sum m_add (u, v)_add - integral over the removed region of (u, v) dm
    I'   = I + sum m_add (u^2, v^2, u v)_add - integral of (u^2, v^2, u v) dm

(the removed integrals exactly, by the polygon sums of
:meth:`~cvtlab.parts.mass_properties.MassProperties.from_polygon`). An arm given without
second moments is a point mass at its c.g. (:mod:`cvtlab.parts.flyweights`), and stays one,
at its new c.g.: subtracting a region of finite size from a point would leave a body with a
negative inertia about its own c.g.

Grinding the cam face of a ``cam_face`` weight (``[[primary.ramp_grind]]``) removes the strip
between the face and the ground face across the weight's thickness (``flyweight_thickness``),
so it lowers the face *and* takes its mass off. On a ``pivot_arm`` clutch the ramp belongs to
the clutch, not to the arm: grinding it changes no mass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtlab.errors import SetupError

#: Samples along the ground length of a cam-face strip (the strip's two edges are the face
#: and the ground face: polygons of this many points; ~1e-6 relative on the mass).
GRIND_SAMPLES = 401


@dataclass(frozen=True)
class ArmMoments:
    """One flyweight arm's mass and moments about its pivot, in the arm frame.

    Attributes
    ----------
    mass : float
        kg.
    first_moment : (float, float)
        ``(S_u, S_v)``, kg*m.
    second_moment : (float, float, float) or None
        ``(I_uu, I_vv, I_uv)`` = integral of (u^2, v^2, u v) dm, kg*m^2; None for a point
        mass at the c.g.
    """

    mass: float
    first_moment: tuple[float, float]
    second_moment: tuple[float, float, float] | None = None

    @property
    def cg_distance(self) -> float:
        """C.g. distance from the pivot axis, m."""
        return math.hypot(*self.first_moment) / self.mass

    @property
    def cg_angle(self) -> float:
        """C.g. angle from the arm's line toward +v, rad."""
        return math.atan2(self.first_moment[1], self.first_moment[0])

    @property
    def moments(self) -> tuple[float, float, float]:
        """``(I_uu, I_vv, I_uv)``, those of the point mass at the c.g. when not given."""
        if self.second_moment is not None:
            return self.second_moment
        su, sv = self.first_moment
        return su * su / self.mass, sv * sv / self.mass, su * sv / self.mass

    @property
    def about_pivot_axis(self) -> float:
        """Moment of inertia about the pivot pin, ``I_uu + I_vv``, kg*m^2."""
        iuu, ivv, _ = self.moments
        return iuu + ivv


def region(u, v, thickness: float, density: float, key: str):
    """Mass properties of a prism: the polygon ``(u, v)`` (m, arm frame) across
    ``thickness`` (m) of material of ``density`` (kg/m^3); in the frame x = u, y = v."""
    from cvtlab.parts.mass_properties import MassProperties

    u, v = np.asarray(u, float), np.asarray(v, float)
    if u.shape != v.shape or u.ndim != 1 or u.size < 3:
        raise SetupError("expected u and v lists of the same length, three points or more",
                         key=key, value=(u.size, v.size))
    try:
        return MassProperties.from_polygon(np.column_stack([u, v]), thickness, density)
    except SetupError as exc:
        raise SetupError(exc.detail, key=key, value=exc.value) from None


def grind_strip(face, ground_face, thickness: float, density: float, key: str) -> list:
    """The material between a cam face and the same face ground, across the weight's
    thickness: one :func:`region` per stretch the grinds touch (their blends included).

    Parameters
    ----------
    face, ground_face : RampProfile
        Face height v(u) before and after the grinds (``ground_face.grinds``).
    """
    grinds = ground_face.grinds
    spans = sorted((max(a - blend, face.start), min(b + blend, face.end))
                   for a, b, _, blend in grinds)
    merged: list[list[float]] = []
    for a, b in spans:
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    knots = [k for a, b, _, blend in grinds for k in (a - blend, a, b, b + blend)]
    pieces = []
    for a, b in merged:
        inside = [k for k in knots if a < k < b]
        u = np.unique(np.concatenate([np.linspace(a, b, GRIND_SAMPLES), inside]))
        top, bottom = face.height(u), ground_face.height(u)
        pieces.append(region(np.concatenate([u, u[::-1]]),
                             np.concatenate([bottom, top[::-1]]), thickness, density, key))
    return pieces


def _moments_of(body) -> tuple[float, float, float, float, float]:
    """(S_u, S_v, I_uu, I_vv, I_uv) of a body given in the arm frame (x = u, y = v)."""
    arm = body.pivot_arm_moments((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0))
    return (*arm.first_moment, *arm.second_moment)


def changed(stock: ArmMoments, added=(), removed=()) -> ArmMoments:
    """``stock`` with point masses ``added`` (``(mass kg, u m, v m)``) and bodies ``removed``
    (:class:`~cvtlab.parts.mass_properties.MassProperties` in the arm frame)."""
    mass = stock.mass
    su, sv = stock.first_moment
    iuu, ivv, iuv = stock.moments
    for m, u, v in added:
        mass += m
        su, sv = su + m * u, sv + m * v
        iuu, ivv, iuv = iuu + m * u * u, ivv + m * v * v, iuv + m * u * v
    for body in removed:
        du, dv, duu, dvv, duv = _moments_of(body)
        mass -= body.mass
        su, sv = su - du, sv - dv
        iuu, ivv, iuv = iuu - duu, ivv - dvv, iuv - duv
    if not mass > 0.0:
        raise SetupError("the material removed weighs as much as the flyweight or more",
                         key="primary.flyweight_removed", value=f"{mass * 1e3:.4g} g left")
    second = None if stock.second_moment is None else (iuu, ivv, iuv)
    return ArmMoments(mass, (su, sv), second)




def flyweight_summary(primary) -> dict:
    """What a tuner reads off one flyweight arm of ``primary`` (a
    :class:`~cvtlab.parts.primary.Primary`), units in the keys: mass, c.g. (distance and angle
    from the pivot), first moment, second moment about the pivot pin, the c.g. radius and
    the flyweights' force per speed squared (all arms) with the sheave open and at full
    travel, and that force at 1000 rpm (it grows as rpm^2). ``None`` where the model has no
    such number (a point_mass weight has no pivot)."""
    arm, table = primary.flyweight_arm(), primary.flyweights()
    linkage = primary.flyweight_model != "point_mass"
    open_, full = 0.0, table.max_travel
    per_1000 = (1000.0 * 2.0 * math.pi / 60.0) ** 2
    return {
        "flyweight_model": primary.flyweight_model,
        "flyweight_count": primary.flyweight_count,
        "mass_g": arm.mass * 1e3,
        "cg_distance_mm": arm.cg_distance * 1e3 if linkage else None,
        "cg_angle_deg": math.degrees(arm.cg_angle) if linkage else None,
        "first_moment_g_mm": arm.mass * arm.cg_distance * 1e6 if linkage else None,
        "second_moment_about_pivot_kg_m2": arm.about_pivot_axis if linkage else None,
        "cg_radius_open_mm": float(table.radius(open_)) * 1e3,
        "cg_radius_full_mm": float(table.radius(full)) * 1e3,
        "force_per_speed_squared_open_kg_m": float(table.coefficient(open_)),
        "force_per_speed_squared_full_kg_m": float(table.coefficient(full)),
        "force_at_1000_rpm_open_n": float(table.coefficient(open_)) * per_1000,
        "force_at_1000_rpm_full_n": float(table.coefficient(full)) * per_1000,
        "changed": primary.flyweight_changed,
    }


__all__ = ["GRIND_SAMPLES", "ArmMoments", "changed", "flyweight_summary", "grind_strip",
           "region"]
