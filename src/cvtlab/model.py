"""One build step: a validated :class:`~cvtlab.setup.Setup` becomes one immutable
:class:`Model` that every solver accepts (shift curve, batch metrics, force map, fixed ratio,
gearbox, time domain).

Every part field a solver needs is read here, once: the CVT's tables over primary travel
(:class:`~cvtlab.physics.cvt.CvtModel`), the engine's torque table, the inertias reflected
to the shafts, the driveline and the road-load coefficients. The time domain's scalar fast
path is derived from this model, not from the setup, so the two cannot drift apart.

*Model options* (:class:`ModelOptions`) choose the physics: the shift model, the moving
sheave's damping and mass, a belt that never slips, the idle governor, the belt closure.
*Conditions* (:class:`Conditions`) are the load a curve or a run is under: grade, payload,
an extra force, the snow. *Solver options* (tolerances, output grid) belong to the solvers.

>>> import cvtlab
>>> model = build_model(cvtlab.example("baja-gx9-ch440"))
>>> round(model.low_ratio, 3), round(model.high_ratio, 3)
(3.895, 0.821)
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from cvtlab.constants import GRAVITY
from cvtlab.errors import SetupError

SHIFT_MODELS = ("force", "quasi_static", "lag", "fixed")
#: Default overdamped sheave damping c, N s/m: a 25-45 ms time constant against the
#: 35-65 kN/m force stiffness of the bundled examples (calibrate on logs).
SHEAVE_DAMPING = 1500.0
#: Points of the engine's full-throttle torque table (linear between them: the PCHIP curve
#: to ~1e-6, ~20x faster to evaluate).
TORQUE_TABLE_POINTS = 8001
#: Up to this many speeds at once the torque table is searched (:func:`numpy.interp`); past
#: it, index arithmetic on the evenly spaced table is faster (a binary search of scattered
#: speeds misses the cache: ~6x at 10,000)
SEARCH_SIZE = 256


@dataclass(frozen=True)
class ModelOptions:
    """The physics a :class:`Model` is built with.

    Parameters
    ----------
    shift_model : {"force", "quasi_static", "lag", "fixed"}
        How the moving sheave moves in time (:mod:`cvtlab.solvers.simulate_model`).
    sheave_damping : float, optional
        c of the force-driven sheave, N s/m; default the setup's ``primary.sheave_damping``,
        else :data:`SHEAVE_DAMPING`.
    sheave_mass : float, optional
        Moving mass of the shift, kg; default the setup's moving sheaves
        (``primary.moving_sheave_mass`` plus ``secondary.moving_sheave_mass`` reflected
        through the belt). Used by the force and quasi-static models.
    shift_time_constant : float
        Time constant of the ``lag`` model, s.
    fixed_travel : float, optional
        Primary travel of the ``fixed`` model, m (default the low stop).
    belt_slip : bool
        False: an ideal belt that never slips (the thesis's Adams models).
    idle_control : bool
        An idle governor holds the idle speed at closed throttle.
    thrust_model : {"uniform", "creep"}, optional
        Belt closure; default the setup's ``belt.thrust_model``.
    engine_torque : float or callable, optional
        A motor in place of the engine: a constant torque (N m) or ``f(omega) -> N m``,
        whatever the throttle (the thesis's Adams models drove the pulley so).
    travel_points : int
        Points of the CVT tables over primary travel.
    """

    shift_model: str = "force"
    sheave_damping: float | None = None
    sheave_mass: float | None = None
    shift_time_constant: float = 0.1
    fixed_travel: float | None = None
    belt_slip: bool = True
    idle_control: bool = True
    thrust_model: str | None = None
    engine_torque: object = None
    travel_points: int = 801

    def __post_init__(self):
        if self.shift_model not in SHIFT_MODELS:
            raise SetupError(f"unknown shift model; expected one of {', '.join(SHIFT_MODELS)}",
                             key="shift_model", value=self.shift_model)
        for key, positive in (("sheave_damping", True), ("sheave_mass", False),
                              ("shift_time_constant", True)):
            value = getattr(self, key)
            if value is None:
                continue
            ok = isinstance(value, int | float) and not isinstance(value, bool) and \
                math.isfinite(value) and (value > 0 if positive else value >= 0)
            if not ok:
                raise SetupError(f"expected a finite number {'>' if positive else '>='} 0",
                                 key=key, value=value)
        if self.sheave_mass and self.shift_model not in ("force", "quasi_static"):
            raise SetupError("a moving-sheave mass needs shift_model 'force' or 'quasi_static'",
                             key="sheave_mass", value=self.sheave_mass)
        if self.thrust_model not in (None, "uniform", "creep"):
            raise SetupError("expected 'uniform' or 'creep'", key="thrust_model",
                             value=self.thrust_model)
        for key in ("belt_slip", "idle_control"):
            if not isinstance(getattr(self, key), bool):
                raise SetupError("expected True or False", key=key, value=getattr(self, key))
        motor = self.engine_torque
        if motor is not None and not callable(motor) and not (
                isinstance(motor, int | float) and not isinstance(motor, bool)
                and math.isfinite(motor)):
            raise SetupError("expected a torque in N m or a callable omega -> N m",
                             key="engine_torque", value=motor)
        if isinstance(self.travel_points, bool) or not isinstance(self.travel_points, int) or \
                self.travel_points < 11:
            raise SetupError("expected a whole number >= 11", key="travel_points",
                             value=self.travel_points)


@dataclass(frozen=True)
class Conditions:
    """The load a shift curve or a run is under (SI floats, or strings with units).

    ``grade`` None: the setup's ``vehicle.grade``; ``snow_condition`` None: the setup's.
    Each value is checked by :func:`cvtlab.conditions.condition`.
    """

    grade: float | None = None
    extra_mass: float = 0.0
    extra_force: float = 0.0
    snow_condition: str | None = None

    def __post_init__(self):
        from cvtlab.conditions import condition, optional_condition
        from cvtlab.parts.driveline import SNOW_RESISTANCE

        object.__setattr__(self, "grade", optional_condition("grade", self.grade))
        object.__setattr__(self, "extra_mass", condition("extra_mass", self.extra_mass))
        object.__setattr__(self, "extra_force", condition("extra_force", self.extra_force))
        if self.snow_condition is not None and self.snow_condition not in SNOW_RESISTANCE:
            raise SetupError(f"expected one of {', '.join(SNOW_RESISTANCE)}",
                             key="snow_condition", value=self.snow_condition)


@dataclass(frozen=True)
class Drive:
    """What lies around the CVT, as the shift-curve solver needs it (SI, callables).

    ``engine_torque(omega, throttle)`` full-throttle torque x throttle (N m);
    ``road_load(v)`` resisting force (N) at vehicle speed v (m/s).
    """

    engine_torque: object
    idle_speed: float
    governed_speed: float
    power_band: tuple[float, float]
    power_peak_speed: float
    reduction: float
    wheel_radius: float
    efficiency: float
    road_load: object
    #: highest engine speed with any full-throttle torque (end of the governor's droop)
    max_speed: float | None = None
    #: inertia on the secondary shaft: secondary + wheels + vehicle mass reflected, kg m^2
    driven_inertia: float | None = None

    def __post_init__(self):
        if self.max_speed is None:
            object.__setattr__(self, "max_speed", 1.03 * self.governed_speed)

    def secondary_speed(self, vehicle_speed):
        return np.asarray(vehicle_speed) * self.reduction / self.wheel_radius

    def vehicle_speed(self, secondary_speed):
        return np.asarray(secondary_speed) * self.wheel_radius / self.reduction

    def load_torque(self, vehicle_speed):
        """Road-load torque on the secondary shaft, N m."""
        return self.road_load(vehicle_speed) * self.wheel_radius / (self.reduction
                                                                   * self.efficiency)


@dataclass(frozen=True)
class EngineModel:
    """The engine as the solvers use it: the full-throttle torque table (torque scale and
    governor applied) on ``speeds`` (rad/s) with ``torques`` (N m), and its speeds."""

    speeds: np.ndarray
    torques: np.ndarray
    idle_speed: float
    governed_speed: float
    max_speed: float
    power_peak_speed: float
    power_peak: float
    power_band: tuple[float, float]
    inertia: float
    #: the mechanical governor's response time (s; 0: it acts at once) and, with one, the
    #: table without the governor's cut (``open_torques``, N m) and the governor's law
    #: (no-load speed ``governed_speed``, ``governor_band`` rad/s, ``governor_exponent``):
    #: the time domain then applies the cut at the speed the lagging governor senses
    governor_time_constant: float = 0.0
    open_torques: np.ndarray | None = None
    governor_band: float | None = None
    governor_exponent: float = 2.0
    #: the table's segment slopes when its speeds are evenly spaced (None otherwise): the
    #: segment of a speed is then found by arithmetic instead of a binary search
    slopes: np.ndarray | None = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        steps = np.diff(self.speeds)
        even = steps.size > 0 and np.all(steps > 0) and \
            np.ptp(steps) <= 1e-9 * (self.speeds[-1] - self.speeds[0]) / steps.size
        object.__setattr__(self, "slopes", np.diff(self.torques) / steps if even else None)

    def torque(self, omega, throttle=1.0):
        """Full-throttle torque x throttle (N m) at engine speed ``omega`` (rad/s).

        Linear in the table, its first value below it and 0 above it, as
        :func:`numpy.interp` with ``right=0``. On an evenly spaced table an array of more
        than :data:`SEARCH_SIZE` speeds finds its segments by index arithmetic instead of
        a binary search (the same formula on the same segment, so the same values to the
        last bit but where a speed sits on a node, within a rounding there).
        """
        if self.slopes is None or np.size(omega) <= SEARCH_SIZE:
            return throttle * np.interp(omega, self.speeds, self.torques, right=0.0)
        speeds, last = self.speeds, self.speeds.size - 2
        low, high = speeds[0], speeds[-1]
        x = np.asarray(omega, dtype=float)
        inside = np.minimum(np.maximum(x, low), high)  # NaN stays NaN
        k = np.fmin((inside - low) * ((last + 1) / (high - low)), last).astype(np.intp)
        value = self.slopes[k] * (inside - speeds[k]) + self.torques[k]  # NaN: k = last
        return throttle * np.where(x > high, 0.0, value)

    def governor_share(self, omega_governor):
        """Share ``1 - x^p`` of the open-throttle torque the governor leaves when it senses
        the speed ``omega_governor`` (rad/s; 1 without a lagging governor)."""
        if self.open_torques is None:
            return np.ones_like(np.asarray(omega_governor, float))
        depth = np.clip(1.0 - (self.governed_speed - np.asarray(omega_governor, float))
                        / self.governor_band, 0.0, 1.0)
        return 1.0 - depth ** self.governor_exponent

    def open_torque(self, omega, throttle=1.0):
        """Torque x throttle (N m) without the governor's cut (the lagging governor's
        time domain multiplies it by :meth:`governor_share`)."""
        table = self.torques if self.open_torques is None else self.open_torques
        return throttle * np.interp(omega, self.speeds, table, right=0.0)


@dataclass(frozen=True)
class VehicleModel:
    """Vehicle mass and road-load coefficients (SI)."""

    mass: float
    rolling_resistance: float
    snow_condition: str
    drag_term: float  #: 1/2 rho Cd A, N / (m/s)^2
    track_speed_drag: float  #: N / (m/s)
    grade: float  #: rad
    #: traction law of the driven tyres (:class:`cvtlab.physics.tyre.TyreModel`); None: rigid
    tire: object = None

    def resistance_coefficient(self, snow_condition: str | None = None) -> float:
        """Rolling (or track) coefficient plus the snow's, force / weight."""
        from cvtlab.parts.driveline import SNOW_RESISTANCE

        snow = self.snow_condition if snow_condition is None else snow_condition
        return self.rolling_resistance + SNOW_RESISTANCE[snow]

    def load_terms(self, conditions: Conditions) -> tuple[float, float]:
        """``(rolling, constant)`` forces (N) under ``conditions``: the rolling resistance
        at speed (before its smoothing at standstill) and the speed-independent rest
        (grade and extra force)."""
        grade = self.grade if conditions.grade is None else conditions.grade
        weight = (self.mass + conditions.extra_mass) * GRAVITY
        return (self.resistance_coefficient(conditions.snow_condition) * weight
                * math.cos(grade), weight * math.sin(grade) + conditions.extra_force)

    def road_load(self, speed, conditions: Conditions):
        """Resisting force (N) at vehicle speed ``speed`` (m/s): rolling or track resistance
        smoothed to zero at standstill over 5 cm/s (a tanh, so a vehicle at rest is not
        pushed back), track losses b v, aero 1/2 rho Cd A v^2, grade and extra force."""
        from cvtlab.parts.driveline import ROLLING_SMOOTHING

        speed = np.maximum(np.asarray(speed, dtype=float), 0.0)
        rolling, constant = self.load_terms(conditions)
        return (rolling * np.tanh(speed / ROLLING_SMOOTHING) + self.track_speed_drag * speed
                + self.drag_term * speed**2 + constant)


@dataclass(frozen=True)
class Model:
    """A setup built for the solvers: immutable, SI floats and tables only.

    Build with :func:`build_model`. ``setup`` is kept for provenance (names, results).
    """

    name: str
    setup: object = field(repr=False, compare=False)
    options: ModelOptions
    cvt: object  #: :class:`~cvtlab.physics.cvt.CvtModel`
    engine: EngineModel
    vehicle: VehicleModel
    low_ratio: float
    high_ratio: float
    driver_inertia: float  #: engine + primary, kg m^2 (the flyweights' own: cvt table)
    secondary_inertia: float
    driveline_inertia: float  #: wheels, axles, track at the wheel axle, kg m^2
    reduction: float
    wheel_radius: float
    efficiency: float
    belt_mass: float
    sheave_damping: float
    sheave_mass: float  #: the setup's moving sheaves, or the option
    secondary_sheave_mass: float  #: its part of sheave_mass, reflected by (dx_s/ds)^2
    engage_speed: float | None  #: closing speed of an open clutch (dead zone), rad/s

    def __getstate__(self):
        """The fields (the solvers' memo of prepared runs,
        :func:`cvtlab.solvers.simulate._prepared`, stays behind)."""
        return {name: value for name, value in self.__dict__.items()
                if not name.startswith("_prepared")}

    @property
    def torque_per_throttle(self):
        """The engine's full-throttle torque function ``f(omega, throttle)``."""
        return self.engine.torque

    def driven_inertia(self, conditions: Conditions | None = None) -> float:
        """Inertia on the secondary shaft, kg m^2: the secondary plus the wheels and the
        vehicle (with any payload) reflected through the reduction, J / G^2, m r_w^2 / G^2."""
        extra = 0.0 if conditions is None else conditions.extra_mass
        G, r_w = self.reduction, self.wheel_radius
        return self.secondary_inertia + (self.driveline_inertia
                                         + (self.vehicle.mass + extra) * r_w**2) / G**2

    def road_load(self, speed, conditions: Conditions | None = None):
        """Road load (N) at ``speed`` (m/s) under ``conditions``."""
        return self.vehicle.road_load(speed, conditions or Conditions())

    def drive(self, conditions: Conditions | None = None):
        """What lies around the CVT under ``conditions``, as the shift-curve, batch and
        gearbox solvers take it (:class:`Drive`)."""
        conditions = conditions or Conditions()
        engine, vehicle = self.engine, self.vehicle
        return Drive(
            engine_torque=engine.torque, idle_speed=engine.idle_speed,
            governed_speed=engine.governed_speed, max_speed=engine.max_speed,
            power_band=engine.power_band, power_peak_speed=engine.power_peak_speed,
            reduction=self.reduction, wheel_radius=self.wheel_radius,
            efficiency=self.efficiency, driven_inertia=self.driven_inertia(conditions),
            road_load=lambda v: vehicle.road_load(v, conditions))

    def with_options(self, **changes) -> Model:
        """The same setup built with other model options."""
        return build_model(self.setup, dataclasses.replace(self.options, **changes))


def _engine_model(engine) -> EngineModel:
    """The engine's tables, built once per engine (by value: a sweep's or a calibration's
    trials share the engine they do not vary; the arrays are read-only)."""
    try:
        hash(engine)
    except TypeError:  # a field the user gave as a list: built every time
        return _build_engine_model(engine)
    return _engine_model_of(engine)


@functools.lru_cache(maxsize=32)
def _engine_model_of(engine) -> EngineModel:
    built = _build_engine_model(engine)
    for array in (built.speeds, built.torques, built.open_torques):
        if array is not None:
            array.flags.writeable = False
    return built


def _build_engine_model(engine) -> EngineModel:
    grid = np.linspace(0.0, engine.top_speed * 1.2, TORQUE_TABLE_POINTS)
    peak_speed, peak_power = engine.power_peak()
    lag = engine.governor_time_constant
    return EngineModel(speeds=grid, torques=np.asarray(engine.torque(grid), float),
                       idle_speed=engine.idle_speed, governed_speed=engine.top_speed,
                       max_speed=engine.max_speed, power_peak_speed=peak_speed,
                       power_peak=peak_power, power_band=engine.power_band(),
                       inertia=engine.inertia,
                       governor_time_constant=0.0 if lag is None else float(lag),
                       open_torques=None if lag is None else np.asarray(
                           engine.torque(grid, governor=False), float),
                       governor_band=engine.governor_band,
                       governor_exponent=engine.governor_exponent)


def _secondary_reflection(cvt) -> float:
    """Mean of (dx_s/ds)^2 over the travel: how much of the secondary sheave's mass the
    primary sheave carries when the belt moves both (x_s the secondary travel)."""
    slope = np.gradient(cvt.secondary_travel, cvt.travel)
    return float(np.mean(slope**2))


def build_model(setup, options: ModelOptions | None = None) -> Model:
    """Build the :class:`Model` of ``setup`` (cached on the setup per options).

    Parameters
    ----------
    setup : Setup
    options : ModelOptions, optional

    Raises
    ------
    SetupError
        The hardware cannot work (flyweights that never close the clutch, a self-locking
        helix, ...), or bad options.
    """
    from cvtlab.physics.cvt import build_cvt_model
    from cvtlab.physics.tyre import TyreModel

    options = options or ModelOptions()
    cache = setup.__dict__.setdefault("_models", {})
    if options in cache:
        return cache[options]
    cvt = build_cvt_model(setup, points=options.travel_points,
                          thrust_model=options.thrust_model)
    for direction in (1, -1):  # a self-locking helix is a setup error now, not mid-run
        cvt.secondary_clamp(0.0, cvt.travel, direction)
    primary, secondary = setup.primary, setup.secondary
    driveline, vehicle = setup.driveline, setup.vehicle
    reflection = _secondary_reflection(cvt)
    if options.sheave_mass is not None:
        sheave_mass, secondary_share = options.sheave_mass, 0.0
    else:
        secondary_share = secondary.moving_sheave_mass * reflection
        sheave_mass = primary.moving_sheave_mass + secondary_share
    damping = options.sheave_damping or primary.sheave_damping or SHEAVE_DAMPING
    model = Model(
        name=setup.name, setup=setup, options=options, cvt=cvt,
        engine=_engine_model(setup.engine),
        vehicle=VehicleModel(
            mass=vehicle.mass, rolling_resistance=vehicle.rolling_resistance,
            snow_condition=vehicle.snow_condition,
            drag_term=0.5 * vehicle.air_density * vehicle.drag_coefficient
            * vehicle.frontal_area, track_speed_drag=vehicle.track_speed_drag,
            grade=vehicle.grade, tire=TyreModel.of(vehicle)),
        low_ratio=float(cvt.ratio_at(cvt.low_travel)),
        high_ratio=float(cvt.ratio_at(cvt.high_travel)),
        driver_inertia=setup.engine.inertia + primary.inertia,
        secondary_inertia=secondary.inertia, driveline_inertia=driveline.inertia,
        reduction=driveline.reduction, wheel_radius=driveline.wheel_radius,
        efficiency=driveline.efficiency, belt_mass=setup.belt.mass, sheave_damping=damping,
        sheave_mass=sheave_mass, secondary_sheave_mass=secondary_share,
        engage_speed=cvt.closing_speed() if primary.deadzone > 0 else None)
    if options.fixed_travel is not None and not (
            cvt.low_travel <= options.fixed_travel <= cvt.high_travel):
        raise SetupError(f"fixed travel must lie between the stops {cvt.low_travel:.6g} and "
                         f"{cvt.high_travel:.6g} m", key="fixed_travel",
                         value=options.fixed_travel)
    cache[options] = model
    return model
