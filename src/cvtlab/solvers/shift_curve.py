"""Quasi-static shift curve: engine speed vs vehicle speed from the clutch hardware.

At each vehicle speed the sheaves are in force balance (:class:`~cvtlab.physics.cvt.
CvtModel`), the ratio is inside its stops, and the engine torque (full-throttle curve x
throttle) drives the belt. Thesis section 2.1.1 (Figure 3) and 2.2.3 (Figure 13) name
the phases, which the solver reports per point:

``free``        v = 0, engine from idle to engagement (flyweights below the spring preload)
``slip``        the primary clamp cannot hold the torque: belt slips, engine held at the
                speed where torque = capacity 2 mu r_p F / cos(beta) (clutching, C)
``low``         belt locked on the low-ratio line (running)
``shift``       sheaves moving: the primary balance F_fw - F_spring = F_p,req (E -> F)
``overdrive``   on the high-ratio line
``governor``    engine at the governed speed (torque cut)

Two load modes. ``accelerate`` (default): the belt carries the engine torque at the
throttle given and the surplus accelerates the vehicle; the curve ends at the top speed,
where tractive force = road load. ``steady``: the belt carries only the road load at each
speed (cruise at part throttle; grade or payload raise it): the operating line of a
vehicle holding speed. A heavier load in ``steady`` mode shows the backshift.

Upshift (``direction="up"``) and backshift (``"down"``) differ by the helix button friction
(tan(theta -/+ atan mu), docs/physics.md).
"""

from __future__ import annotations

import numpy as np

from cvtlab.constants import MPH, RPM
from cvtlab.errors import SetupError, SolverError
from cvtlab.model import Conditions, Drive
from cvtlab.numerics import brent
from cvtlab.physics.cvt import CvtModel
from cvtlab.results import Result
from cvtlab.roots import solve_bracketed

PHASES = ("free", "slip", "low", "shift", "overdrive", "governor")
#: Tolerances of the balances (relative, absolute): the primary travel at each shifting
#: point, m, and the engine speed of a slipping launch, rad/s. A root lies within them of
#: the exact balance of the tabulated model. 1e-14 m of travel (1e-11 mm) keeps engine
#: speeds to ~1e-13 whatever bracket a point starts from (a frictionless upshift and
#: backshift, bracketed differently, agree to 1e-12); the sheave forces balance to 1e-11.
TRAVEL_TOLERANCE = (0.0, 1e-14)
SPEED_TOLERANCE = (1e-12, 1e-9)
#: Travel nodes of the batch balance behind a full-throttle upshift's shift ends
REFINE_NODES = 81


