"""An N-speed gearbox in place of the CVT: the comparison of thesis section 2.1.2.

Thesis Figures 11-12: a stepped gearbox's engine climbs each gear line past the power
peak and drops at each upshift, while the CVT holds it on the peak. :func:`simulate_gearbox`
accelerates the same vehicle (a :class:`~cvtlab.model.Drive`) from rest with
a gearbox instead of the CVT; :func:`compare_cvt_gearbox` sets it against a ShiftCurve.

Model (one degree of freedom, the vehicle speed v; G = ratios[i] x drive.reduction the
overall reduction in gear i, eta = gearbox.efficiency x drive.efficiency, r the wheel
radius, m_w = m + J_wheel / r^2):

``launch``  the launch clutch slips with the engine held at ``launch_speed`` (torque T_L)
            until the gear-1 line G v / r reaches it: m_w dv/dt = eta T_L G / r - F_road.
``gear``    clutch locked, omega = G v / r; the engine's inertia takes J_e d(omega)/dt of
            its torque ahead of the (torque-proportional) losses, so
            (m_w + eta J_e G^2 / r^2) dv/dt = eta T(omega) G / r - F_road(v) (eta = 1:
            m + J_wheel/r^2 + J_e (G/r)^2). Upshift at ``shift_speed``; no downshifts.
``shift``   ``shift_time`` s with no drive: m_w dv/dt = -F_road(v). Assumption: the clutch
            synchronises the engine onto the next gear's line by the end of the shift
            (shown falling linearly); the flywheel energy 1/2 J_e (omega_before^2 -
            omega_after^2) is dissipated and the engine does no work (throttle lifted).

Each phase's a(v) is tabulated (``_TABLE`` speeds, linear) and integrated by fixed-step RK4
at ``dt`` in plain floats; an upshift is found inside its step by Newton on the step length.
Constant a(v) is integrated exactly; once v is steady to machine precision, the rest is filled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cvtlab.constants import MPH, RPM
from cvtlab.errors import SetupError, SolverError
from cvtlab.results import Result

PHASES = ("launch", "gear", "shift")
_TABLE = 8001


def _number(key, value, *, allow_zero=False, high=None):
    if not (isinstance(value, int | float) and not isinstance(value, bool)
            and math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
            and (high is None or value <= high)):
        top = f" and <= {high:g}" if high is not None else ""
        raise SetupError(f"expected a finite number {'>=' if allow_zero else '>'} 0{top}",
                         key=key, value=value)
    return float(value)


@dataclass(frozen=True)
class Gearbox:
    """A stepped gearbox with a launch clutch.

    ``ratios`` first gear to top, > 0, strictly decreasing (gear i's overall reduction is
    ratios[i] x drive.reduction); ``shift_speed`` engine speed (rad/s) of the upshifts,
    None: the lower of the power band's top and 99 % of the governed speed; ``shift_time``
    s without drive per shift; ``launch_speed`` engine speed (rad/s) the slipping launch
    clutch holds until the gear-1 line, None: the power peak; ``efficiency`` in series
    with the Drive's.
    """

    ratios: tuple[float, ...]
    shift_speed: float | None = None
    shift_time: float = 0.3
    launch_speed: float | None = None
    efficiency: float = 0.95
    name: str = "gearbox"

    def __post_init__(self):
        ratios = self.ratios if isinstance(self.ratios, tuple | list | np.ndarray) else ()
        ratios = tuple(_number(f"ratios[{i}]", r) for i, r in enumerate(ratios))
        if not ratios or any(b >= a for a, b in zip(ratios, ratios[1:], strict=False)):
            raise SetupError("expected gear ratios > 0, strictly decreasing (first gear "
                             "first)", key="ratios", value=self.ratios)
        object.__setattr__(self, "ratios", ratios)
        _number("shift_time", self.shift_time, allow_zero=True)
        _number("efficiency", self.efficiency, high=1.0)
        for key in ("shift_speed", "launch_speed"):
            if getattr(self, key) is not None:
                object.__setattr__(self, key, _number(key, getattr(self, key)))

    def resolved(self, drive) -> Gearbox:
        """This gearbox with ``shift_speed`` and ``launch_speed`` defaults from ``drive``."""
        shift = self.shift_speed or min(drive.power_band[1], 0.99 * drive.governed_speed)
        launch = self.launch_speed or drive.power_peak_speed
        return Gearbox(self.ratios, shift, self.shift_time, launch, self.efficiency, self.name)


def default_gearbox(drive, low_ratio: float, high_ratio: float, gears: int = 4, **options):
    """``gears`` ratios spread geometrically from ``low_ratio`` (first gear, e.g. the CVT
    low ratio) to ``high_ratio`` (top gear, the CVT high ratio); shift and launch speeds
    default from ``drive``. ``options`` go to :class:`Gearbox`."""
    if isinstance(gears, bool) or not isinstance(gears, int) or gears < 1:
        raise SetupError("expected an integer >= 1", key="gears", value=gears)
    low, high = _number("low_ratio", low_ratio), _number("high_ratio", high_ratio)
    ratios = tuple(low * (high / low) ** (i / max(gears - 1, 1)) for i in range(gears))
    options.setdefault("name", f"{gears}-speed")
    return Gearbox(ratios, **options).resolved(drive)


class GearboxRun(Result):
    """Time series of :func:`simulate_gearbox`.

    ``columns``: time_s, vehicle_speed_mps/_mph, engine_speed_rpm, gear (0 in a shift),
    phase, wheel_power_kw (axle power: drive force x v after the engine's own inertia and
    the losses), steady_wheel_power_kw (without the engine-inertia share: the quasi-static
    value, as a ShiftCurve's), engine_power_kw, tractive_force_n, road_load_n, distance_m.
    ``summary``: time_in_power_band_s, power_band_share (of the run's time),
    mean_wheel_power_kw (time mean until 99 % of top speed, ``mean_power_until_s``),
    top_vehicle_speed_mps, time_to_10/20_mps_s and distance_at_10_s_m (None if not
    reached), shifts, lock_up_vehicle_speed_mps, launch/shift speeds and the power band.
    """

    def plot(self, path=None, **kwargs):
        """Engine rpm vs vehicle speed and vs time (:mod:`cvtlab.plotting.gearbox`)."""
        from cvtlab.plotting.gearbox import plot_gearbox

        return plot_gearbox(self, path, **kwargs)


def _table(accel, v_max):
    """Plain-float linear interpolant of a vectorised a(v) on [0, v_max] (evaluated directly
    outside); ``a.lines``: a(v) = B[i] + C[i] v per cell and the range for the inlined RK4."""
    values = np.asarray(accel(np.linspace(0.0, v_max, _TABLE)), dtype=float) * np.ones(_TABLE)
    inv, last, slope = (_TABLE - 1) / v_max, _TABLE - 2, np.diff(values)
    B, C = (values[:-1] - slope * np.arange(_TABLE - 1)).tolist(), (slope * inv).tolist()

    def a(v):
        s = v * inv
        if 0.0 <= s < last:
            return B[int(s)] + C[int(s)] * v
        return float(accel(np.asarray(v, dtype=float)))

    a.lines = (B, C, inv, 1.0 / inv, v_max * (1.0 - 1e-3))
    return a


def _rk4(a, v, h):  # one RK4 step of dv/dt = a(v), dx/dt = v: (new v, dx)
    k1 = a(v)
    k2 = a(v + 0.5 * h * k1)
    k3 = a(v + 0.5 * h * k2)
    return (v + h * (k1 + 2.0 * k2 + 2.0 * k3 + a(v + h * k3)) / 6.0,
            h * v + h * h * (k1 + k2 + k3) / 6.0)


def _phase(a, t0, v, x, dt, t_end, v_target, out, code, gear):
    """RK4 from (t0, v, x) until t_end or until v reaches v_target (located within its step
    by Newton on the step length). Appends the samples; returns (t, v, x, hit)."""
    ts, vs, xs, segments = out
    segments.append((len(ts), code, gear, t0))
    ts.append(t0), vs.append(v), xs.append(x)
    n = max(math.ceil((t_end - t0) / dt - 1e-9), 0)  # the last step ends at t_end exactly
    steps = [dt] * (n - 1) + [t_end - (t0 + (n - 1) * dt)] if n else []
    grid = np.minimum(t0 + dt * np.arange(1, n + 1), t_end)  # the steps' end times
    grid[-1:] = t_end
    target = math.inf if v_target is None else v_target
    B, C, inv, cell, high = a.lines
    low = cell + 20.0 * dt  # keeps the stages at v >= 0 for |a| up to 20 m/s^2
    for k, h in enumerate(steps):
        if low <= v < high:  # the RK4 step of _rk4, inlined (the run's hot loop)
            k1 = B[i := int(v * inv)] + C[i] * v
            u = v + 0.5 * h * k1
            k2 = B[i := int(u * inv)] + C[i] * u
            u = v + 0.5 * h * k2
            k3 = B[i := int(u * inv)] + C[i] * u
            u = v + h * k3
            v1 = v + h * (k1 + 2.0 * k2 + 2.0 * k3 + B[i := int(u * inv)] + C[i] * u) / 6.0
            dx = h * v + h * h * (k1 + k2 + k3) / 6.0
        else:
            v1, dx = _rk4(a, v, h)
        if v1 >= target:
            tau = h * (target - v) / (v1 - v)
            for _ in range(30):
                v1, dx = _rk4(a, v, tau)
                miss, slope = v1 - target, a(v1)
                if abs(miss) <= 1e-13 * max(1.0, target) or not slope > 0:
                    break
                tau = min(max(tau - miss / slope, 0.0), h)
            ts.extend(grid[:k].tolist()), ts.append(ts[-1] + tau)
            vs.append(v1), xs.append(x + dx)
            return ts[-1], v1, x + dx, True
        if v1 == v:  # steady to machine precision: every later RK4 step is the same
            t_prev = ts[-1] if k == 0 else grid[k - 1]
            xs.extend((x + (grid[k:] - t_prev) * v).tolist()), vs.extend([v] * (n - k))
            break
        x, v = x + dx, v1
        vs.append(v), xs.append(x)
    ts.extend(grid.tolist())
    return ts[-1], vs[-1], xs[-1], False


def simulate_gearbox(drive, gearbox: Gearbox, *, inertia_engine: float,
                     inertia_vehicle_at_wheel: float, mass: float, duration: float = 30.0,
                     throttle: float = 1.0, dt: float = 1e-3) -> GearboxRun:
    """Full-throttle acceleration from rest with ``gearbox`` in place of the CVT.

    ``inertia_engine`` J_e (kg m^2, engine + flywheel/clutch), ``inertia_vehicle_at_wheel``
    J_wheel (kg m^2, wheels and driveline at the axle), ``mass`` kg, ``duration`` and step
    ``dt`` s, ``throttle`` in (0, 1]. SetupError for bad inputs; SolverError if it cannot
    move off. The table covers the top gear's line to 1.25 x the governed speed.
    """
    J_e = _number("inertia_engine", inertia_engine, allow_zero=True)
    J_w = _number("inertia_vehicle_at_wheel", inertia_vehicle_at_wheel, allow_zero=True)
    mass, duration, dt = _number("mass", mass), _number("duration", duration), _number("dt", dt)
    throttle, box = _number("throttle", throttle, high=1.0), gearbox.resolved(drive)
    w_shift, w_launch = box.shift_speed, box.launch_speed
    if len(box.ratios) > 1 and w_launch >= w_shift:
        raise SetupError(f"the upshift speed must lie above the launch speed, "
                         f"{w_launch / RPM:.0f} rpm (the slipping launch clutch holds the "
                         "engine there)", key="shift_speed", value=f"{w_shift / RPM:.0f} rpm")
    r, eta = drive.wheel_radius, box.efficiency * drive.efficiency
    G, m_w = [ratio * drive.reduction for ratio in box.ratios], mass + J_w / r**2

    def torque(omega):
        return np.asarray(drive.engine_torque(omega, throttle), dtype=float)

    def road(v):  # a constant load may come back as a scalar
        return np.asarray(drive.road_load(v), dtype=float) * np.ones_like(v)

    v_cap = 1.25 * max(drive.governed_speed, w_shift, w_launch) * r / G[-1]
    T_L = float(torque(np.array(w_launch)))
    if eta * T_L * G[0] / r <= float(road(np.array(0.1))):
        raise SolverError(f"the vehicle cannot move off: {T_L:.3g} N m at the launch speed "
                          f"{w_launch / RPM:.0f} rpm does not beat the road load in first gear")
    launch = _table(lambda v: (eta * T_L * G[0] / r - road(v)) / m_w, v_cap)
    coast = _table(lambda v: -road(v) / m_w, v_cap)
    gears = [_table(lambda v, g=g: (eta * torque(g * v / r) * g / r - road(v))
                    / (m_w + eta * J_e * g**2 / r**2), v_cap) for g in G]
    out = ([], [], [], [])
    t, v, x, hit = _phase(launch, 0.0, 0.0, 0.0, dt, duration, w_launch * r / G[0], out, 0, 1)
    shifts_at = []
    for i, g in enumerate(G):
        if not hit or t >= duration:
            break
        target = w_shift * r / g if i + 1 < len(G) else None
        t, v, x, hit = _phase(gears[i], t, v, x, dt, duration, target, out, 1, i + 1)
        if hit and t < duration:
            shifts_at.append(t)  # gear < 0 in a shift: shifting into gear -gear
            t, v, x, _ = _phase(coast, t, v, x, dt, min(t + box.shift_time, duration), None,
                                out, 2, -(i + 2))
    run = _assemble(drive, box, out, G, eta, J_e, m_w, T_L, torque, road)
    run.summary.update(_summary(drive, run, len(shifts_at), w_launch, w_shift),
                       lock_up_vehicle_speed_mps=w_launch * r / G[0])
    run.meta.update(solver="gearbox", gearbox=box.name, ratios=list(box.ratios), dt_s=dt,
                    overall_reductions=G, reduction=drive.reduction, wheel_radius_m=r,
                    shift_time_s=box.shift_time, efficiency_total=eta, throttle=throttle,
                    shift_times_s=shifts_at)
    return run


def _assemble(drive, box, out, G, eta, J_e, m_w, T_L, torque, road):
    t, v, x, seg = (np.asarray(c, dtype=float) for c in out)
    counts = np.diff(np.append(seg[:, 0], len(t))).astype(int)
    phase, gear, start = np.repeat(seg[:, 1:], counts, axis=0).T
    phase, gear, r = phase.astype(int), gear.astype(int), drive.wheel_radius
    g = np.asarray(G)[np.abs(gear) - 1]  # in a shift: the gear being engaged
    launch, shift = phase == 0, phase == 2
    omega = g * v / r
    omega[launch] = box.launch_speed
    if shift.any():  # falls linearly from the shift speed onto the next gear's line
        frac = np.clip((t[shift] - start[shift]) / box.shift_time, 0.0, 1.0) \
            if box.shift_time > 0 else np.ones(shift.sum())
        omega[shift] = box.shift_speed + (omega[shift] - box.shift_speed) * frac
    T = np.where(shift, 0.0, np.where(launch, T_L, torque(omega)))
    F_road = road(v)
    steady_force = np.where(shift, 0.0, eta * T * g / r)
    engine_mass = np.where(launch | shift, 0.0, eta * J_e * (g / r) ** 2)  # reflected J_e
    force = steady_force - engine_mass * (steady_force - F_road) / (m_w + engine_mass)
    return GearboxRun({
        "time_s": t, "vehicle_speed_mps": v, "vehicle_speed_mph": v / MPH,
        "engine_speed_rpm": omega / RPM, "gear": np.maximum(gear, 0),
        "phase": np.asarray(PHASES)[phase], "wheel_power_kw": force * v / 1e3,
        "steady_wheel_power_kw": steady_force * v / 1e3, "engine_power_kw": T * omega / 1e3,
        "tractive_force_n": force, "road_load_n": F_road, "distance_m": x})


def _first_time(t, y, level):
    """First time y reaches ``level`` (linear between samples), None if never."""
    k = int(np.argmax(y >= level))
    if not y[k] >= level or k == 0:
        return float(t[0]) if y[k] >= level else None
    return float(np.interp(level, y[k - 1:k + 1], t[k - 1:k + 1]))


def _summary(drive, run, shifts, w_launch, w_shift) -> dict:
    t, v, w, x = (run[k] for k in ("time_s", "vehicle_speed_mps", "engine_speed_rpm",
                                   "distance_m"))
    low, high = (b / RPM for b in drive.power_band)
    time_in_band = float(np.trapezoid(((w >= low) & (w <= high)).astype(float), t))
    v_top = float(v.max())
    t_top = _first_time(t, v, 0.99 * v_top) or float(t[-1])
    upto = t <= t_top  # the mean wheel power runs until 99 % of the top speed
    mean_power = float(np.trapezoid(run["wheel_power_kw"][upto], t[upto]) / max(t_top, 1e-300))
    return {
        "time_in_power_band_s": time_in_band, "power_band_share": time_in_band / t[-1],
        "mean_wheel_power_kw": mean_power, "mean_power_until_s": t_top,
        "top_vehicle_speed_mps": v_top, "top_vehicle_speed_mph": v_top / MPH,
        "time_to_10_mps_s": _first_time(t, v, 10.0), "time_to_20_mps_s": _first_time(t, v, 20.0),
        "distance_at_10_s_m": float(np.interp(10.0, t, x)) if t[-1] >= 10.0 else None,
        "shifts": shifts, "launch_speed_rpm": w_launch / RPM, "shift_speed_rpm": w_shift / RPM,
        "power_band_low_rpm": low, "power_band_high_rpm": high,
        "power_peak_speed_rpm": drive.power_peak_speed / RPM, "duration_s": float(t[-1]),
    }


def _band_and_mean(grid, w, p, low, high):
    """(share of the grid with low <= w <= high, mean of p) over a speed grid."""
    span, inside = grid[-1] - grid[0], ((w >= low) & (w <= high)).astype(float)
    return float(np.trapezoid(inside, grid) / span), float(np.trapezoid(p, grid) / span)


def compare_cvt_gearbox(curve, run, points: int = 4001) -> dict:
    """A CVT :class:`ShiftCurve` against a :class:`GearboxRun` of the same vehicle.

    Per vehicle speed, not time (so the quasi-static curve and the run compare), over
    [0, min(top speeds)] and its ``_locked`` part (from the higher lock-up speed, past both
    launch slips): the share with the engine in the power band and the speed-mean ground
    power. The gearbox's engine speed at a speed is the one when it is first reached (a
    shift is a vertical drop). The CVT's ``ground_power_kw`` is the quasi-static full-
    throttle value (no engine inertia), compared with the gearbox's steady_wheel_power_kw;
    the means of its wheel_power_kw (``_dynamic``) and its time-based share come too.
    """
    s, g = curve.summary, run.summary
    low, high = s["power_band_low_rpm"], s["power_band_high_rpm"]
    v_common = min(float(curve["vehicle_speed_mps"][-1]), g["top_vehicle_speed_mps"])
    v_locked = max(s.get("lock_up_vehicle_speed_mps") or 0.0, g["lock_up_vehicle_speed_mps"])
    moving = curve["vehicle_speed_mps"] > 0
    v = run["vehicle_speed_mps"]
    first = np.concatenate([[True], v[1:] > np.maximum.accumulate(v)[:-1]])  # new maxima
    out = {"common_top_speed_mps": v_common, "locked_from_speed_mps": v_locked}
    for suffix, v_from in (("", 0.0), ("_locked", min(v_locked, 0.999 * v_common))):
        grid = np.linspace(v_from, v_common, points)
        w, steady, dynamic = (np.interp(grid, v[first], run[name][first]) for name in
                              ("engine_speed_rpm", "steady_wheel_power_kw", "wheel_power_kw"))
        cvt = _band_and_mean(grid, curve.engine_speed_at(grid), np.interp(
            grid, curve["vehicle_speed_mps"][moving], curve["ground_power_kw"][moving]), low, high)
        box = _band_and_mean(grid, w, steady, low, high)
        out.update({
            f"cvt_power_band_share{suffix}": cvt[0], f"gearbox_power_band_share{suffix}": box[0],
            f"cvt_mean_ground_power{suffix}_kw": cvt[1],
            f"gearbox_mean_ground_power{suffix}_kw": box[1],
            f"gearbox_mean_wheel_power_dynamic{suffix}_kw": _band_and_mean(
                grid, w, dynamic, low, high)[1]})
    return out | dict(cvt_power_band_share_full_range=s["power_band_share"],
                      gearbox_power_band_share_time=g["power_band_share"],
                      gearbox_time_to_common_speed_s=_first_time(run["time_s"], v, v_common),
                      power_band_low_rpm=low, power_band_high_rpm=high)


def gearbox_comparison(built, ratios=None, *, shift_speed: float | None = None,
                       shift_time: float = 0.3, duration: float = 30.0, conditions=None):
    """The model's engine and vehicle with an N-speed gearbox instead of the CVT (thesis
    section 2.1.2): ``(GearboxRun, ShiftCurve, comparison dict)``.

    ``ratios`` default to four gears spread geometrically over the CVT's ratio range.
    """
    from cvtlab.solvers.shift_curve import shift_curve

    drive = built.drive(conditions)
    curve = shift_curve(built, conditions)
    options = {"shift_time": shift_time}
    if shift_speed is not None:
        options["shift_speed"] = shift_speed
    if ratios is None:
        box = default_gearbox(drive, built.low_ratio, built.high_ratio, **options)
    else:
        box = Gearbox(tuple(ratios), **options).resolved(drive)
    run = simulate_gearbox(
        drive, box, inertia_engine=built.driver_inertia,
        inertia_vehicle_at_wheel=built.driveline_inertia
        + built.secondary_inertia * built.reduction**2,
        mass=built.vehicle.mass + (conditions.extra_mass if conditions else 0.0),
        duration=duration)
    run.meta.update(setup=built.name)
    return run, curve, compare_cvt_gearbox(curve, run)
