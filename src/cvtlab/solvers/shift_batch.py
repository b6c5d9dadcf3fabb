"""Shift metrics for many tunes at once: the sweep engine behind tuning and benchmarks.

The tunes share one geometry (belt, pulleys, flyweight linkage: one
:class:`~cvtlab.physics.cvt.CvtModel`) and differ in the parts a tuner swaps: flyweight
mass, pressure-spring rate and preload, helix angle (single angle), torsion rate and
preload, secondary spring. The shift is parametrised by primary travel: at each of
``nodes`` travels between the stops the engine speed that balances the primary sheave,
``C(s) m/m0 w^2 - F_spring(s) = F_p,req(T_e(w), w, s)``, is solved for every tune at once
(vectorised Illinois), and the vehicle speed follows from the ratio. The same force laws
as :mod:`cvtlab.solvers.shift_curve` (tested equal to it); full throttle, upshift.
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.constants import RPM
from cvtlab.metrics import BAND_MARGIN
from cvtlab.physics import belt as belt_closure
from cvtlab.physics.cvt import CvtModel, uniform_primary_clamp
from cvtlab.solvers.roots import solve_bracketed


def _column(value, default, count):
    array = np.asarray(default if value is None else value, dtype=float)
    return np.broadcast_to(array, (count,)).reshape(count, 1)


def _weighted_quantiles(values, weights, quantiles):
    """Row-wise weighted quantiles (NaN where a row has no weight)."""
    order = np.argsort(values, axis=1)
    v = np.take_along_axis(values, order, axis=1)
    w = np.take_along_axis(weights, order, axis=1)
    cumulative = np.cumsum(w, axis=1)
    total = cumulative[:, -1:]
    out = []
    for q in quantiles:
        k = np.argmax(cumulative >= q * total, axis=1)
        out.append(np.where(total[:, 0] > 0, v[np.arange(v.shape[0]), k], np.nan))
    return out


def _held_over_time(model, drive, throttle, omega, speed, ratio, stable):
    """Held shift speed and spread as :mod:`cvtlab.metrics` defines them (median and 90-10
    percentile range over *time* with the ratio inside 10 % of the range's ends, governed
    time left out), on the intervals between stable nodes: a launch along the quasi-static
    curve spends ``dt = dv / a`` on each, ``a = (F_tractive - F_road) / m_eq``
    (:meth:`~cvtlab.solvers.shift_curve.ShiftCurve.launch_trace`)."""
    G, r_w, eta = drive.reduction, drive.wheel_radius, drive.efficiency
    m_eq = G * G * eta * drive.driven_inertia / (r_w * r_w)
    w = np.nan_to_num(omega)
    tractive = drive.engine_torque(w, throttle) * ratio * G * eta / r_w
    with np.errstate(invalid="ignore"):
        accel = (tractive - drive.road_load(np.nan_to_num(speed))) / m_eq
        inverse = np.where(accel > 0, 1.0 / np.where(accel > 0, accel, 1.0), 0.0)
    both = stable[:, 1:] & stable[:, :-1]
    dt = 0.5 * (inverse[:, 1:] + inverse[:, :-1]) * np.nan_to_num(np.diff(speed, axis=1))
    mid_omega = 0.5 * (w[:, 1:] + w[:, :-1])
    mid_ratio = 0.5 * (ratio[:, 1:] + ratio[:, :-1])
    low, high = sorted((float(model.ratio_at(model.low_travel)),
                        float(model.ratio_at(model.high_travel))))
    in_band = (mid_ratio > (1 + BAND_MARGIN) * low) & (mid_ratio < (1 - BAND_MARGIN) * high)
    counted = both & in_band & (mid_omega < drive.governed_speed * (1 - 1e-9)) & (dt > 0)
    weights = np.where(counted, dt, 0.0)
    p10, held, p90 = _weighted_quantiles(mid_omega, weights, (0.1, 0.5, 0.9))
    return held, p90 - p10


def shift_metrics_batch(model: CvtModel, drive, *, flyweight_mass_scale=None,
                        spring_rate=None, spring_preload=None, helix_angle=None,
                        torsion_rate=None, torsion_preload=None, secondary_spring_rate=None,
                        secondary_spring_preload=None, throttle: float = 1.0,
                        nodes: int = 81) -> dict[str, np.ndarray]:
    """Shift-out, held and shift-end speeds for N tunes (parameter arrays of length N).

    Parameters not given keep the model's values. ``flyweight_mass_scale`` multiplies the
    flyweight mass (the coefficient C(s) is proportional to it); ``spring_preload`` is the
    primary spring force at travel 0 (N); ``helix_angle`` in rad (single-angle helices).

    Returns
    -------
    dict of numpy.ndarray
        ``engagement_speed_rpm``, ``shift_out_speed_rpm``, ``shift_out_vehicle_speed_mps``,
        ``held_shift_speed_rpm`` and ``held_shift_spread_rpm`` (median and 90-10 percentile
        range over time in the shifting band, as :mod:`cvtlab.metrics` defines them),
        ``shift_end_speed_rpm``, ``shift_end_vehicle_speed_mps``; NaN where a tune cannot
        shift below the governed speed.
    """
    count = max(np.size(p) for p in (flyweight_mass_scale, spring_rate, spring_preload,
                                     helix_angle, torsion_rate, torsion_preload,
                                     secondary_spring_rate, secondary_spring_preload, 1)
                if p is not None)
    s = np.linspace(model.low_travel, model.high_travel, nodes)[None, :]
    r_p, r_s, th_p, th_s, x_s, ratio = model.geometry_at(s)
    base_spring = model.at(model.spring_force, s)
    base_rate = (model.spring_force[-1] - model.spring_force[0]) / (
        model.travel[-1] - model.travel[0])
    scale = _column(flyweight_mass_scale, 1.0, count)
    coefficient = scale * model.at(model.flyweight_coefficient, s)
    if spring_rate is None and spring_preload is None:
        spring = np.broadcast_to(base_spring, (count, nodes))  # the setup's own spring
    else:  # a linear spring replaces it
        rate = _column(spring_rate, base_rate, count)
        preload = _column(spring_preload, base_spring[0, 0] - base_rate * s[0, 0], count)
        spring = preload + rate * s
    engage_squared = spring[:, 0] / coefficient[:, 0]
    if model.deadzone_coefficient.size:  # an open clutch closes across its dead zone
        dz_travel = np.linspace(0.0, model.low_travel, model.deadzone_coefficient.size)
        if spring_rate is None and spring_preload is None:
            dz_spring = np.broadcast_to(model.deadzone_spring, (count, dz_travel.size))
        else:
            dz_spring = preload + rate * dz_travel[None, :]
        crossing = dz_spring / (scale * model.deadzone_coefficient[None, :])
        engage_squared = np.maximum(engage_squared, crossing.max(axis=1))
    spring = spring + model.sheave_friction  # upshift: friction opposes the flyweights
    theta = _column(helix_angle, model.helix.angle(0.0), count)
    kappa = _column(torsion_rate, model.torsion_rate, count)
    phi0 = _column(torsion_preload, model.torsion_preload, count)
    k_axial = _column(secondary_spring_rate, model.secondary_spring_rate, count)
    f_axial = _column(secondary_spring_preload, model.secondary_spring_preload, count)
    lead = np.tan(theta - math.atan(model.helix_friction))  # opening: tan(theta - rho)
    twist = x_s / (model.helix_radius * np.tan(theta))  # single-angle helix
    torsion = kappa * (phi0 + twist)

    def required(omega, torque):
        cam = np.maximum(model.torque_share * torque * ratio + torsion, 0.0)
        f_s = cam / (model.helix_radius * lead) + f_axial + k_axial * x_s
        if model.thrust_model == "uniform":
            return uniform_primary_clamp(f_s, th_p, th_s, model.primary_half_angle,
                                          model.secondary_half_angle)
        tc = model.belt_mass_per_length * np.square(omega * r_p)
        state = belt_closure.solve_tensions(f_s, torque / r_p, th_s,
                                            model.secondary_half_angle, model.belt_friction, tc)
        return belt_closure.primary_clamp_required(
            state.tight_tension, state.slack_tension, state.active_arc, th_p,
            model.primary_half_angle, model.belt_friction, tc)

    def residual(omega):
        torque = drive.engine_torque(omega, throttle)
        return coefficient * omega**2 - spring - required(omega, torque)

    shape = (count, nodes)
    low = np.broadcast_to(np.sqrt(np.maximum(spring, 0.0) / coefficient), shape)
    high = np.full(shape, drive.max_speed)
    f_low, f_high = residual(low), residual(high)
    ok = (f_low < 0) & (f_high > 0)
    omega = np.full(shape, np.nan)
    if ok.any():
        index = np.nonzero(ok)

        def at_points(w):
            full = np.array(high)
            full[index] = w
            return residual(full)[index]

        omega[index] = solve_bracketed(at_points, low[index], high[index], f_low=f_low[index],
                                       f_high=f_high[index], xtol=1e-12)
    speed = drive.vehicle_speed(omega / ratio)
    # Nodes with no balance below the governed speed come before a snap shift-out (the
    # flyweight force rising faster with travel than the belt's need) or after a shift
    # that ends on the governor. Where the balanced nodes' vehicle speed first falls with
    # travel they are unstable (a fold): the stable shift starts at the slowest node.
    found = np.isfinite(omega)
    index = np.arange(nodes)[None, :]
    start = np.argmin(np.where(found, speed, np.inf), axis=1)
    stable = found & (index >= start[:, None])
    last = nodes - 1 - np.argmax(stable[:, ::-1], axis=1)
    rows = np.arange(count)
    any_found = stable.any(axis=1)
    held, spread = _held_over_time(model, drive, throttle, omega, speed, ratio, stable)
    first = start

    def pick(values, index):
        return np.where(any_found, values[rows, index], np.nan)

    return {
        "engagement_speed_rpm": np.sqrt(engage_squared) / RPM,
        "shift_out_speed_rpm": pick(omega, first) / RPM,
        "shift_out_vehicle_speed_mps": pick(speed, first),
        "shift_out_travel_mm": np.where(any_found, s[0, first] * 1e3, np.nan),
        "held_shift_speed_rpm": held / RPM,
        "held_shift_spread_rpm": spread / RPM,
        "shift_end_speed_rpm": pick(omega, last) / RPM,
        "shift_end_vehicle_speed_mps": pick(speed, last),
        "shift_complete": stable[:, -1],
    }


def shift_metrics(built, conditions=None, **tunes) -> dict[str, np.ndarray]:
    """:func:`shift_metrics_batch` on a :class:`~cvtlab.model.Model` under ``conditions``."""
    return shift_metrics_batch(built.cvt, built.drive(conditions), **tunes)