class ShiftCurve(Result):
    """Engine speed vs vehicle speed with the CVT state at every point.

    ``columns``: vehicle_speed_mps, vehicle_speed_mph, engine_speed_rpm,
    secondary_speed_rpm, wheel_speed_rpm, cvt_ratio, primary_travel_mm,
    secondary_travel_mm, primary_clamp_n (available), primary_required_clamp_n,
    secondary_clamp_n, tight_tension_n, slack_tension_n, centrifugal_tension_n (the split by
    creep theory at the clamp that sets the level, whatever the closure), slip_margin (1 - active
    arc / smaller wrap: 1 at no load, 0 at gross slip), secondary_slips (0/1: the secondary's
    clamp cannot hold the pull), primary_capacity_nm, belt_torque_nm, engine_power_kw,
    ground_power_kw, tractive_force_n, road_load_n, efficiency, force_residual (relative), phase.
    ``summary``: engagement_speed_rpm, launch_speed_rpm, lock_up_vehicle_speed_mps,
    shift_out_speed_rpm, shift_out_vehicle_speed_mps, held_shift_speed_rpm,
    held_shift_spread_rpm, shift_end_vehicle_speed_mps, top_vehicle_speed_mps,
    top_speed_engine_rpm, overrev_at_top_speed_rpm, power_band_share, ...
    """

    def plot(self, path=None, **kwargs):
        """Thesis-style engine rpm vs vehicle speed (forwards to :mod:`cvtlab.plotting`)."""
        from cvtlab.plotting.shift_curve import plot_shift_curve

        return plot_shift_curve(self, path, **kwargs)

    def engine_speed_at(self, vehicle_speed):
        """Engine speed (rpm) at vehicle speeds (m/s), interpolated on the moving part."""
        v, w = self["vehicle_speed_mps"], self["engine_speed_rpm"]
        moving = v > 0
        return np.interp(vehicle_speed, v[moving], w[moving])

    def launch_trace(self, step: float = 0.01) -> dict | None:
        """The full-throttle launch along this curve as a time series, or None.

        A vehicle that follows the quasi-static curve accelerates at ``dv/dt = (F_tractive -
        F_road) / m_eq`` with ``m_eq = G^2 eta J_v / r_w^2`` (``J_v`` the driven inertia on
        the secondary shaft): the time at each point is ``t(v) = int dv / a``, up to where
        the surplus force has fallen below 0.1 % of its largest value (top speed is reached
        only asymptotically). Only an ``accelerate`` upshift curve is a launch (None
        otherwise). The columns are those of a logged run (``time_s``,
        ``engine_speed_rpm``, ``wheel_speed_rpm``, ``vehicle_speed_mps``, ``cvt_ratio``),
        so :func:`cvtlab.metrics.run_metrics` measures a curve exactly as it measures a log.
        """
        meta = self.meta
        if meta.get("mode") != "accelerate" or meta.get("direction") != "up" or \
                meta.get("driven_inertia_kg_m2") is None:
            return None
        G, r_w, eta = meta["reduction"], meta["wheel_radius_m"], meta["efficiency"]
        m_eq = G * G * eta * meta["driven_inertia_kg_m2"] / (r_w * r_w)
        v = self["vehicle_speed_mps"][2:]  # from the launch point (v = 0, slipping) on
        surplus = (self["tractive_force_n"] - self["road_load_n"])[2:]
        fading = np.flatnonzero(surplus <= 1e-3 * max(float(surplus.max()), 1e-300))
        last = int(fading[0]) if fading.size else v.size
        if last < 2:
            return None
        v, a = v[:last], surplus[:last] / m_eq
        t = np.concatenate(([0.0], np.cumsum(0.5 * (1.0 / a[1:] + 1.0 / a[:-1]) * np.diff(v))))
        grid = np.arange(0.0, t[-1], step)
        columns = {"time_s": grid}
        for name in ("engine_speed_rpm", "wheel_speed_rpm", "vehicle_speed_mps", "cvt_ratio"):
            columns[name] = np.interp(grid, t, self[name][2:2 + last])
        return columns


class _FullThrottle:
    """The belt torque of ``accelerate`` mode: the engine's at the throttle, whatever the
    vehicle speed and ratio. Its launch slip speed (:func:`_slip_speed`, the same at every
    vehicle speed) is kept once found: every solve of one curve needs it."""

    speed_independent = True  # depends on engine speed only

    def __init__(self, drive: Drive, throttle: float):
        self.drive, self.throttle = drive, throttle
        self.launch_slip = None

    def __call__(self, omega, v, ratio):
        return np.maximum(self.drive.engine_torque(omega, self.throttle), 0.0)


def _torque_demand(drive: Drive, mode: str, throttle: float):
    """Primary (belt) torque as a function of engine speed, vehicle speed and ratio."""
    if mode == "accelerate":
        return _FullThrottle(drive, throttle)
    if mode == "steady":
        return lambda omega, v, ratio: np.maximum(drive.load_torque(v), 0.0) / ratio
    raise SetupError("unknown load mode; expected 'accelerate' or 'steady'", key="mode",
                     value=mode)


