"""Shift metrics for many tunes at once: the sweep engine behind tuning and benchmarks.

The tunes share one geometry (belt, pulleys, flyweight linkage: one
:class:`~cvtlab.physics.cvt.CvtModel`) and differ in the parts a tuner swaps: flyweight
mass, pressure-spring rate and preload, helix angle (single angle), torsion rate and
preload, secondary spring. The shift is parametrised by primary travel: at each of
``nodes`` travels between the stops the engine speed that balances the primary sheave,
``C(s) m/m0 w^2 - F_spring(s) = F_p,req(T_e(w), w, s)``, is solved for every tune at once
(:func:`~cvtlab.roots.solve_bracketed`, to :data:`SPEED_TOLERANCE`), and the
vehicle speed follows from the ratio. The same force laws as
:mod:`cvtlab.solvers.shift_curve` (tested equal to it); full throttle, upshift.

The tunes are solved :data:`CHUNK_SIZE` at a time: each chunk's working arrays are a few
tunes x nodes tables, so a sweep of any length runs in the memory of its output arrays plus
one chunk, and the results do not depend on the chunk size (every tune is solved on its
own; tested).
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.constants import RPM
from cvtlab.errors import SetupError
from cvtlab.metrics import BAND_MARGIN
from cvtlab.physics import belt as belt_closure
from cvtlab.physics.cvt import CvtModel, uniform_primary_clamp
from cvtlab.roots import solve_bracketed

#: Tunes solved together. Each chunk holds a few dozen tables of tunes x nodes floats (about
#: 30 MB at 81 nodes); larger chunks gain nothing once the per-call overhead is spread.
CHUNK_SIZE = 256
#: Engine-speed tolerance of each balance, rad/s (relative, plus an absolute floor): a root
#: lies within this of the exact balance of the tabulated model (2e-9 rpm at 3000 rpm).
SPEED_TOLERANCE = (1e-12, 1e-9)
METRICS = ("engagement_speed_rpm", "shift_out_speed_rpm", "shift_out_vehicle_speed_mps",
           "shift_out_travel_mm", "held_shift_speed_rpm", "held_shift_spread_rpm",
           "shift_end_speed_rpm", "shift_end_vehicle_speed_mps", "shift_complete")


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
                        nodes: int = 81, chunk_size: int = CHUNK_SIZE,
                        held: bool = True, node_speeds: bool = False
                        ) -> dict[str, np.ndarray]:
    """Shift-out, held and shift-end speeds for N tunes (parameter arrays of length N).

    Parameters not given keep the model's values. ``flyweight_mass_scale`` multiplies the
    flyweight mass (the coefficient C(s) is proportional to it); ``spring_preload`` is the
    primary spring force at travel 0 (N); ``helix_angle`` in rad (single-angle helices).
    ``chunk_size`` tunes are solved at a time (memory; the results do not depend on it).
    ``held`` False leaves the held-shift speed and spread out (NaN): the shift's ends alone.
    ``node_speeds`` True adds ``node_engine_speed_rpm``, N x ``nodes``: the balance at each
    travel node (NaN where there is none below the engine's highest speed).

    Returns
    -------
    dict of numpy.ndarray
        ``engagement_speed_rpm``, ``shift_out_speed_rpm``, ``shift_out_vehicle_speed_mps``,
        ``held_shift_speed_rpm`` and ``held_shift_spread_rpm`` (median and 90-10 percentile
        range over time in the shifting band, as :mod:`cvtlab.metrics` defines them),
        ``shift_end_speed_rpm``, ``shift_end_vehicle_speed_mps``; NaN where a tune cannot
        shift below the governed speed.
    """
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int | np.integer) or \
            chunk_size < 1:
        raise SetupError("expected a whole number >= 1", key="chunk_size", value=chunk_size)
    tunes = {"flyweight_mass_scale": flyweight_mass_scale, "spring_rate": spring_rate,
             "spring_preload": spring_preload, "helix_angle": helix_angle,
             "torsion_rate": torsion_rate, "torsion_preload": torsion_preload,
             "secondary_spring_rate": secondary_spring_rate,
             "secondary_spring_preload": secondary_spring_preload}
    count = max(np.size(p) for p in (*tunes.values(), 1) if p is not None)
    nodes_at = _Nodes(model, nodes)
    s = nodes_at.travel
    defaults = {"flyweight_mass_scale": 1.0, "spring_rate": nodes_at.spring_rate,
                "spring_preload": nodes_at.spring[0, 0] - nodes_at.spring_rate * s[0, 0],
                "helix_angle": model.helix.angle(0.0), "torsion_rate": model.torsion_rate,
                "torsion_preload": model.torsion_preload,
                "secondary_spring_rate": model.secondary_spring_rate,
                "secondary_spring_preload": model.secondary_spring_preload}
    linear_spring = spring_rate is not None or spring_preload is not None
    columns = {key: _column(value, defaults[key], count) for key, value in tunes.items()}
    out = {key: np.empty(count, bool if key == "shift_complete" else float) for key in METRICS}
    if node_speeds:
        out["node_engine_speed_rpm"] = np.empty((count, nodes))
    for first in range(0, count, chunk_size):
        rows = slice(first, min(first + chunk_size, count))
        found = _chunk_metrics(model, drive, throttle, nodes_at,
                               {key: column[rows] for key, column in columns.items()},
                               linear_spring, held)
        for key in out:
            out[key][rows] = found[key]
    return out


class _Nodes:
    """What the travel nodes share across tunes: the travels (a 1 x nodes row), the geometry
    there, the setup's own flyweight coefficient and spring, and the rate of its spring."""

    def __init__(self, model: CvtModel, nodes: int):
        self.travel = s = np.linspace(model.low_travel, model.high_travel, nodes)[None, :]
        self.r_p, _, self.th_p, self.th_s, self.x_s, self.ratio = model.geometry_at(s)
        self.coefficient = model.at(model.flyweight_coefficient, s)
        self.spring = model.at(model.spring_force, s)
        self.spring_rate = (model.spring_force[-1] - model.spring_force[0]) / (
            model.travel[-1] - model.travel[0])


def _chunk_metrics(model, drive, throttle, at, tune, linear_spring, held=True):
    """The metrics of one chunk of tunes (``tune``: rows x 1 columns of the parameters)."""
    s = at.travel
    scale = tune["flyweight_mass_scale"]
    count, nodes = scale.shape[0], s.shape[1]
    coefficient = scale * at.coefficient
    if linear_spring:  # a linear spring replaces the setup's own
        rate, preload = tune["spring_rate"], tune["spring_preload"]
        spring = preload + rate * s
    else:
        spring = np.broadcast_to(at.spring, (count, nodes))
    engage_squared = spring[:, 0] / coefficient[:, 0]
    if model.deadzone_coefficient.size:  # an open clutch closes across its dead zone
        dz_travel = np.linspace(0.0, model.low_travel, model.deadzone_coefficient.size)
        if linear_spring:
            dz_spring = preload + rate * dz_travel[None, :]
        else:
            dz_spring = np.broadcast_to(model.deadzone_spring, (count, dz_travel.size))
        crossing = dz_spring / (scale * model.deadzone_coefficient[None, :])
        engage_squared = np.maximum(engage_squared, crossing.max(axis=1))
    spring = spring + model.sheave_friction  # upshift: friction opposes the flyweights
    theta = tune["helix_angle"]
    lead = np.tan(theta - math.atan(model.helix_friction))  # opening: tan(theta - rho)
    twist = at.x_s / (model.helix_radius * np.tan(theta))  # single-angle helix
    torsion = tune["torsion_rate"] * (tune["torsion_preload"] + twist)
    axial = tune["secondary_spring_preload"] + tune["secondary_spring_rate"] * at.x_s
    terms = _balance_terms(model, at, coefficient, spring, torsion, lead, axial)
    low = np.sqrt(np.maximum(spring, 0.0) / coefficient)
    omega = _balance_speeds(model, drive, throttle, terms, low)
    ratio = at.ratio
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
    if held:
        held, spread = _held_over_time(model, drive, throttle, omega, speed, ratio, stable)
    else:
        held = spread = np.full(count, np.nan)

    def pick(values, index):
        return np.where(any_found, values[rows, index], np.nan)

    return {
        "engagement_speed_rpm": np.sqrt(engage_squared) / RPM,
        "shift_out_speed_rpm": pick(omega, start) / RPM,
        "shift_out_vehicle_speed_mps": pick(speed, start),
        "shift_out_travel_mm": np.where(any_found, s[0, start] * 1e3, np.nan),
        "held_shift_speed_rpm": held / RPM,
        "held_shift_spread_rpm": spread / RPM,
        "shift_end_speed_rpm": pick(omega, last) / RPM,
        "shift_end_vehicle_speed_mps": pick(speed, last),
        "shift_complete": stable[:, -1],
        "node_engine_speed_rpm": omega / RPM,
    }


def _balance_terms(model, at, coefficient, spring, torsion, lead, axial):
    """The arrays of the balance residual (:func:`_residual`) at each tune and node.

    The secondary clamp is ``F_s = max(k T r + tau_t, 0) / (R tan(theta - rho)) + F_ax``
    (``k`` the helix's torque share, ``r`` the ratio, ``tau_t`` the torsion spring's torque,
    ``F_ax`` the axial spring). The uniform closure needs the primary clamp ``F_p = u F_s``,
    ``u = tan(beta_s) theta_p / (theta_s tan(beta_p))``, so its constant part is folded into
    the spring force and its cam part into one gain; creep theory needs the parts apart.
    """
    terms = {"coefficient": coefficient, "cam_gain": model.torque_share * at.ratio,
             "torsion": torsion}
    per_cam = 1.0 / (model.helix_radius * lead)
    if model.thrust_model == "uniform":
        factor = uniform_primary_clamp(1.0, at.th_p, at.th_s, model.primary_half_angle,
                                       model.secondary_half_angle)
        return {**terms, "constant": spring + factor * axial, "gain": factor * per_cam}
    return {**terms, "spring": spring, "per_cam": per_cam, "axial": axial, "r_p": at.r_p,
            "th_p": at.th_p, "th_s": at.th_s}


def _residual(model, drive, throttle, omega, terms):
    """Flyweights minus spring minus the clamp the belt needs (N) at engine speed ``omega``;
    ``terms`` from :func:`_balance_terms`, broadcastable against ``omega``."""
    torque = drive.engine_torque(omega, throttle)
    cam = np.maximum(terms["cam_gain"] * torque + terms["torsion"], 0.0)
    flyweights = terms["coefficient"] * np.square(omega)
    if "constant" in terms:
        return flyweights - terms["constant"] - terms["gain"] * cam
    r_p = terms["r_p"]
    f_s = cam * terms["per_cam"] + terms["axial"]
    tc = model.belt_mass_per_length * np.square(omega * r_p)
    state = belt_closure.solve_tensions(f_s, torque / r_p, terms["th_s"],
                                        model.secondary_half_angle, model.belt_friction, tc)
    required = belt_closure.primary_clamp_required(
        state.tight_tension, state.slack_tension, state.active_arc, terms["th_p"],
        model.primary_half_angle, model.belt_friction, tc)
    return flyweights - terms["spring"] - required


def _balance_speeds(model, drive, throttle, terms, low):
    """Engine speed (rad/s) of the balance at each tune and node, between ``low`` (the
    flyweights just beat the spring) and the engine's highest speed; NaN where it has none
    there."""
    shape = low.shape
    high = np.full(shape, drive.max_speed)
    f_low = _residual(model, drive, throttle, low, terms)
    f_high = _residual(model, drive, throttle, high, terms)
    ok = (f_low < 0) & (f_high > 0)
    omega = np.full(shape, np.nan)
    if ok.any():
        index = np.nonzero(ok)
        flat = {key: np.broadcast_to(value, shape)[index] for key, value in terms.items()}

        def at_points(w, open_):
            return _residual(model, drive, throttle, w,
                             {key: value[open_] for key, value in flat.items()})

        relative, absolute = SPEED_TOLERANCE
        omega[index] = solve_bracketed(at_points, low[index], high[index], f_low=f_low[index],
                                       f_high=f_high[index], xtol=relative, atol=absolute,
                                       indexed=True)
    return omega


def shift_metrics(built, conditions=None, **tunes) -> dict[str, np.ndarray]:
    """:func:`shift_metrics_batch` on a :class:`~cvtlab.model.Model` under ``conditions``."""
    return shift_metrics_batch(built.cvt, built.drive(conditions), **tunes)
