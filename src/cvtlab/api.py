"""The facade: one call per job, from a :class:`~cvtlab.setup.Setup` to a result.

Each function here translates the parts of a setup into the plain-SI model a
solver wants, runs it and returns its result object. No physics lives here
beyond the reflection of loads and inertias through the driveline.
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.errors import SetupError
from cvtlab.setup import Setup


def resolve_ratio(setup: Setup, ratio) -> tuple[str, float]:
    """``"low"``/``"mid"``/``"high"`` or a number -> (label, ratio)."""
    if isinstance(ratio, str):
        text = ratio.strip().lower()
        if text in ("low", "mid", "high"):
            return text, setup.named_ratio(text)
        try:
            value = float(text.rstrip(":1").rstrip(":")) if text.endswith(":1") else float(text)
        except ValueError:
            raise SetupError("expected low, mid, high or a number such as 2.5",
                             key="--ratio", value=ratio) from None
        ratio = value
    if not (isinstance(ratio, int | float) and math.isfinite(ratio) and ratio > 0):
        raise SetupError("expected a ratio > 0", key="--ratio", value=ratio)
    return f"{ratio:g}:1", float(ratio)


def reflected_driven_inertia(setup: Setup, include_vehicle: bool = True) -> float:
    """Inertia on the secondary shaft, kg m^2: secondary + wheels/track + vehicle mass,
    reflected through the reduction G (J / G^2, m r_w^2 / G^2)."""
    inertia = setup.secondary.inertia
    if include_vehicle:
        reduction, radius = setup.driveline.reduction, setup.driveline.wheel_radius
        inertia += (setup.driveline.inertia + setup.vehicle.mass * radius**2) / reduction**2
    return inertia


def road_load_torque(setup: Setup, secondary_speed: float, grade: float | None = None) -> float:
    """Road-load torque on the secondary shaft (N m) at secondary speed (rad/s).

    Wheel speed = secondary / G, vehicle speed = wheel speed x r_w; the torque
    needed at the secondary is F r_w / (G eta), eta the driveline efficiency.
    """
    driveline = setup.driveline
    speed = secondary_speed / driveline.reduction * driveline.wheel_radius
    force = setup.vehicle.road_load(speed, grade)
    return float(force * driveline.wheel_radius / (driveline.reduction * driveline.efficiency))


def fixed_ratio(setup: Setup, ratio="low", *, torque: float | None = None,
                duration: float | None = None, driven_damping: float = 0.0,
                equilibrium_speed: float | None = None, include_vehicle: bool = True,
                samples: int = 401):
    """Run the thesis's fixed-ratio model (section 3.2) on a setup.

    Parameters
    ----------
    setup : Setup
    ratio : {"low", "mid", "high"} or float
        ``low``/``high`` come from the setup's ratio range, ``mid`` is 1:1.
    torque : float, optional
        Constant engine torque, N m; default: the setup's full-throttle curve.
    duration : float, optional
        Seconds; default: 1.5 x the time the real (nonlinear) spin-up takes to cover 99 % of
        its way to equilibrium (:func:`~cvtlab.solvers.fixed_ratio.settled_duration`).
    driven_damping : float
        Viscous resistance on the driven shaft, N m s/rad.
    equilibrium_speed : float, optional
        Driver speed (rad/s) the run should settle at: sets ``driven_damping``
        so that a constant ``torque`` balances there (the thesis's 153 rpm).
    include_vehicle : bool
        Reflect the vehicle's inertia and road load to the driven shaft; False
        gives the thesis's bare two-pulley Adams model.

    Returns
    -------
    FixedRatioResult

    Examples
    --------
    >>> import cvtlab
    >>> from cvtlab.api import fixed_ratio
    >>> run = fixed_ratio(cvtlab.example("thesis-arctic-cat-2004"), "low",
    ...                   torque=135.58, equilibrium_speed=153 * 3.14159265 / 30,
    ...                   include_vehicle=False)
    >>> round(run.summary["equilibrium_driven_speed_rpm"], 2)
    38.25
    """
    from cvtlab.solvers.fixed_ratio import (
        FixedRatioModel,
        equilibrium_damping,
        settled_duration,
        simulate_fixed_ratio,
    )

    label, value = resolve_ratio(setup, ratio)
    load = (lambda w: road_load_torque(setup, w)) if include_vehicle else None
    if equilibrium_speed is not None:
        if torque is None:
            raise SetupError("an equilibrium speed needs a constant torque (--torque)",
                             key="--equilibrium-speed", value=equilibrium_speed)
        # the damper makes up what the road load does not take at that speed
        driven_damping = equilibrium_damping(value, torque, equilibrium_speed, load)
    engine_torque = torque if torque is not None else setup.engine.torque
    primary_radius = _primary_radius_at(setup, value)
    model = FixedRatioModel(
        ratio=value, driver_inertia=setup.engine.inertia + setup.primary.inertia,
        driven_inertia=reflected_driven_inertia(setup, include_vehicle),
        engine_torque=engine_torque, belt_mass=setup.belt.mass, primary_radius=primary_radius,
        driven_damping=driven_damping, driven_load=load, name=label)
    if duration is None:
        duration = settled_duration(model)
    result = simulate_fixed_ratio(model, duration, samples=samples)
    result.meta.update(setup=setup.name, include_vehicle=include_vehicle,
                       driven_damping_n_m_s_per_rad=driven_damping)
    return result


def _primary_radius_at(setup: Setup, ratio: float) -> float:
    try:
        return setup.radii_at_ratio(ratio)[0]
    except ValueError:
        # an explicit ratio outside the hardware's range: the belt's kinetic energy
        # is then estimated at the nearest stop
        rr = setup.ratio_range
        return rr.low_primary_radius if ratio > rr.low_ratio else rr.high_primary_radius


def drive_for(setup: Setup, *, grade: float | None = None, extra_mass: float = 0.0,
              snow_condition: str | None = None):
    """The engine, driveline and road load around the CVT, as the solvers want them."""
    from cvtlab.solvers.shift_curve import Drive

    engine, driveline, vehicle = setup.engine, setup.driveline, setup.vehicle
    peak_speed, _ = engine.power_peak()
    return Drive(
        engine_torque=engine_torque_table(setup), idle_speed=engine.idle_speed,
        governed_speed=engine.top_speed, max_speed=engine.max_speed,
        power_band=engine.power_band(),
        power_peak_speed=peak_speed, reduction=driveline.reduction,
        wheel_radius=driveline.wheel_radius, efficiency=driveline.efficiency,
        driven_inertia=reflected_driven_inertia(setup) + extra_mass * (
            driveline.wheel_radius / driveline.reduction) ** 2,
        road_load=lambda v: vehicle.road_load(np.maximum(v, 0.0), grade, extra_mass=extra_mass,
                                              snow_condition=snow_condition))


def engine_torque_table(setup: Setup, points: int = 8001):
    """``f(omega, throttle)``: the engine's full-throttle torque (with governor) sampled
    finely and interpolated linearly — the PCHIP curve to ~1e-6, ~20x faster to call."""
    engine = setup.engine
    top = engine.top_speed * 1.2
    grid = np.linspace(0.0, top, points)
    table = engine.torque(grid)

    def torque(omega, throttle=1.0):
        return throttle * np.interp(omega, grid, table, right=0.0)

    return torque


def cvt_model(setup: Setup):
    """The setup's :class:`~cvtlab.physics.cvt.CvtModel` (tables over travel), cached."""
    from cvtlab.physics.cvt import build_cvt_model

    cached = setup.__dict__.get("_cvt_model")
    if cached is None:
        cached = build_cvt_model(setup)
        object.__setattr__(setup, "_cvt_model", cached)
    return cached


def shift_curve(setup: Setup, *, throttle: float = 1.0, grade: float | None = None,
                extra_mass: float = 0.0, snow_condition: str | None = None,
                mode: str = "accelerate", direction: str = "up", points: int = 200):
    """The quasi-static shift curve of a setup (engine rpm vs vehicle speed).

    Parameters
    ----------
    setup : Setup
    throttle : float
        0 < throttle <= 1.
    grade : float, optional
        Road grade, rad (default: the setup's ``vehicle.grade``).
    extra_mass : float
        Payload added to the vehicle mass, kg (a heavier load).
    snow_condition : str, optional
        Snowmobiles: override ``vehicle.snow_condition``.
    mode : {"accelerate", "steady"}
        Full-throttle acceleration (belt carries the engine torque) or steady speed (belt
        carries the road load): see :mod:`cvtlab.solvers.shift_curve`.
    direction : {"up", "down"}
        Upshift or backshift (helix friction hysteresis).

    Returns
    -------
    ShiftCurve

    Examples
    --------
    >>> import cvtlab
    >>> from cvtlab.api import shift_curve
    >>> curve = shift_curve(cvtlab.example("baja-gx9-ch440"))
    >>> 2500 < curve.summary["held_shift_speed_rpm"] < 3500
    True
    """
    from cvtlab.solvers.shift_curve import solve_shift_curve

    drive = drive_for(setup, grade=grade, extra_mass=extra_mass, snow_condition=snow_condition)
    curve = solve_shift_curve(cvt_model(setup), drive, throttle=throttle, mode=mode,
                              direction=direction, points=points)
    curve.meta.update(setup=setup.name, wheel_radius_m=setup.driveline.wheel_radius,
                      reduction=setup.driveline.reduction,
                      grade_rad=setup.vehicle.grade if grade is None else grade,
                      extra_mass_kg=extra_mass)
    return curve


def force_map(setup: Setup, engine_speeds=None, *, throttle: float = 1.0):
    """The clutch force map of a setup at several engine speeds (rad/s; default five
    speeds from engagement to the governed speed)."""
    from cvtlab.solvers.force_map import clutch_force_map

    model = cvt_model(setup)
    if engine_speeds is None:
        low = float(model.flyweight_speed_for_clamp(0.0, model.low_travel))
        engine_speeds = np.linspace(max(low, setup.engine.idle_speed) * 1.1,
                                    setup.engine.top_speed, 5)
    result = clutch_force_map(model, engine_torque_table(setup), engine_speeds,
                              throttle=throttle)
    result.meta.update(setup=setup.name)
    return result


def gearbox_comparison(setup: Setup, ratios=None, *, shift_speed: float | None = None,
                       shift_time: float = 0.3, duration: float = 30.0):
    """The setup's engine and vehicle with an N-speed gearbox instead of the CVT (thesis
    section 2.1.2): returns (GearboxRun, ShiftCurve, comparison dict).

    ``ratios`` default to four gears spread geometrically over the CVT's ratio range.
    """
    from cvtlab.solvers.gearbox import (
        Gearbox,
        compare_cvt_gearbox,
        default_gearbox,
        simulate_gearbox,
    )

    drive = drive_for(setup)
    curve = shift_curve(setup)
    options = {"shift_time": shift_time}
    if shift_speed is not None:
        options["shift_speed"] = shift_speed
    if ratios is None:
        box = default_gearbox(drive, curve.meta["ratio_low"], curve.meta["ratio_high"],
                              **options)
    else:
        box = Gearbox(tuple(ratios), **options).resolved(drive)
    run = simulate_gearbox(
        drive, box, inertia_engine=setup.engine.inertia + setup.primary.inertia,
        inertia_vehicle_at_wheel=setup.driveline.inertia
        + setup.secondary.inertia * setup.driveline.reduction**2,
        mass=setup.vehicle.mass, duration=duration)
    run.meta.update(setup=setup.name)
    return run, curve, compare_cvt_gearbox(curve, run)