def _slip_speed(model: CvtModel, drive: Drive, demand, v):
    """Engine speed where the primary's gross-slip capacity equals the demand at s_low
    (NaN where even the governed speed cannot hold it)."""
    s0 = model.low_travel
    ratio = model.ratio_at(s0)

    def gap(omega, speeds):
        return model.primary_capacity(omega, s0) - demand(omega, speeds, ratio)

    omega_lo = np.full_like(v, model.closing_speed())
    omega_hi = np.full_like(v, drive.max_speed)
    g_lo, g_hi = gap(omega_lo, v), gap(omega_hi, v)
    result = np.where(g_lo >= 0, omega_lo, np.nan)  # no demand: holds at engagement
    ok = (g_hi >= 0) & (g_lo < 0)
    relative, absolute = SPEED_TOLERANCE
    if v.size == 1 and ok[0]:  # one speed (the launch at full throttle): scalar Brent
        result[0] = brent(lambda w: float(gap(w, v)), omega_lo[0], omega_hi[0],
                          xtol=absolute, rtol=relative)
    elif np.any(ok):
        speeds = v[ok]
        result[ok] = solve_bracketed(lambda w, open_: gap(w, speeds[open_]), omega_lo[ok],
                                     omega_hi[ok], f_low=g_lo[ok], f_high=g_hi[ok],
                                     xtol=relative, atol=absolute, indexed=True)
    return result


def solve_shift_curve(model: CvtModel, drive: Drive, *, throttle: float = 1.0,
                      mode: str = "accelerate", direction: str = "up", points: int = 200,
                      top_speed: float | None = None) -> ShiftCurve:
    """Solve the quasi-static shift curve on ``points`` vehicle speeds from rest to top speed.

    Parameters
    ----------
    model : CvtModel
    drive : Drive
    throttle : float
        0 < throttle <= 1, scales the torque curve (``accelerate`` mode).
    mode : {"accelerate", "steady"}
    direction : {"up", "down"}
        Upshift or backshift (helix friction sign).
    points : int
        Vehicle speeds on the curve (plus the three standstill points).
    top_speed : float, optional
        End of the curve, m/s; default: where the vehicle stops accelerating
        (``accelerate``) or where full throttle can no longer hold the speed (``steady``).
    """
    if not 0.0 < throttle <= 1.0:
        raise SolverError(f"throttle must be in (0, 1], got {throttle}")
    sign = {"up": 1.0, "down": -1.0}.get(direction)
    if sign is None:
        raise SetupError("expected 'up' or 'down'", key="direction", value=direction)
    demand = _torque_demand(drive, mode, throttle)
    s0, s1 = model.low_travel, model.high_travel
    ratio_low, ratio_high = float(model.ratio_at(s0)), float(model.ratio_at(s1))
    omega_engage = model.closing_speed()  # F_fw = F_spring at s0, or across a dead zone
    if omega_engage >= drive.max_speed:
        raise SolverError("the clutch never engages: " + never_engages(
            omega_engage, drive.max_speed, drive.governed_speed))
    if top_speed is None:
        top_speed = _top_speed(model, drive, demand, throttle, sign, mode)
    speeds = np.linspace(0.0, top_speed, points)
    exact = None
    if mode == "accelerate" and sign > 0:  # the balance at travel nodes, for both the
        # summary's shift ends and the brackets of the curve's shifting points
        from cvtlab.solvers.shift_batch import shift_metrics_batch

        exact = shift_metrics_batch(model, drive, throttle=throttle, nodes=REFINE_NODES,
                                    held=False, node_speeds=True)
    state = _solve_at_speeds(model, drive, demand, speeds, sign, exact)
    curve = _assemble(model, drive, demand, throttle, sign, speeds, state, omega_engage,
                      exact)
    curve.meta.update(solver="shift_curve", mode=mode, direction=direction, throttle=throttle,
                      ratio_low=ratio_low, ratio_high=ratio_high, reduction=drive.reduction,
                      wheel_radius_m=drive.wheel_radius, efficiency=drive.efficiency,
                      driven_inertia_kg_m2=drive.driven_inertia)
    _held_shift_over_time(curve, drive)
    _warn_about(curve, drive, mode)
    return curve


