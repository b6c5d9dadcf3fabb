"""Open-belt geometry of a V-belt CVT: belt length, centre distance, radii, wrap, travel.

Plain SI (m, rad); numpy broadcasting: scalars in give ``float`` out, arrays give arrays.
The belt is an *open* belt around two pulleys of pitch radii ``r_p`` (primary, driver) and
``r_s`` (secondary, driven) at centre distance ``C``. With the span angle
``gamma = asin((r_s - r_p) / C)`` the exact geometry is

* wrap angles ``theta_p = pi - 2 gamma`` and ``theta_s = pi + 2 gamma``;
* pitch length ``L = pi (r_p + r_s) + 2 (r_s - r_p) gamma + 2 sqrt(C^2 - (r_s - r_p)^2)``;
* ``dL/dr_p = theta_p``, ``dL/dr_s = theta_s``, ``dL/dC = 2 cos(gamma)``.

``L`` is symmetric in the radii and increases with each radius and with ``C``; inverses use
a bracketed, vectorised Newton iteration with bisection fallback (no small-angle formula).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from cvtlab.constants import INCH
from cvtlab.errors import GeometryError

__all__ = [
    "RatioRange", "belt_length", "center_distance", "secondary_radius", "primary_radius",
    "wrap_angles", "span_length", "radius_from_travel", "travel_from_radius", "outer_radius",
    "pitch_radius", "pitch_length_from_outside", "outside_length_from_pitch", "ratio_range",
    "ratio_from_radii",
]

_TIE = 1e-12  # relative: two stops reached within this are a tie (ratio_range)


def _prep(*args):
    """Broadcast float arrays of the arguments and whether all of them were scalars."""
    scalar = all(np.ndim(a) == 0 for a in args)
    return scalar, np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))


def _out(x, scalar):
    return float(x) if scalar else np.asarray(x, dtype=float)


def _map(fun, *args):
    """Apply an elementwise formula with the scalar-in/float-out convention."""
    scalar, arrays = _prep(*args)
    return _out(fun(*arrays), scalar)


def _where(bad, unit="m", **values):
    """Describe the first failing element: ``"belt length 0.9 m, ..."`` (+ index for arrays)."""
    idx = tuple(int(i[0]) for i in np.nonzero(bad)) if np.ndim(bad) else ()
    names = (k.replace("_", " ").replace("center", "centre") for k in values)
    text = ", ".join(f"{n} {float(np.asarray(v)[idx]):.6g} {unit}".rstrip()
                     for n, v in zip(names, values.values(), strict=True))
    return text + (f" (element {idx}, {int(np.count_nonzero(bad))} failing)" if idx else "")


def _require(bad, what, unit="m", **values):
    if np.any(bad):
        raise GeometryError(f"{what}: {_where(bad, unit, **values)}")


def _m_in(x):
    return f"{x:.6g} m ({x / INCH:.4g} in)"


def _length(rp, rs, C):
    """Exact open-belt pitch length, no validation (|r_s - r_p| <= C assumed)."""
    d = rs - rp
    ad = np.abs(d)
    span = np.sqrt(np.maximum((C - ad) * (C + ad), 0.0))  # straight span, cancellation-safe
    gamma = np.arctan2(d, span)  # = asin(d / C), and 0 (not nan) for C = d = 0
    return np.pi * (rp + rs) + 2.0 * d * gamma + 2.0 * span


def _newton(fun, lo, hi, x0, tol):
    """Safeguarded Newton for increasing ``fun`` (returns f, f') with f(lo) <= 0 <= f(hi)."""
    x = np.clip(x0, lo, hi)
    lo, hi = lo.copy(), hi.copy()
    for _ in range(200):
        f, fp = fun(x)
        lo = np.where(f < 0, x, lo)
        hi = np.where(f > 0, x, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(f == 0, 0.0, f / fp)
        small = np.abs(step) <= tol
        xn = x - step
        bad = ~small & ~(np.isfinite(xn) & (xn >= lo) & (xn <= hi))
        xn = np.where(bad, 0.5 * (lo + hi), xn)  # bisection fallback
        done = small | (hi - lo <= tol)
        x = xn
        if np.all(done):
            break
    return x


def belt_length(primary_radius, secondary_radius, center_distance):
    """Exact pitch length of an open belt.

    Parameters
    ----------
    primary_radius, secondary_radius : float or array_like
        Pitch radii in m (>= 0).
    center_distance : float or array_like
        Centre distance in m, ``> 0`` and ``>= |r_s - r_p|``.

    Returns
    -------
    float or numpy.ndarray
        ``L = pi (r_p + r_s) + 2 (r_s - r_p) gamma + 2 sqrt(C^2 - (r_s - r_p)^2)``, m.

    Raises
    ------
    GeometryError
        Negative radius, non-positive centre distance or ``|r_s - r_p| > C``.

    Examples
    --------
    >>> round(belt_length(0.05, 0.05, 0.3), 6)  # 2 C + 2 pi r
    0.914159
    >>> belt_length([0.03, 0.05], 0.05, 0.3).shape
    (2,)
    """
    scalar, (rp, rs, C) = _prep(primary_radius, secondary_radius, center_distance)
    kw = dict(primary_radius=rp, secondary_radius=rs, center_distance=C)
    _require(~np.isfinite(rp + rs + C) | (rp < 0) | (rs < 0) | (C <= 0),
             "radii must be finite and >= 0, centre distance > 0", **kw)
    _require(np.abs(rs - rp) > C, "|r_s - r_p| exceeds the centre distance", **kw)
    return _out(_length(rp, rs, C), scalar)


def center_distance(belt_length, primary_radius, secondary_radius):
    """Centre distance at which an open belt of pitch length ``belt_length`` closes.

    ``L(C)`` increases with ``C`` (``dL/dC = 2 cos gamma``) from ``2 pi max(r_p, r_s)`` at
    ``C = |r_s - r_p|``; the root is found by safeguarded Newton on ``[|r_s - r_p|, L/2]``.

    Raises
    ------
    GeometryError
        The belt is too short: ``L <= 2 pi max(r_p, r_s)`` (the pulleys would overlap).

    Examples
    --------
    >>> C = center_distance(0.953262, 0.0362077, 0.1016)  # validation case 2
    >>> round(C, 6)
    0.251617
    >>> round(belt_length(0.0362077, 0.1016, C), 9)
    0.953262
    """
    scalar, (L, rp, rs) = _prep(belt_length, primary_radius, secondary_radius)
    kw = dict(belt_length=L, primary_radius=rp, secondary_radius=rs)
    _require(~np.isfinite(L + rp + rs) | (rp < 0) | (rs < 0), "need finite radii >= 0", **kw)
    # at C = |d| the belt wraps only the larger pulley: L_min = 2 pi max(r_p, r_s)
    _require(L <= 2.0 * np.pi * np.maximum(rp, rs),
             "belt too short to close (needs more than 2 pi max(r_p, r_s))", **kw)
    d = rs - rp
    lo, hi = np.abs(d), 0.5 * L  # L(C) > 2 C always, so L(L/2) > L
    # start from the small-angle estimate 2C^2 - B C + d^2 = 0
    B = L - np.pi * (rp + rs)
    disc = B * B - 8.0 * d * d
    x0 = np.where(disc >= 0, (B + np.sqrt(np.maximum(disc, 0.0))) / 4.0, 0.5 * (lo + hi))

    def fun(c):
        return _length(rp, rs, c) - L, 2.0 * np.sqrt(np.maximum(1.0 - (d / c) ** 2, 0.0))

    return _out(_newton(fun, lo, hi, x0, 4e-16 * L), scalar)


def _other_radius(L, C, rk):
    """Radius on the other pulley closing the belt; also masks (too short, too long)."""
    lo = np.maximum(rk - C, 0.0)
    hi = rk + C
    L_lo = _length(rk, lo, C)
    short = (L < L_lo) | ((L <= L_lo) & (rk >= C))  # below 0 m, or |r_s - r_p| >= C
    long = L >= 2.0 * np.pi * hi  # the solution would have |r_s - r_p| >= C
    # small-angle start: u^2/C + pi u + (2C + 2 pi rk - L) = 0 with u = r - rk
    disc = np.pi**2 + 4.0 * (L - 2.0 * C - 2.0 * np.pi * rk) / C
    x0 = np.where(disc >= 0, rk + 0.5 * C * (np.sqrt(np.maximum(disc, 0.0)) - np.pi),
                  0.5 * (lo + hi))

    def fun(r):
        # dL/dr on the unknown pulley is its wrap angle pi + 2 asin((r - rk)/C)
        return _length(rk, r, C) - L, np.pi + 2.0 * np.arcsin(np.clip((r - rk) / C, -1, 1))

    ok = ~(short | long)
    x = _newton(fun, np.where(ok, lo, 0.0), np.where(ok, hi, 1.0), np.where(ok, x0, 0.5),
                4e-16 * (C + rk))
    return np.where(ok, x, np.nan), short, long


def _radius_public(L, C, rk, known, unknown):
    scalar, (L, C, rk) = _prep(L, C, rk)
    kw = {"belt_length": L, "center_distance": C, f"{known}_radius": rk}
    _require(~np.isfinite(L + C + rk) | (L <= 0) | (C <= 0) | (rk < 0),
             "belt length and centre distance must be finite and > 0, radius >= 0", **kw)
    x, short, long = _other_radius(L, C, rk)
    _require(short, f"belt too short: no non-negative {unknown} radius closes the belt "
             f"with |r_s - r_p| < C", **kw)
    _require(long, f"belt too long: the {unknown} radius closing the belt would need "
             f"|r_s - r_p| >= C", **kw)
    return _out(x, scalar)


def secondary_radius(belt_length, center_distance, primary_radius):
    """Secondary pitch radius that closes the belt for a given primary pitch radius.

    ``L`` increases with ``r_s`` (``dL/dr_s = theta_s``); solved by bracketed Newton with
    bisection fallback to about machine precision (better than 1e-13 relative).

    Raises
    ------
    GeometryError
        No non-negative radius closes the belt, or the solution has ``|r_s - r_p| >= C``;
        the message gives belt length, centre distance and primary radius in m.

    Examples
    --------
    >>> round(secondary_radius(0.953262, 0.251617, 0.076907), 6)  # validation case 2
    0.066196
    >>> secondary_radius(0.953262, 0.251617, [0.0362077, 0.076907]).round(4)
    array([0.1016, 0.0662])
    """
    return _radius_public(belt_length, center_distance, primary_radius, "primary", "secondary")


def primary_radius(belt_length, center_distance, secondary_radius):
    """Primary pitch radius that closes the belt for a given secondary pitch radius.

    The mirror of :func:`secondary_radius` (``L`` is symmetric in the two radii).

    Examples
    --------
    >>> round(primary_radius(0.953262, 0.251617, 0.1016), 6)  # validation case 2
    0.036208
    """
    return _radius_public(belt_length, center_distance, secondary_radius, "secondary", "primary")


def wrap_angles(primary_radius, secondary_radius, center_distance):
    """Wrap (contact) angles ``(theta_p, theta_s) = (pi - 2 gamma, pi + 2 gamma)`` in rad.

    Examples
    --------
    >>> import math
    >>> tp, ts = wrap_angles(0.0362077, 0.1016, 0.251617)  # validation case 2, s = 0
    >>> round(math.degrees(tp), 2), round(math.degrees(ts), 2)
    (149.87, 210.13)
    """
    scalar, (rp, rs, C) = _prep(primary_radius, secondary_radius, center_distance)
    belt_length(rp, rs, C)  # validation only
    gamma = np.arcsin((rs - rp) / C)  # span angle to the line of centres
    return _out(np.pi - 2.0 * gamma, scalar), _out(np.pi + 2.0 * gamma, scalar)


def span_length(primary_radius, secondary_radius, center_distance):
    """Length of one straight (free) span, ``sqrt(C^2 - (r_s - r_p)^2)`` in m.

    Examples
    --------
    >>> span_length(0.03, 0.06, 0.05)
    0.04
    """
    scalar, (rp, rs, C) = _prep(primary_radius, secondary_radius, center_distance)
    belt_length(rp, rs, C)  # validation only
    d = np.abs(rs - rp)
    return _out(np.sqrt((C - d) * (C + d)), scalar)


def _check_half_angle(beta):
    beta = np.asarray(beta, dtype=float)
    _require(~((beta > 0) & (beta < np.pi / 2)), "half angle must be in (0, pi/2) rad",
             unit="rad", half_angle=beta)


def radius_from_travel(travel, radius_at_deadzone, half_angle, deadzone=0.0, direction=1.0):
    """Pitch radius of a pulley with one moving sheave from the sheave travel.

    A rigid belt section of face half-angle ``beta`` in a groove with one moving face moves
    radially ``ds / (2 tan beta)`` per axial travel ``ds``:
    ``r = r0 + direction * max(s - deadzone, 0) / (2 tan beta)``. Primary: ``direction=+1``
    (closing pushes the belt out); secondary: ``direction=-1`` and ``r0`` its max radius.
    Within the dead zone (sheave not yet touching the belt) the radius stays ``r0``.

    Examples
    --------
    >>> r = radius_from_travel(19.05e-3, 0.0362077, 0.200712864, deadzone=2.4892e-3)
    >>> round(r, 6)  # validation case 2, full primary travel
    0.076907
    >>> radius_from_travel(1e-3, 0.0362077, 0.2, deadzone=2.4892e-3)  # in the dead zone
    0.0362077
    """
    _check_half_angle(half_angle)
    return _map(lambda s, r0, beta, dz, k: r0 + k * np.maximum(s - dz, 0.0) / (2 * np.tan(beta)),
                travel, radius_at_deadzone, half_angle, deadzone, direction)


def travel_from_radius(radius, radius_at_deadzone, half_angle, deadzone=0.0, direction=1.0):
    """Sheave travel giving a pitch radius: ``deadzone + 2 tan(beta) (r - r0) / direction``.

    The inverse of :func:`radius_from_travel` for travel ``>= deadzone`` (for
    ``direction = +-1`` the same as ``deadzone + 2 tan(beta) * direction * (r - r0)``). At
    ``r = r0`` it returns the end of the dead zone; radii on the wrong side of ``r0`` give
    travel below the dead zone (no sheave position reaches them).

    Examples
    --------
    >>> s = travel_from_radius(0.076907166, 0.0362077, 0.200712864, deadzone=2.4892e-3)
    >>> round(s * 1e3, 4)  # mm
    19.05
    """
    _check_half_angle(half_angle)
    _require(np.asarray(direction) == 0, "direction must be non-zero (+1 primary, -1 "
             "secondary)", unit="", direction=direction)
    return _map(lambda r, r0, beta, dz, k: dz + 2.0 * np.tan(beta) * (r - r0) / k,
                radius, radius_at_deadzone, half_angle, deadzone, direction)


def outer_radius(pitch_radius, cord_depth):
    """Radius of the belt's outer surface, ``cord_depth`` above the pitch (cord) line."""
    return _map(np.add, pitch_radius, cord_depth)


def pitch_radius(outer_radius, cord_depth):
    """Pitch (cord-line) radius, ``cord_depth`` below the belt's outer surface."""
    return _map(np.subtract, outer_radius, cord_depth)


def pitch_length_from_outside(outside_length, cord_depth):
    """Pitch length from the outside length: ``L_out - 2 pi d``.

    Exact for an open belt: the two wraps add up to ``2 pi``, the straight spans are equal.

    Examples
    --------
    >>> round(pitch_length_from_outside(1.0, 2.54e-3), 6)
    0.984041
    """
    return _map(lambda Lo, d: Lo - 2.0 * np.pi * d, outside_length, cord_depth)


def outside_length_from_pitch(pitch_length, cord_depth):
    """Outside length from the pitch length: ``L + 2 pi d`` (inverse of the above)."""
    return _map(lambda L, d: L + 2.0 * np.pi * d, pitch_length, cord_depth)


def ratio_from_radii(primary_radius, secondary_radius):
    """Geometric ratio ``r_s / r_p`` (> 1 is an underdrive, the "low" end)."""
    return _map(lambda rp, rs: rs / rp, primary_radius, secondary_radius)


@dataclass(frozen=True)
class RatioRange:
    """Ends of the ratio range; ``*_limited_by`` is ``"primary"`` or ``"secondary"``."""

    low_ratio: float
    high_ratio: float
    low_primary_radius: float
    low_secondary_radius: float
    high_primary_radius: float
    high_secondary_radius: float
    low_limited_by: str
    high_limited_by: str


def ratio_range(belt_length, center_distance, primary_min_radius, primary_max_radius,
                secondary_min_radius, secondary_max_radius):
    """Ratio range reachable with a belt between the radius stops of the two pulleys.

    Low end (large ratio): primary at its minimum unless the secondary would then exceed its
    maximum; then the secondary sits at its maximum and the primary follows from the belt.
    High end: the mirror (primary at its maximum unless the secondary would go below its
    minimum). When both stops are reached within 1e-12 relative, the primary is reported.

    Raises
    ------
    GeometryError
        ``min > max``, "belt too long", "belt too short", or the centre distance is too
        small for these radii; the message gives the numbers in m and in inches.

    Examples
    --------
    >>> rr = ratio_range(0.953262, 0.251617, 0.0362077, 0.076907, 0.03, 0.1016)
    >>> round(rr.low_ratio, 3), round(rr.high_ratio, 4), rr.high_limited_by
    (2.806, 0.8607, 'primary')
    """
    return _ratio_range(*(float(v) for v in (
        belt_length, center_distance, primary_min_radius, primary_max_radius,
        secondary_min_radius, secondary_max_radius)))


@functools.lru_cache(maxsize=256)
def _ratio_range(L, C, pmin, pmax, smin, smax) -> RatioRange:
    """:func:`ratio_range` on floats, remembered: a sweep's trials that do not vary the
    belt, the centre distance or the radius stops share it (a failure is not kept)."""
    if not all(np.isfinite([L, C, pmin, pmax, smin, smax])) or min(L, C, pmin, smin) <= 0:
        raise GeometryError(f"belt length {L} m, centre distance {C} m and radii "
                            f"{pmin}..{pmax}, {smin}..{smax} m must be finite and > 0")
    for name, a, b in (("primary", pmin, pmax), ("secondary", smin, smax)):
        if a > b:
            raise GeometryError(f"{name} min radius {_m_in(a)} > max radius {_m_in(b)}")
    head = f"belt length {_m_in(L)}, centre distance {_m_in(C)}"

    def other(r):
        x, short, long = _other_radius(np.float64(L), np.float64(C), np.float64(r))
        return float(x), bool(short), bool(long)

    def too_small():
        return GeometryError(f"centre distance too small: {head}: no radii within primary "
                             f"{_m_in(pmin)}..{_m_in(pmax)} and secondary {_m_in(smin)}.."
                             f"{_m_in(smax)} close the belt with |r_s - r_p| < C")

    ends = []
    # low end: primary at its minimum stop unless the secondary would exceed its maximum;
    # high end: primary at its maximum unless the secondary would go below its minimum
    for p_stop, s_fail, s_clamp, sgn, word in ((pmin, smin, smax, 1.0, "short"),
                                               (pmax, smax, smin, -1.0, "long")):
        rs, short, long = other(p_stop)
        fail, clamp = (short, long) if sgn > 0 else (long, short)
        if fail or sgn * (s_fail - rs) > _TIE * s_fail:
            need = (f"{'less' if sgn > 0 else 'more'} than "
                    f"{_m_in(max(p_stop - sgn * C, 0.0))}") if fail else _m_in(rs)
            lim = ("minimum", "<") if sgn > 0 else ("maximum", ">")
            raise GeometryError(f"belt too {word}: {head}: even at the primary {lim[0]} radius"
                                f" {_m_in(p_stop)} the secondary would need {need} {lim[1]} "
                                f"its {lim[0]} {_m_in(s_fail)}")
        if clamp or sgn * (rs - s_clamp) > _TIE * s_clamp:
            rp, short2, long2 = other(s_clamp)
            if (short2 if sgn > 0 else long2) or not np.isfinite(rp):
                raise too_small()
            ends.append((rp, s_clamp, "secondary"))
        else:
            ends.append((p_stop, min(max(rs, smin), smax), "primary"))
    low, high = ends
    return RatioRange(low_ratio=low[1] / low[0], high_ratio=high[1] / high[0],
                      low_primary_radius=low[0], low_secondary_radius=low[1],
                      high_primary_radius=high[0], high_secondary_radius=high[1],
                      low_limited_by=low[2], high_limited_by=high[2])
