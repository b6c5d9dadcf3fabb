"""Ramp and cam-face height profiles h(x) for roller-and-ramp flyweight mechanisms.

A :class:`RampProfile` is a height ``h`` (m) against a position ``x`` (m) along a
ramp or a flyweight's cam face, built from segments laid end to end:

* :func:`linear_segment` - length with start/end heights, or with a slope angle;
* :func:`quadratic_segment` / :func:`polynomial_segment` - ``a x^2 + b x + c`` (or any
  power series) in the segment's own coordinate or in the ramp's coordinate. The Baja
  GX9 scan (docs/validation.md, the Terps 2024 car: linear 17.5 -> 16.475 mm
  over 0..5 mm, then ``h = 0.01 x^2 - 0.805 x + 20.25`` in mm with x from the ramp start)
  is :func:`gx9_ramp_profile`;
* :func:`circular_segment` - a circular arc whose surface tangent turns uniformly with
  arc length from a start to an end angle; ``length`` is its extent along x. This is the
  cinder-cvt convention: the end curvature of its C3 transition (-14.0424 1/m) is exactly
  ``h''`` of such an arc (35 -> 20 deg over 30 mm of x) at 35 deg;
* :func:`table_segment` - measured (x, h) points joined by PCHIP.

``height``, ``slope`` (dh/dx) and ``second_derivative`` are vectorised. Segments that
do not meet (gap > 1e-9 m) are an error unless ``allow_steps``. :meth:`RampProfile.ground`
returns the profile with material removed over a range - the thesis's "as little as
twenty-five thousandths of an inch off the cam can change engine speeds by as much as
500 RPMs" (seed thesis, section 2.2.3, cam curvature / engagement phase) as a setup
change. :meth:`RampProfile.closest_point` gives the foot of the perpendicular from
points to the surface, which the flyweight models use for roller tangency.

All numbers are SI floats (m, rad).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from cvtlab.errors import SetupError
from cvtlab.numerics import Pchip, brent

GAP_TOLERANCE = 1e-9  # m, largest height mismatch between two segments that still joins
_Fn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Segment:
    """One piece of a :class:`RampProfile` (build it with the ``*_segment`` functions).

    Attributes
    ----------
    kind : str
        ``"linear"``, ``"polynomial"``, ``"circular"`` or ``"table"``.
    length : float
        Extent along x, m.
    params : dict
        The defining numbers, as given.
    """

    kind: str
    length: float
    params: dict = field(default_factory=dict)

    def _resolve(self, x0: float, h_prev: float) -> tuple[_Fn, float | None]:
        """Return (h, h', h'') as a function of absolute x and the absolute start height.

        The start height is ``None`` when the segment continues from ``h_prev``.
        """
        p = self.params
        if self.kind == "linear":
            h0 = p["start_height"]
            base = h_prev if h0 is None else h0
            k = math.tan(p["angle"]) if p["angle"] is not None else (
                (p["end_height"] - base) / self.length)
            return (lambda x: (base + k * (x - x0), np.full_like(x, k), np.zeros_like(x))), h0
        if self.kind == "polynomial":
            c = np.asarray(p["coefficients"], dtype=float)
            org = x0 if p["origin"] == "segment" else 0.0
            d1, d2 = np.polynomial.polynomial.polyder(c), np.polynomial.polynomial.polyder(c, 2)
            pv = np.polynomial.polynomial.polyval
            shift = 0.0
            h0 = float(pv(x0 - org, c))
            if p["relative"]:
                shift, h0 = h_prev - h0, None
            return (lambda x: (pv(x - org, c) + shift, pv(x - org, d1), pv(x - org, d2))), h0
        if self.kind == "circular":
            a0, a1 = p["start_angle"], p["end_angle"]
            h0 = p["start_height"]
            base = h_prev if h0 is None else h0
            s0 = math.sin(a0)
            R = self.length / (math.sin(a1) - s0)

            def arc(x):
                phi = np.arcsin(np.clip(s0 + (x - x0) / R, -1.0, 1.0))
                c = np.cos(phi)
                return base + R * (math.cos(a0) - c), np.tan(phi), 1.0 / (R * c**3)
            return arc, h0
        # table
        xs, hs = np.asarray(p["x"], float), np.asarray(p["h"], float)
        if p["origin"] == "ramp" and abs(xs[0] - x0) > GAP_TOLERANCE:
            raise SetupError(f"table segment starts at x = {xs[0]:.6g} m but the ramp "
                             f"reaches it at x = {x0:.6g} m", key="ramp.table.x",
                             value=float(xs[0]))
        xs = xs - xs[0]
        shift, h0 = 0.0, float(hs[0])
        if p["relative"]:
            shift, h0 = h_prev - hs[0], None
        pc = Pchip(xs, hs + shift)
        p1, p2 = pc.derivative(1), pc.derivative(2)
        return (lambda x: (pc(x - x0), p1(x - x0), p2(x - x0))), h0


def _positive(value: float, key: str) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise SetupError("expected a finite length > 0 m", key=key, value=value)
    return value


def linear_segment(length: float, start_height: float | None = None,
                   end_height: float | None = None, *, angle: float | None = None) -> Segment:
    """A straight segment.

    Parameters
    ----------
    length : float
        Extent along x, m.
    start_height : float, optional
        Height at the start, m; ``None`` continues from the previous segment.
    end_height : float, optional
        Height at the end, m (give this or ``angle``).
    angle : float, optional
        Slope angle, rad: ``dh/dx = tan(angle)``.
    """
    length = _positive(length, "ramp.linear.length")
    if (end_height is None) == (angle is None):
        raise SetupError("give exactly one of end_height and angle", key="ramp.linear",
                         value={"end_height": end_height, "angle": angle})
    if angle is not None and not abs(angle) < math.pi / 2:
        raise SetupError("slope angle must be within (-90, 90) deg", key="ramp.linear.angle",
                         value=angle)
    return Segment("linear", length, {"start_height": start_height, "end_height": end_height,
                                      "angle": angle})


def polynomial_segment(length: float, coefficients: Sequence[float], *, origin: str = "segment",
                       relative: bool = False) -> Segment:
    """A power series ``h = c0 + c1 t + c2 t^2 + ...`` (lowest order first).

    Parameters
    ----------
    length : float
        Extent along x, m.
    coefficients : sequence of float
        SI coefficients (``c_i`` in m^(1-i)).
    origin : {"segment", "ramp"}
        ``t`` is measured from the segment's start or from the ramp's x = 0.
    relative : bool
        If true, the series is shifted to start at the previous segment's end height.
    """
    length = _positive(length, "ramp.polynomial.length")
    if origin not in ("segment", "ramp"):
        raise SetupError("origin must be 'segment' or 'ramp'", key="ramp.polynomial.origin",
                         value=origin)
    return Segment("polynomial", length, {"coefficients": tuple(float(c) for c in coefficients),
                                          "origin": origin, "relative": bool(relative)})


def quadratic_segment(length: float, a: float, b: float, c: float | None = None, *,
                      origin: str = "ramp") -> Segment:
    """``h = a x^2 + b x + c`` (SI: a in 1/m, b dimensionless, c in m).

    With ``origin="ramp"`` x is the ramp coordinate (the Baja form, x from the ramp
    start); with ``origin="segment"`` it is measured from the segment start. ``c=None``
    continues from the previous segment's end height.
    """
    return polynomial_segment(length, (0.0 if c is None else c, b, a), origin=origin,
                              relative=c is None)


def circular_segment(length: float, start_angle: float, end_angle: float, *,
                     start_height: float | None = None) -> Segment:
    """A circular arc whose tangent angle turns uniformly with arc length.

    Parameters
    ----------
    length : float
        Extent along x, m (not the arc length).
    start_angle, end_angle : float
        Surface tangent angles, rad, ``dh/dx = tan(angle)``; within (-90, 90) deg.
    start_height : float, optional
        Height at the start, m; ``None`` continues from the previous segment.
    """
    length = _positive(length, "ramp.circular.length")
    for name, a in (("start_angle", start_angle), ("end_angle", end_angle)):
        if not abs(a) < math.pi / 2:
            raise SetupError("angle must be within (-90, 90) deg", key=f"ramp.circular.{name}",
                             value=a)
    if math.isclose(math.sin(start_angle), math.sin(end_angle), rel_tol=0, abs_tol=1e-15):
        return linear_segment(length, start_height, angle=start_angle)
    return Segment("circular", length, {"start_angle": float(start_angle),
                                        "end_angle": float(end_angle),
                                        "start_height": start_height})


def table_segment(x: Sequence[float], h: Sequence[float], *, origin: str = "segment",
                  relative: bool = False) -> Segment:
    """Measured points joined by PCHIP (monotone where the data are).

    Parameters
    ----------
    x, h : sequence of float
        Positions (strictly increasing) and heights, m.
    origin : {"segment", "ramp"}
        ``"ramp"``: x are ramp coordinates and must start where the previous segment ends.
    relative : bool
        Shift the heights to start at the previous segment's end height.
    """
    xs, hs = np.asarray(x, float), np.asarray(h, float)
    if xs.ndim != 1 or xs.shape != hs.shape or xs.size < 2 or np.any(np.diff(xs) <= 0):
        raise SetupError("table needs >= 2 points with strictly increasing x",
                         key="ramp.table.x", value=xs.tolist())
    return Segment("table", float(xs[-1] - xs[0]), {"x": tuple(xs), "h": tuple(hs),
                                                    "origin": origin, "relative": relative})


def _frozen(value):
    """``value`` (numbers, strings, None, dicts, sequences, arrays) as a hashable tuple."""
    if isinstance(value, dict):
        return tuple(sorted((k, _frozen(v)) for k, v in value.items()))
    if isinstance(value, np.ndarray):
        return ("array", value.shape, value.dtype.str, value.tobytes())
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    return value


def _smootherstep(t: np.ndarray):
    t = np.clip(t, 0.0, 1.0)
    return (t**3 * (10 - 15 * t + 6 * t * t), 30 * t * t * (1 - t) ** 2,
            60 * t * (1 - t) * (1 - 2 * t))


class RampProfile:
    """Height profile h(x) along a ramp or cam face, from segments laid end to end.

    Parameters
    ----------
    segments : sequence of Segment
        Built with :func:`linear_segment`, :func:`quadratic_segment`,
        :func:`polynomial_segment`, :func:`circular_segment`, :func:`table_segment`.
    start : float
        x at which the first segment begins, m.
    start_height : float
        Height at ``start`` for a first segment that does not give its own, m.
    allow_steps : bool
        Accept height gaps > 1e-9 m between segments (a step's wall is not a contact
        surface for :meth:`closest_point`).
    name : str
        Label for messages and reports.

    Examples
    --------
    >>> p = gx9_ramp_profile()
    >>> round(float(p.height(0.020)) * 1e3, 6)
    8.15
    """

    def __init__(self, segments: Sequence[Segment], *, start: float = 0.0,
                 start_height: float = 0.0, allow_steps: bool = False, name: str = "",
                 _grinds: tuple = ()):
        if not segments:
            raise SetupError("a ramp profile needs at least one segment", key="ramp.segments",
                             value=[])
        self.segments = tuple(segments)
        self.name, self.allow_steps = name, allow_steps
        self.grinds = tuple(_grinds)
        self._given = (float(start), float(start_height))
        self._fns: list[_Fn] = []
        bounds = [float(start)]
        h_prev = float(start_height)
        for i, seg in enumerate(self.segments):
            fn, h0 = seg._resolve(bounds[-1], h_prev)
            if h0 is not None and i > 0 and abs(h0 - h_prev) > GAP_TOLERANCE and not allow_steps:
                raise SetupError(
                    f"segment {i} ({seg.kind}) starts at height {h0 * 1e3:.6g} mm but segment "
                    f"{i - 1} ends at {h_prev * 1e3:.6g} mm (gap {abs(h0 - h_prev):.3g} m > "
                    f"{GAP_TOLERANCE} m); pass allow_steps=True for a deliberate step",
                    key=f"ramp.segments[{i}]", value=h0)
            self._fns.append(fn)
            bounds.append(bounds[-1] + seg.length)
            h_prev = float(fn(np.array([bounds[-1]]))[0][0])
        self.breaks = np.array(bounds)

    @property
    def key(self) -> tuple:
        """What defines the profile, by value (hashable): two profiles with equal keys
        have the same h(x), so a solve on one holds for the other."""
        return (tuple((seg.kind, seg.length, _frozen(seg.params)) for seg in self.segments),
                self._given, self.allow_steps, self.grinds)

    # -- evaluation ---------------------------------------------------------------------
    @property
    def start(self) -> float:
        """First x of the profile, m."""
        return float(self.breaks[0])

    @property
    def end(self) -> float:
        """Last x of the profile, m."""
        return float(self.breaks[-1])

    def _grind_terms(self, x: np.ndarray):
        g0, g1, g2 = np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)
        for a, b, depth, blend in self.grinds:
            w = ((x >= a) & (x <= b)).astype(float)
            w1, w2 = np.zeros_like(x), np.zeros_like(x)
            for sgn, t in ((1.0, (x - (a - blend)) / blend), (-1.0, ((b + blend) - x) / blend)):
                m = (t > 0) & (t < 1)
                s0, s1, s2 = _smootherstep(t[m])
                w[m], w1[m], w2[m] = s0, sgn * s1 / blend, s2 / blend**2
            g0, g1, g2 = g0 + depth * w, g1 + depth * w1, g2 + depth * w2
        return g0, g1, g2

    def _eval_piece(self, k: int, x: np.ndarray):
        h, h1, h2 = self._fns[k](x)
        if self.grinds:
            g0, g1, g2 = self._grind_terms(x)
            h, h1, h2 = h - g0, h1 - g1, h2 - g2
        return h, h1, h2

    def _eval(self, x, order: int) -> np.ndarray:
        xa = np.asarray(x, dtype=float)
        flat = np.clip(xa.ravel(), self.breaks[0], self.breaks[-1])
        idx = np.clip(np.searchsorted(self.breaks, flat, side="right") - 1, 0,
                      len(self.segments) - 1)
        out = np.empty_like(flat)
        for k in np.unique(idx):
            m = idx == k
            out[m] = self._eval_piece(int(k), flat[m])[order]
        return out.reshape(xa.shape) if xa.ndim else out[0]

    def height(self, x):
        """Height h(x), m (x outside the profile is clipped to its ends)."""
        return self._eval(x, 0)

    def slope(self, x):
        """Slope dh/dx (dimensionless)."""
        return self._eval(x, 1)

    def second_derivative(self, x):
        """d^2h/dx^2, 1/m."""
        return self._eval(x, 2)

    # -- setup changes ------------------------------------------------------------------
    def ground(self, start: float, end: float, depth: float, *,
               blend: float | None = None) -> RampProfile:
        """Return a copy with ``depth`` of material removed over [start, end].

        The height is lowered by exactly ``depth`` on [start, end] and blends back to
        the original over ``blend`` on each side with a C2 smootherstep
        (``6t^5 - 15t^4 + 10t^3``); outside ``[start - blend, end + blend]`` nothing
        changes.

        Parameters
        ----------
        start, end : float
            Range ground to the full depth, m.
        depth : float
            Material removed, m (0.025 in = 0.635e-3 m in the thesis).
        blend : float, optional
            Width of each transition, m; default ``10 * depth``.
        """
        depth = _positive(depth, "ramp.ground.depth")
        if not (math.isfinite(start) and math.isfinite(end) and start < end):
            raise SetupError("grind range needs start < end", key="ramp.ground.end",
                             value=(start, end))
        if end < self.start or start > self.end:
            raise SetupError(f"grind range [{start:.6g}, {end:.6g}] m misses the profile "
                             f"[{self.start:.6g}, {self.end:.6g}] m", key="ramp.ground.start",
                             value=start)
        blend = _positive(10.0 * depth if blend is None else blend, "ramp.ground.blend")
        return RampProfile(self.segments, start=self.start,
                           start_height=float(self._fns[0](np.array([self.start]))[0][0]),
                           allow_steps=self.allow_steps, name=self.name,
                           _grinds=self.grinds + ((float(start), float(end), depth, blend),))

    # -- geometry -----------------------------------------------------------------------
    def _pieces(self, max_piece: float):
        knots = set(self.breaks.tolist())
        for a, b, _, blend in self.grinds:
            knots.update(k for k in (a - blend, a, b, b + blend) if self.start < k < self.end)
        knots = np.array(sorted(knots))
        for a, b in zip(knots[:-1], knots[1:], strict=True):
            k = int(np.clip(np.searchsorted(self.breaks, 0.5 * (a + b)) - 1, 0,
                            len(self.segments) - 1))
            n = max(1, math.ceil((b - a) / max_piece))
            edges = np.linspace(a, b, n + 1)
            for lo, hi in zip(edges[:-1], edges[1:], strict=True):
                yield float(lo), float(hi), k

    def _foot_equation(self, k: int, x: np.ndarray, X: np.ndarray, Y: np.ndarray):
        h, h1, h2 = self._eval_piece(k, x)
        return (x - X) + (h - Y) * h1, 1.0 + h1 * h1 + (h - Y) * h2

    def closest_point(self, px, py, *, max_piece: float | None = None):
        """Foot of the shortest segment from points (px, py) to the curve y = h(x).

        Solves ``(x - px) + (h(x) - py) h'(x) = 0`` by safeguarded Newton on each smooth
        piece (convex corners give the corner itself) and keeps the nearest.

        Parameters
        ----------
        px, py : array_like
            Point coordinates in the profile's frame, m (broadcast together).
        max_piece : float, optional
            Longest interval searched as one piece, m (default 1/8 of the profile).

        Returns
        -------
        x, h, distance : ndarray
            Foot position, foot height and the (unsigned) distance, m.
        """
        px, py = np.broadcast_arrays(np.asarray(px, float), np.asarray(py, float))
        shape = px.shape
        X, Y = px.ravel(), py.ravel()
        best = np.full(X.shape, np.inf)
        bx = np.full(X.shape, self.start)
        span = self.end - self.start
        for a, b, k in self._pieces(max_piece or span / 8.0):
            ga = self._foot_equation(k, np.full_like(X, a), X, Y)[0]
            gb = self._foot_equation(k, np.full_like(X, b), X, Y)[0]
            x = np.where(ga >= 0, a, np.where(gb <= 0, b, np.nan))
            inner = np.isnan(x)
            if inner.any():
                Xi, Yi = X[inner], Y[inner]
                lo, hi = np.full(Xi.shape, a), np.full(Xi.shape, b)
                xi = np.clip(Xi, a, b)
                for _ in range(60):
                    gx, dg = self._foot_equation(k, xi, Xi, Yi)
                    lo, hi = np.where(gx < 0, xi, lo), np.where(gx > 0, xi, hi)
                    with np.errstate(divide="ignore", invalid="ignore"):
                        xn = xi - gx / dg
                    bad = ~((xn >= lo) & (xn <= hi)) | ~(dg > 0)
                    xn = np.where(bad, 0.5 * (lo + hi), xn)
                    done = np.max(np.abs(xn - xi)) <= 1e-13 * max(abs(a), abs(b), 1e-3)
                    xi = xn
                    if done:
                        break
                x[inner] = xi
            h = self._eval_piece(k, x)[0]
            d2 = (X - x) ** 2 + (Y - h) ** 2
            better = d2 < best
            best, bx = np.where(better, d2, best), np.where(better, x, bx)
        return (bx.reshape(shape), self.height(bx).reshape(shape),
                np.sqrt(best).reshape(shape))

    def __repr__(self) -> str:
        kinds = ", ".join(s.kind for s in self.segments)
        extra = f", {len(self.grinds)} grind(s)" if self.grinds else ""
        return (f"RampProfile({self.name or 'unnamed'}: x {self.start:.6g}..{self.end:.6g} m,"
                f" [{kinds}]{extra})")


def _signed_distance(profile: RampProfile, X, Y):
    """Distance to the curve, negative below it (only within its x range)."""
    fx, fh, dist = profile.closest_point(X, Y)
    below = (X >= profile.start) & (X <= profile.end) & (Y <= profile.height(X))
    sign = np.where(below, -1.0, 1.0)
    return sign * dist, fx, fh, dist, sign


def solve_roller_contact(profile: RampProfile, r_roller: float, centre, travel, theta_range,
                         keys: dict) -> dict:
    """Arm angle at each travel at which a roller circle touches ``profile``.

    Tangency means: the distance from the roller centre to the curve y = h(x)
    (:meth:`RampProfile.closest_point`, so convex corners are rolled over) equals the
    roller radius, the roller on the +y side. A coarse scan over theta at up to 33
    travels brackets the first contact met as theta grows from ``theta_range[0]`` (the
    arm swinging out); vectorised Newton on all travels then converges it (residual
    ~1e-17 m), with a per-point scan + Brent fallback.

    Parameters
    ----------
    profile : RampProfile
        Ramp or cam face, in its own (x, y) frame.
    r_roller : float
        Roller radius, m.
    centre : callable
        ``centre(theta, s) -> (X, Y, X_theta, Y_theta, X_s, Y_s)``: the roller centre in
        the profile frame and its partial derivatives (vectorised).
    travel : ndarray
        Sheave travels, m.
    theta_range : (float, float)
        Arm angles scanned, rad.
    keys : dict
        Names for errors: ``surface`` (str) and ``(key, value)`` pairs ``start``, ``end``
        (contact runs off that end), ``interfere`` (overlap with the arm folded),
        ``reach`` (no contact at all).

    Returns
    -------
    dict
        ``theta``, contact ``x``, unit normal ``nx, ny`` (surface -> roller centre),
        ``residual`` (m) and ``dtheta_ds`` = -(n . dP/ds) / (n . dP/dtheta) (implicit
        function theorem on the tangency condition; valid at corners too).
    """
    s = np.asarray(travel, float)
    lo, hi = theta_range
    ik = np.unique(np.linspace(0, s.size - 1, min(33, s.size)).round().astype(int))
    th = np.linspace(lo, hi, 121)
    D = _signed_distance(profile, *centre(th[None, :], s[ik, None])[:2])[0] - r_roller
    theta_k = np.empty(ik.size)
    for j, i in enumerate(ik):
        theta_k[j] = _first_crossing(th, D[j], s[i], keys, j > 0)
    theta = np.interp(s, s[ik], theta_k)
    for _ in range(40):
        X, Y, Xt, Yt, _, _ = centre(theta, s)
        sd, fx, fh, dist, sign = _signed_distance(profile, X, Y)
        res = sd - r_roller
        slope = sign * ((X - fx) * Xt + (Y - fh) * Yt) / dist
        theta = theta - np.clip(res / np.where(slope == 0, -1.0, slope), -0.05, 0.05)
        if np.max(np.abs(res)) < 1e-14:
            break
    for i in np.flatnonzero(~(np.abs(res) < 1e-12)):  # robust fallback, point by point
        def f(t, i=i):
            return _signed_distance(profile, *centre(np.array([t]), s[i:i + 1])[:2])[0][0] \
                - r_roller
        fine = np.linspace(lo, hi, 2001)
        vals = _signed_distance(profile, *centre(fine, np.full_like(fine, s[i]))[:2])[0]
        t0 = _first_crossing(fine, vals - r_roller, s[i], keys, True)
        j = np.searchsorted(fine, t0)
        theta[i] = brent(f, fine[j - 1], fine[j], xtol=1e-16, rtol=1e-15)
    X, Y, Xt, Yt, Xs, Ys = centre(theta, s)
    sd, fx, fh, dist, sign = _signed_distance(profile, X, Y)
    nx, ny = (X - fx) / dist, (Y - fh) / dist
    tol = 1e-12 * max(1.0, profile.end - profile.start)
    for at, key in ((fx <= profile.start + tol, keys["start"]), (fx >= profile.end - tol,
                                                                   keys["end"])):
        if at.any():
            i = int(np.flatnonzero(at)[0])
            raise SetupError(
                f"at travel {s[i] * 1e3:.4g} mm the roller touches the end of the "
                f"{keys['surface']} (x = {fx[i] * 1e3:.4g} mm): the profile does not cover "
                f"the roller's path", key=key[0], value=key[1])
    dtds = -(nx * Xs + ny * Ys) / (nx * Xt + ny * Yt)
    return {"theta": theta, "x": fx, "nx": nx, "ny": ny, "residual": sd - r_roller,
            "dtheta_ds": dtds}


def _first_crossing(th, d, s, keys, assembled_before):
    if not d[0] > 0:
        k, v = keys["interfere"]
        raise SetupError(f"at travel {s * 1e3:.4g} mm the roller overlaps the "
                         f"{keys['surface']} even with the arm folded in", key=k, value=v)
    m = np.flatnonzero((d[:-1] > 0) & (d[1:] <= 0))
    if m.size == 0:  # if it touched at smaller travel it has run off the profile
        k, v = keys["end" if assembled_before else "reach"]
        raise SetupError(f"at travel {s * 1e3:.4g} mm the roller cannot reach the "
                         f"{keys['surface']} (closest gap {np.min(d) * 1e3:.4g} mm)"
                         + (": it has run off its end" if assembled_before else ""),
                         key=k, value=v)
    j = m[0]
    return th[j] + (th[j + 1] - th[j]) * d[j] / (d[j] - d[j + 1])


def gx9_ramp_profile(length: float = 0.040) -> RampProfile:
    """The Gaged GX9 primary ramp as scanned by Terps Racing (Baja 2024).

    ``h`` = 17.5 -> 16.475 mm linear over x = 0..5 mm, then
    ``h = 0.01 x^2 - 0.805 x + 20.25`` (mm, x from the ramp start). Source:
    docs/validation.md (the Terps 2024 car). The team gives no end of the
    ramp; ``length`` (default 40 mm, just short of the parabola's vertex at 40.25 mm)
    is an assumption and covers the roller's path over the 0.8 in sheave travel.
    Note the slope jumps at x = 5 mm (-0.205 -> -0.705): a convex corner the roller
    rolls over.
    """
    return RampProfile([linear_segment(0.005, 0.0175, 0.016475),
                        quadratic_segment(length - 0.005, 10.0, -0.805, 0.02025)],
                       name="Gaged GX9 primary ramp (Terps 2024 scan)")