def engages_below_idle(engage_rpm: float, idle_rpm: float) -> str:
    """The warning of a clutch that closes below idle (the curve's and the run's)."""
    return (f"the clutch engages at {engage_rpm:.0f} rpm, below the {idle_rpm:.0f} rpm idle: "
            "it drags at idle and the vehicle creeps (a stiffer or more preloaded spring, or "
            "lighter flyweights, raise it)")


def never_engages(closing_speed: float, max_speed: float, governed_speed: float) -> str:
    """Why a clutch never engages (rad/s in; the curve's error and the run's warning)."""
    return (f"the flyweights balance the spring preload at {closing_speed / RPM:.0f} rpm, "
            f"above the {max_speed / RPM:.0f} rpm the engine can reach (governed "
            f"{governed_speed / RPM:.0f} rpm and its droop); a lighter spring or heavier "
            "flyweights")


def _warn_about(curve, drive, mode):
    """Answers that are real but surprising, as warnings (and in ``meta['warnings']``)."""
    from cvtlab.errors import warn

    s, notes = curve.summary, []
    idle = drive.idle_speed / RPM
    if s["engagement_speed_rpm"] < idle:
        notes.append(engages_below_idle(s["engagement_speed_rpm"], idle))
    moving = (curve["vehicle_speed_mps"] > 0) & (curve["phase"] != "slip")
    below = moving & (curve["engine_speed_rpm"] < idle * (1 - 1e-9))
    if mode == "steady" and below.any():
        notes.append(f"holding speed under this load puts the engine below idle "
                     f"({curve['engine_speed_rpm'][below].min():.0f} rpm against {idle:.0f}) "
                     f"up to {curve['vehicle_speed_mps'][below].max():.1f} m/s: there the "
                     "idle governor holds idle and the belt slips")
    if s.get("secondary_slip_points"):
        notes.append(f"the secondary's clamp cannot hold the belt pull at "
                     f"{s['secondary_slip_points']} points (creep theory): the belt would "
                     "slip on the secondary there (more torsion preload or a lower helix "
                     "angle clamp harder)")
    curve.meta["warnings"] = notes
    for note in notes:
        warn(note)


def _held_shift_over_time(curve, drive):
    """A full-throttle upshift: the held shift speed and its spread as
    :func:`cvtlab.metrics.run_metrics` defines them for runs and logs (median over time in
    the shifting band, governed time left out), from :meth:`ShiftCurve.launch_trace`.
    Otherwise (steady, backshift) they stay the median over the curve's shift points."""
    from cvtlab.metrics import run_metrics

    trace = curve.launch_trace()
    if trace is None or curve.summary["held_shift_speed_rpm"] is None:
        return
    metrics = run_metrics(trace, reduction=drive.reduction, smooth_s=0.0,
                          ratio_range=(curve.meta["ratio_low"], curve.meta["ratio_high"]),
                          governed_speed_rpm=drive.governed_speed / RPM)
    held = metrics["held_shift_speed_rpm"]
    curve.summary.update(
        held_shift_speed_rpm=held if np.isfinite(held) else None,
        held_shift_spread_rpm=(metrics["held_shift_spread_rpm"]
                               if np.isfinite(metrics["held_shift_spread_rpm"]) else None),
        held_shift_on_governor_s=metrics["held_shift_on_governor_s"],
        held_shift_definition="median engine speed over time with the ratio inside "
                              f"{metrics['held_shift_band'][0]:.3f}..."
                              f"{metrics['held_shift_band'][1]:.3f}, off the governor "
                              "(cvtlab.metrics)")


def _solve_at_speeds(model, drive, demand, speeds, sign, exact=None):
    """(engine speed, travel, phase index) at each vehicle speed; ``exact``, the batch's
    balance at travel nodes for this load, narrows the brackets of the shifting points."""
    s0, s1 = model.low_travel, model.high_travel
    omega_s = drive.secondary_speed(speeds)
    ratio_low, ratio_high = model.ratio_at(s0), model.ratio_at(s1)
    travel = np.full(speeds.shape, s0)
    omega = ratio_low * omega_s
    phase = np.full(speeds.shape, PHASES.index("low"))
    if getattr(demand, "speed_independent", False):
        if demand.launch_slip is None:
            demand.launch_slip = _slip_speed(model, drive, demand, speeds[:1])[0]
        slip = np.full(speeds.shape, demand.launch_slip)
    else:
        slip = _slip_speed(model, drive, demand, speeds)
    slipping = ~(omega >= slip)
    phase[slipping] = PHASES.index("slip")
    omega = np.where(slipping, np.where(np.isnan(slip), drive.governed_speed, slip), omega)

    def g(s, mask):
        ratio = model.ratio_at(s)
        w = ratio * omega_s[mask]
        return model.residual(w, s, demand(w, speeds[mask], ratio), sign)

    locked = ~slipping
    g_low = np.full(speeds.shape, -np.inf)
    g_low[locked] = g(np.full(locked.sum(), s0), locked)
    moving = locked & (g_low > 0)
    if np.any(moving):
        g_high = g(np.full(moving.sum(), s1), moving)
        top = np.zeros(speeds.shape, bool)
        top[moving] = g_high >= 0
        phase[top] = PHASES.index("overdrive")
        travel[top] = s1
        omega[top] = ratio_high * omega_s[top]
        inside = moving & ~top
        if np.any(inside):
            points = np.flatnonzero(inside)
            relative, absolute = TRAVEL_TOLERANCE

            def g_open(s, open_):
                ratio = model.ratio_at(s)
                k = points[open_]
                w = ratio * omega_s[k]
                return model.residual(w, s, demand(w, speeds[k], ratio), sign)

            low, high = np.full(points.size, s0), np.full(points.size, s1)
            f_low, f_high = g_low[inside], g_high[~top[moving]]
            if exact is not None:
                _narrow(model, drive, exact, speeds[points], g_open, low, high, f_low, f_high)
            roots = solve_bracketed(g_open, low, high, f_low=f_low, f_high=f_high,
                                    xtol=relative, atol=absolute, indexed=True)
            travel[inside] = roots
            omega[inside] = model.ratio_at(roots) * omega_s[inside]
            phase[inside] = PHASES.index("shift")
    governed = omega >= drive.governed_speed * (1 - 1e-9)
    phase[governed & (phase != PHASES.index("slip"))] = PHASES.index("governor")
    return omega, travel, phase, slip


def _narrow(model, drive, exact, speeds, g, low, high, f_low, f_high):
    """Brackets of the shifting points between two travel nodes of the batch's balance
    (``exact``), in place where the balance there changes sign, so that the root finder
    starts from a node spacing instead of the whole travel.

    Past the slowest balanced node the nodes' vehicle speed rises with travel (the stable
    shift); a point at speed ``v`` lies between the last node at or below ``v`` and the
    next. Each candidate is checked on ``g`` (one call for both ends); a failed check keeps
    the whole travel.
    """
    omega = exact["node_engine_speed_rpm"][0] * RPM
    travel = np.linspace(model.low_travel, model.high_travel, omega.size)
    node_speed = drive.vehicle_speed(omega / model.ratio_at(travel))
    found = np.isfinite(node_speed)
    if found.sum() < 2:
        return
    start = int(np.argmin(np.where(found, node_speed, np.inf)))
    rising = np.maximum.accumulate(np.where(found & (np.arange(omega.size) >= start),
                                            node_speed, -np.inf))
    k = np.clip(np.searchsorted(rising, speeds, side="right") - 1, 0, omega.size - 2)
    count = speeds.size
    ends = g(np.concatenate([travel[k], travel[k + 1]]), np.tile(np.arange(count), 2))
    ok = (ends[:count] > 0) & (ends[count:] <= 0)
    low[ok], high[ok] = travel[k][ok], travel[k + 1][ok]
    f_low[ok], f_high[ok] = ends[:count][ok], ends[count:][ok]


def _tractive_force(model, drive, demand, speeds, omega, travel, phase):
    ratio = model.ratio_at(travel)
    belt_torque = demand(omega, speeds, ratio)
    slipping = phase == PHASES.index("slip")
    # slipping belt: the secondary gets the transmitted torque at the geometric ratio
    force = belt_torque * ratio * drive.reduction * drive.efficiency / drive.wheel_radius
    return force, belt_torque, slipping


def _top_speed(model, drive, demand, throttle, sign, mode):
    """Vehicle speed where the surplus force vanishes (accelerate) or full throttle can no
    longer hold the speed (steady)."""
    ratio_high = model.ratio_at(model.high_travel)
    v_limit = drive.vehicle_speed(drive.max_speed / ratio_high)
    full = demand if mode == "accelerate" else _torque_demand(drive, "accelerate", 1.0)
    on_high = _top_speed_on_high_line(model, drive, full, sign, v_limit)
    if on_high is not None:
        return on_high
    grid = np.linspace(0.0, v_limit, 121)[1:]
    omega, travel, phase, _ = _solve_at_speeds(model, drive, full, grid, sign)
    force, _, _ = _tractive_force(model, drive, full, grid, omega, travel, phase)
    surplus = force - drive.road_load(grid)
    negative = np.flatnonzero(surplus <= 0)
    if negative.size == 0:
        return float(v_limit)
    k = int(negative[0])
    if k == 0:
        raise SolverError("the vehicle cannot move off: road load exceeds the tractive force "
                          "at the lowest speed (grade or load too high for the engine)")

    def surplus_at(v):
        v_arr = np.array([v])
        w, s, p, _ = _solve_at_speeds(model, drive, full, v_arr, sign)
        f, _, _ = _tractive_force(model, drive, full, v_arr, w, s, p)
        return float(f[0] - drive.road_load(v_arr)[0])

    return brent(surplus_at, grid[k - 1], grid[k], xtol=1e-9)


def _top_speed_on_high_line(model, drive, full, sign, v_limit):
    """Top speed if it lies on the high-ratio line (the usual case), else None."""
    ratio = float(model.ratio_at(model.high_travel))

    def surplus(v):
        omega = ratio * drive.secondary_speed(v)
        torque = full(omega, v, ratio)
        return float(torque * ratio * drive.reduction * drive.efficiency / drive.wheel_radius
                     - drive.road_load(np.asarray(v)))

    v_low = 0.3 * v_limit
    if surplus(v_low) <= 0 or surplus(v_limit) > 0:
        return None
    v_top = brent(surplus, v_low, v_limit, xtol=1e-10)
    omega, _, phase, _ = _solve_at_speeds(model, drive, full, np.array([v_top]), sign)
    if PHASES[phase[0]] in ("overdrive", "governor") and abs(
            omega[0] - ratio * drive.secondary_speed(v_top)) < 1e-9 * omega[0]:
        return v_top
    return None


def _standstill(model, drive, demand, omega_engage, launch):
    """The free-running segment at v = 0: idle, engagement, launch (stall) speed."""
    idle = drive.idle_speed
    return np.array([min(idle, omega_engage), omega_engage, launch])


def _assemble(model, drive, demand, throttle, sign, speeds, state, omega_engage,
              exact=None):
    omega, travel, phase, slip = state
    launch = float(slip[0]) if np.isfinite(slip[0]) else drive.governed_speed
    still = _standstill(model, drive, demand, omega_engage, launch)
    v = np.concatenate([np.zeros(3), speeds[1:]])
    omega = np.concatenate([still, omega[1:]])
    s = np.concatenate([np.full(3, model.low_travel), travel[1:]])
    phase = np.concatenate([[PHASES.index("free")] * 2, [PHASES.index("slip")], phase[1:]])
    ratio = model.ratio_at(s)
    belt_torque = demand(omega, v, ratio)
    belt_torque[:2] = 0.0
    tension_from = np.where((phase == PHASES.index("low"))
                            & (model.low_limited_by == "secondary"), "primary", "secondary")
    tension_from = np.where((phase == PHASES.index("overdrive"))
                            & (model.high_limited_by == "secondary"), "primary", tension_from)
    bs = model.belt_state(belt_torque, omega, s, sign, tension_from=tension_from)
    r_p, r_s, _, _, x_s, _ = model.geometry_at(s)
    omega_s = drive.secondary_speed(v)
    force = belt_torque * ratio * drive.reduction * drive.efficiency / drive.wheel_radius
    road = drive.road_load(v)
    engine_torque = drive.engine_torque(omega, throttle)
    shift = phase == PHASES.index("shift")
    residual = np.zeros_like(v)
    if np.any(shift):
        residual[shift] = (bs.primary_available[shift] - sign * model.sheave_friction
                           - bs.primary_required[shift]) / \
            np.maximum(np.abs(bs.primary_available[shift]), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        speed_efficiency = np.where(omega > 0, ratio * omega_s / omega, 0.0)
    columns = {
        "vehicle_speed_mps": v,
        "vehicle_speed_mph": v / MPH,
        "engine_speed_rpm": omega / RPM,
        "secondary_speed_rpm": omega_s / RPM,
        "wheel_speed_rpm": omega_s / drive.reduction / RPM,
        "cvt_ratio": ratio,
        "primary_travel_mm": s * 1e3,
        "secondary_travel_mm": x_s * 1e3,
        "primary_pitch_radius_mm": r_p * 1e3,
        "secondary_pitch_radius_mm": r_s * 1e3,
        "primary_clamp_n": bs.primary_available,
        "primary_required_clamp_n": bs.primary_required,
        "secondary_clamp_n": bs.secondary_clamp,
        "tight_tension_n": bs.tight_tension,
        "slack_tension_n": bs.slack_tension,
        "centrifugal_tension_n": bs.centrifugal_tension,
        "slip_margin": bs.slip_margin,
        "secondary_slips": bs.secondary_slips.astype(int),
        "primary_capacity_nm": bs.primary_capacity,
        "engine_torque_nm": engine_torque,
        "belt_torque_nm": belt_torque,
        "engine_power_kw": belt_torque * omega / 1e3,
        "ground_power_kw": force * v / 1e3,
        "tractive_force_n": force,
        "road_load_n": road,
        "efficiency": speed_efficiency * drive.efficiency,
        "force_residual": residual,
        "phase": np.array([PHASES[i] for i in phase]),
    }
    curve = ShiftCurve(columns)
    curve.summary.update(_summary(model, drive, curve, omega_engage, launch))
    if exact is not None:
        _refine_shift_ends(curve, exact)
    return curve


def _refine_shift_ends(curve, exact):
    """Replace the grid's first/last shift points by the exact balances at the travel
    where the stable shift starts and at the high stop (full-throttle upshift only;
    ``exact`` from :func:`cvtlab.solvers.shift_batch.shift_metrics_batch`)."""
    s = curve.summary
    if s["held_shift_speed_rpm"] is None:
        return
    lock_up = s["lock_up_vehicle_speed_mps"] or 0.0
    if np.isfinite(exact["shift_out_speed_rpm"][0]) and \
            exact["shift_out_vehicle_speed_mps"][0] >= lock_up:
        s["shift_out_speed_rpm"] = float(exact["shift_out_speed_rpm"][0])
        s["shift_out_vehicle_speed_mps"] = float(exact["shift_out_vehicle_speed_mps"][0])
    end = float(exact["shift_end_vehicle_speed_mps"][0])
    # the top ratio counts where the vehicle gets there: a shift that would end above the
    # top speed (a governed engine) never ends
    reached = s["shift_end_vehicle_speed_mps"] is not None
    if exact["shift_complete"][0] and reached and end <= s["top_vehicle_speed_mps"]:
        s["shift_end_vehicle_speed_mps"] = end


def _summary(model, drive, curve, omega_engage, launch) -> dict:
    v, w, phase = curve["vehicle_speed_mps"], curve["engine_speed_rpm"], curve["phase"]
    shift = phase == "shift"
    locked = np.isin(phase, ("low", "shift", "overdrive", "governor")) & (v > 0)
    # the top ratio is reached on the curve (not beyond its top speed, on the governor)
    top_ratio = bool(np.any(curve["cvt_ratio"] <= float(model.ratio_at(model.high_travel))
                            * (1.0 + 1e-6)))
    summary = {
        "engagement_speed_rpm": omega_engage / RPM,
        "launch_speed_rpm": launch / RPM,
        "lock_up_vehicle_speed_mps": float(v[locked][0]) if locked.any() else None,
        "shift_out_speed_rpm": None, "shift_out_vehicle_speed_mps": None,
        "held_shift_speed_rpm": None, "held_shift_spread_rpm": None,
        "shift_end_vehicle_speed_mps": None,
    }
    if shift.sum() >= 2:
        vs, ws = v[shift], w[shift]
        summary.update(shift_out_speed_rpm=float(ws[0]), shift_out_vehicle_speed_mps=float(vs[0]),
                       held_shift_speed_rpm=float(np.median(ws)),
                       held_shift_spread_rpm=float(np.percentile(ws, 90) - np.percentile(ws, 10)),
                       shift_end_vehicle_speed_mps=float(vs[-1]) if top_ratio else None)
    band_low, band_high = (b / RPM for b in drive.power_band)
    moving = v > 0
    in_band = (w >= band_low) & (w <= band_high)
    share = float(np.trapezoid(in_band[moving].astype(float), v[moving]) / v[-1]) if v[-1] > 0 \
        else 0.0
    summary.update(
        top_vehicle_speed_mps=float(v[-1]),
        top_vehicle_speed_mph=float(v[-1] / MPH),
        top_speed_engine_rpm=float(w[-1]),
        ratio_at_top_speed=float(curve["cvt_ratio"][-1]),
        overrev_at_top_speed_rpm=float(w[-1] - drive.power_peak_speed / RPM),
        power_peak_speed_rpm=drive.power_peak_speed / RPM,
        power_band_low_rpm=band_low, power_band_high_rpm=band_high,
        power_band_share=share,
        min_slip_margin=float(np.min(curve["slip_margin"][locked])) if locked.any() else None,
        secondary_slip_points=int(np.sum(curve["secondary_slips"][locked])),
        max_force_residual=float(np.max(np.abs(curve["force_residual"]))),
    )
    return summary


def shift_curve(built, conditions=None, *, throttle: float = 1.0, mode: str = "accelerate",
                direction: str = "up", points: int = 200) -> ShiftCurve:
    """The quasi-static shift curve of a :class:`~cvtlab.model.Model` under ``conditions``
    (:class:`~cvtlab.model.Conditions`; default: the setup's own grade and snow)."""
    conditions = conditions or Conditions()
    curve = solve_shift_curve(built.cvt, built.drive(conditions), throttle=throttle,
                              mode=mode, direction=direction, points=points)
    curve.meta.update(setup=built.name, grade_rad=built.vehicle.grade
                      if conditions.grade is None else conditions.grade,
                      extra_mass_kg=conditions.extra_mass)
    return curve
