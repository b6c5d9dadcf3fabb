"""Fixed-ratio rigid-body solver: the thesis's three MSC Adams models.

Thesis section 3.2.3 builds three Adams models with the pulleys frozen at one
ratio each (low 4:1, 1:1, high); a motor applies a constant 100 lb·ft to the
driver pulley and the belt does not slip. Section 4.2.2 plots RPM vs time
until the speeds settle (low model: driver 153 rpm, driven 38.25 rpm).

With a non-slipping belt the two pulleys are kinematically tied, so the
model has one degree of freedom, the driver speed omega_p. All values are
SI floats (rad/s, N·m, kg·m^2, N·m·s/rad).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cvtlab.constants import RPM
from cvtlab.errors import SetupError, SolverError
from cvtlab.numerics import brent
from cvtlab.results import Result

# Fraction of a first-order step reached after one time constant: 1 - 1/e = 63.2 %.
ONE_TIME_CONSTANT = 1.0 - math.exp(-1.0)
# Upper end of the equilibrium search (about 10 million rpm): beyond any CVT.
_SEARCH_LIMIT_RAD_S = 1.0e6


def _positive(name: str, value: object, allow_zero: bool = False) -> None:
    ok = (isinstance(value, int | float) and not isinstance(value, bool)
          and math.isfinite(value) and (value >= 0 if allow_zero else value > 0))
    if not ok:
        expected = "a finite number >= 0" if allow_zero else "a finite number > 0"
        raise SetupError(f"expected {expected}", key=name, value=value)


@dataclass(frozen=True)
class FixedRatioModel:
    """Driver and driven pulley at a fixed ratio, joined by a non-slipping belt.

    Parameters
    ----------
    ratio : float
        Speed reduction R = omega_driver / omega_driven = r_secondary / r_primary (> 0).
    driver_inertia : float
        Engine + primary inertia J_p, kg·m^2 (> 0).
    driven_inertia : float
        Secondary + everything on the driven side reflected to the secondary
        shaft, J_s, kg·m^2 (> 0).
    engine_torque : float or callable
        Constant torque on the driver, N·m, or ``f(omega_driver_rad_s) -> N·m``.
    belt_mass : float
        Belt mass m, kg (default 0). Its kinetic energy 1/2 m (r_p omega_p)^2
        adds m r_p^2 to the driver-side inertia.
    primary_radius : float
        Primary pitch radius r_p, m (default 0).
    driven_damping : float
        Viscous resistance c on the driven shaft, N·m·s/rad (default 0).
    driven_load : callable, optional
        ``f(omega_driven_rad_s) -> N·m`` resisting torque on the driven shaft
        (e.g. a road load reflected through the driveline).
    name : str
        Label, e.g. ``"low"``.
    """

    ratio: float
    driver_inertia: float
    driven_inertia: float
    engine_torque: float | Callable[[float], float]
    belt_mass: float = 0.0
    primary_radius: float = 0.0
    driven_damping: float = 0.0
    driven_load: Callable[[float], float] | None = None
    name: str = "fixed-ratio"

    def __post_init__(self):
        _positive("ratio", self.ratio)
        _positive("driver_inertia", self.driver_inertia)
        _positive("driven_inertia", self.driven_inertia)
        _positive("belt_mass", self.belt_mass, allow_zero=True)
        _positive("primary_radius", self.primary_radius, allow_zero=True)
        _positive("driven_damping", self.driven_damping, allow_zero=True)
        if not callable(self.engine_torque):
            if isinstance(self.engine_torque, bool) or not isinstance(
                    self.engine_torque, int | float) or not math.isfinite(self.engine_torque):
                raise SetupError("expected a finite torque in N·m or a callable "
                                 "omega_driver -> torque", key="engine_torque",
                                 value=self.engine_torque)
        if self.driven_load is not None and not callable(self.driven_load):
            raise SetupError("expected None or a callable omega_driven -> torque",
                             key="driven_load", value=self.driven_load)

    @property
    def driver_side_inertia(self) -> float:
        """J_p + m r_p^2: what the engine accelerates directly (kg·m^2)."""
        return self.driver_inertia + self.belt_mass * self.primary_radius ** 2

    @property
    def effective_inertia(self) -> float:
        """J_eff = J_p + m r_p^2 + J_s / R^2, all reflected to the driver shaft (kg·m^2)."""
        return self.driver_side_inertia + self.driven_inertia / self.ratio ** 2

    def torque_at(self, driver_speed: float) -> float:
        """Engine torque T_e(omega_p) in N·m."""
        if callable(self.engine_torque):
            return float(self.engine_torque(driver_speed))
        return float(self.engine_torque)

    def driven_resistance(self, driven_speed: float) -> tuple[float, float]:
        """(viscous, load) resisting torques on the driven shaft at omega_s, N·m."""
        load = 0.0 if self.driven_load is None else float(self.driven_load(driven_speed))
        return self.driven_damping * driven_speed, load

    def net_driver_torque(self, driver_speed: float) -> float:
        """J_eff d omega_p/dt = T_e(omega_p) - (c omega_s + T_load(omega_s)) / R, N·m."""
        viscous, load = self.driven_resistance(driver_speed / self.ratio)
        return self.torque_at(driver_speed) - (viscous + load) / self.ratio


class FixedRatioResult(Result):
    """Time series and summary of :func:`simulate_fixed_ratio`."""

    def plot(self, path=None, **kwargs):
        """RPM vs time as in thesis Figures 31-33.

        Forwards to :func:`cvtlab.plotting.fixed_ratio.plot_fixed_ratio`.
        """
        from cvtlab.plotting.fixed_ratio import plot_fixed_ratio

        return plot_fixed_ratio(self, path, **kwargs)


def equilibrium_damping(ratio: float, engine_torque: float, driver_speed: float,
                        driven_load=None) -> float:
    """Viscous coefficient c on the driven shaft that holds the driver at ``driver_speed``.

    Torque balance at equilibrium: T = (c omega_s + T_load(omega_s)) / R with
    omega_s = omega_p / R, so c = (R T - T_load) / omega_s (N·m·s/rad). Without a load:
    c = R^2 T / omega_p; thesis low model: R = 4, T = 100 lbf·ft = 135.58 N·m, 153 rpm ->
    about 135.4 N·m·s/rad.

    Raises
    ------
    SetupError
        The load alone already needs more than the engine's torque at that speed.
    """
    _positive("ratio", ratio)
    _positive("engine_torque", engine_torque)
    _positive("driver_speed", driver_speed)
    driven_speed = driver_speed / ratio
    load = 0.0 if driven_load is None else float(driven_load(driven_speed))
    margin = ratio * engine_torque - load
    if not margin > 0.0:
        raise SetupError(
            f"at {driver_speed / RPM:.6g} rpm the driven load alone takes "
            f"{load / ratio:.4g} N·m at the driver, more than the {engine_torque:.4g} N·m "
            "given: no damping can settle there (a higher torque or speed, or no vehicle)",
            key="equilibrium_speed", value=f"{driver_speed / RPM:.6g} rpm")
    return margin / driven_speed


def _finite_or_none(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


def find_equilibrium(model: FixedRatioModel, start_speed: float = 0.0) -> float | None:
    """Driver speed (rad/s) of the stable equilibrium a run from ``start_speed`` settles at.

    With one degree of freedom the speed moves monotonically in the direction
    of the net torque, so it stops at the first root of the torque balance
    T_e(omega) = (c omega / R + T_load(omega / R)) / R in that direction.
    The root is bracketed on a geometric grid and refined with Brent's method.
    None if there is no resistance to balance the engine (or the engine
    cannot hold the speed above zero).
    """
    f = model.net_driver_torque
    f0 = f(start_speed)
    if f0 == 0.0:
        return start_speed
    direction = 1.0 if f0 > 0 else -1.0
    lo, f_lo, step = start_speed, f0, 1.0e-3 * max(1.0, abs(start_speed))
    while True:
        hi = start_speed + direction * step
        if direction < 0 and hi <= 0.0:
            hi = 0.0
        elif hi > _SEARCH_LIMIT_RAD_S:
            return None
        f_hi = f(hi)
        if not math.isfinite(f_hi):
            return None
        if f_hi == 0.0:
            return hi
        if (f_hi > 0) != (f_lo > 0):
            a, b = sorted((lo, hi))
            return float(brent(f, a, b, xtol=1e-13, rtol=4 * np.finfo(float).eps,
                                maxiter=200))
        if hi == 0.0:
            return None
        lo, f_lo, step = hi, f_hi, step * 1.25


def linear_time_constant(model: FixedRatioModel, speed: float) -> float | None:
    """Linearised J_eff / (d resistance reflected to the driver/d omega - dT_e/d omega)."""
    R = model.ratio
    h = 1.0e-6 * max(1.0, abs(speed))
    lo = speed - h if speed - h >= 0.0 else speed
    hi = speed + h

    def slope(func, x_lo, x_hi):
        return (func(x_hi) - func(x_lo)) / (x_hi - x_lo)

    # Viscous part exactly c / R^2; road load and torque curve by a central difference.
    d_resist = model.driven_damping / R ** 2
    if model.driven_load is not None:
        d_resist += slope(lambda w: float(model.driven_load(w / R)) / R, lo, hi)
    d_engine = slope(model.torque_at, lo, hi) if callable(model.engine_torque) else 0.0
    stiffness = d_resist - d_engine
    if not stiffness > 0.0:
        return None
    return model.effective_inertia / stiffness


#: Share of the way to equilibrium at which a spin-up counts as settled.
SETTLED_FRACTION = 0.99
#: Longest spin-up :func:`settled_duration` looks for, s.
SETTLE_HORIZON = 3600.0


def settled_duration(model: FixedRatioModel, initial_driver_speed: float = 0.0) -> float:
    """A run length that shows the whole spin-up: 1.5 x the time the model, integrated as
    it is (torque curve, road load), takes to cover :data:`SETTLED_FRACTION` of the way to
    its equilibrium; 10 s when it has none. A linearised time constant can be far off: a
    torque curve that falls with speed against a road load rising with it settles much
    more slowly than its slope at equilibrium says.

    Raises
    ------
    SolverError
        The model has not settled after :data:`SETTLE_HORIZON` seconds.
    """
    from scipy.integrate import solve_ivp

    omega_eq = find_equilibrium(model, initial_driver_speed)
    if omega_eq is None or omega_eq == initial_driver_speed:
        return 10.0
    target = initial_driver_speed + SETTLED_FRACTION * (omega_eq - initial_driver_speed)
    sign = 1.0 if omega_eq > initial_driver_speed else -1.0
    J_eff = model.effective_inertia

    def rhs(t, y):
        return [model.net_driver_torque(y[0]) / J_eff]

    def settled(t, y):
        return sign * (y[0] - target)

    settled.terminal, settled.direction = True, 1.0
    sol = solve_ivp(rhs, (0.0, SETTLE_HORIZON), [float(initial_driver_speed)], method="LSODA",
                    events=settled, rtol=1e-8, atol=1e-9)
    if not sol.t_events[0].size:
        raise SolverError(f"{model.name}: the spin-up has not settled after "
                          f"{SETTLE_HORIZON:g} s (at {sol.y[0, -1] / RPM:.6g} rpm of "
                          f"{omega_eq / RPM:.6g}); give a duration")
    return 1.5 * float(sol.t_events[0][0])


def simulate_fixed_ratio(model: FixedRatioModel, duration: float, *,
                         initial_driver_speed: float = 0.0, samples: int = 401,
                         rtol: float = 1e-9, atol: float = 1e-9,
                         method: str = "LSODA") -> FixedRatioResult:
    """Spin the fixed-ratio model up from ``initial_driver_speed`` for ``duration`` seconds.

    Physics: non-slipping belt, so omega_s = omega_p / R and the belt passes
    power without loss (T_driven = R T_belt). One degree of freedom:

        (J_p + m r_p^2 + J_s / R^2) d omega_p/dt = T_e(omega_p) - (c omega_s + T_load(omega_s)) / R

    The work of the engine, of the damper and of the load are integrated as
    extra ODE states so that the energy balance is checked independently of
    the output grid.

    Returns
    -------
    FixedRatioResult
        Columns on a uniform grid of ``samples`` points; see the summary keys
        ``equilibrium_driver_speed_rpm``, ``time_constant_s`` (the run's own time to cover
        1 - 1/e of the way to equilibrium; ``linearised_time_constant_s`` is J_eff over the
        torque slope at equilibrium, exact only for a linear model),
        ``energy_balance_residual``.

    Raises
    ------
    SetupError
        Bad duration, samples or initial speed.
    SolverError
        The integrator failed (says at what time and why) or speeds became non-finite.
    """
    from scipy.integrate import solve_ivp

    _positive("duration", duration)
    _positive("initial_driver_speed", initial_driver_speed, allow_zero=True)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise SetupError("expected an integer >= 2", key="samples", value=samples)
    R = model.ratio
    J_eff = model.effective_inertia

    def rhs(t, y):
        omega_p = y[0]
        omega_s = omega_p / R
        torque = model.torque_at(omega_p)
        viscous, load = model.driven_resistance(omega_s)
        if not (math.isfinite(torque) and math.isfinite(load)):
            raise SolverError(f"{model.name}: non-finite torque at t = {t:.6g} s, driver "
                              f"speed {omega_p:.6g} rad/s (engine {torque!r} N·m, "
                              f"load {load!r} N·m)")
        accel = (torque - (viscous + load) / R) / J_eff
        # States: omega_p, engine work, damper work, load work.
        return [accel, torque * omega_p, viscous * omega_s, load * omega_s]

    y0 = [float(initial_driver_speed), 0.0, 0.0, 0.0]
    sol = solve_ivp(rhs, (0.0, float(duration)), y0, method=method, dense_output=True,
                    rtol=rtol, atol=atol)
    if sol.status != 0:
        raise SolverError(f"{model.name}: solve_ivp ({method}) failed at t = {sol.t[-1]:.6g} s "
                          f"of {duration:g} s: {sol.message}")
    time = np.linspace(0.0, float(duration), samples)
    states = sol.sol(time)
    bad = ~np.all(np.isfinite(states), axis=0)
    if bad.any():
        raise SolverError(f"{model.name}: non-finite speed or work at t = "
                          f"{time[np.argmax(bad)]:.6g} s")
    omega_p = states[0]
    omega_s = omega_p / R
    driver_torque = np.array([model.torque_at(w) for w in omega_p])
    accel = np.array([rhs(t, y)[0] for t, y in zip(time, states.T, strict=True)])
    # Torque the belt takes off the driver = engine torque minus what accelerates J_p + m r_p^2.
    belt_torque = driver_torque - model.driver_side_inertia * accel
    driven_torque = R * belt_torque
    columns = {
        "time_s": time,
        "driver_speed_rpm": omega_p / RPM,
        "driven_speed_rpm": omega_s / RPM,
        "driver_torque_nm": driver_torque,
        "belt_torque_driver_nm": belt_torque,
        "driven_torque_nm": driven_torque,
        "driver_power_w": driver_torque * omega_p,
        "driven_power_w": driven_torque * omega_s,
    }
    summary = _summary(model, sol, time, omega_p, driver_torque, driven_torque,
                       float(initial_driver_speed), states[1:, -1])
    meta = {
        "solver": "fixed_ratio", "model": model.name, "ratio": float(R), "method": method,
        "rtol": rtol, "atol": atol, "samples": samples, "duration_s": float(duration),
        "engine_torque": ("callable " + getattr(model.engine_torque, "__name__", "torque"))
        if callable(model.engine_torque) else f"constant {float(model.engine_torque):g} N·m",
        "function_evaluations": int(sol.nfev),
        "physics": "one-DOF rigid body, non-slipping lossless belt at fixed ratio",
    }
    return FixedRatioResult(columns=columns, summary=summary, meta=meta)


def _summary(model, sol, time, omega_p, driver_torque, driven_torque, omega_0, work):
    R = float(model.ratio)
    J_eff = model.effective_inertia
    omega_eq = find_equilibrium(model, omega_0)
    tau = linear_time_constant(model, omega_eq) if omega_eq is not None else None

    t63 = None
    if omega_eq is not None and omega_eq != omega_0:
        # First time the driver covers 1 - 1/e of the step from omega_0 to equilibrium
        # (from rest: 63.2 % of the equilibrium speed); refined on the dense output.
        target = omega_0 + ONE_TIME_CONSTANT * (omega_eq - omega_0)
        sign = 1.0 if omega_eq > omega_0 else -1.0
        reached = np.nonzero(sign * (omega_p - target) >= 0.0)[0]
        if reached.size:
            i = int(reached[0])
            if i == 0:
                t63 = 0.0
            else:
                t63 = float(brent(lambda t: sol.sol(t)[0] - target, time[i - 1], time[i],
                                   xtol=1e-14, rtol=4 * np.finfo(float).eps))

    engine_work, damping_work, load_work = (float(w) for w in work)
    ke_final = 0.5 * J_eff * omega_p[-1] ** 2
    ke_initial = 0.5 * J_eff * omega_0 ** 2
    residual = (float((engine_work - (ke_final - ke_initial) - damping_work - load_work)
                      / engine_work) if engine_work != 0.0 else None)
    multiplication = (float(driven_torque[-1] / driver_torque[-1])
                      if driver_torque[-1] != 0.0 else None)
    return {
        "ratio": R,
        "effective_inertia_kg_m2": J_eff,
        "equilibrium_driver_speed_rpm": None if omega_eq is None else omega_eq / RPM,
        "equilibrium_driven_speed_rpm": (None if omega_eq is None
                                         else omega_eq / R / RPM),
        "final_driver_speed_rpm": float(omega_p[-1] / RPM),
        "final_driven_speed_rpm": float(omega_p[-1] / R / RPM),
        "time_constant_s": t63,
        "time_to_63pct_s": t63,
        "linearised_time_constant_s": _finite_or_none(tau),
        "torque_multiplication": _finite_or_none(multiplication),
        "driver_work_j": engine_work,
        "kinetic_energy_j": float(ke_final),
        "initial_kinetic_energy_j": float(ke_initial),
        "damping_work_j": damping_work,
        "load_work_j": load_work,
        "energy_balance_residual": _finite_or_none(residual),
    }


def resolve_ratio(built, ratio) -> tuple[str, float]:
    """``"low"`` / ``"mid"`` (1:1) / ``"high"``, a number or ``"2.5:1"`` -> (label, ratio)."""
    if isinstance(ratio, str):
        text = ratio.strip().lower()
        named = {"low": built.low_ratio, "mid": 1.0, "high": built.high_ratio}
        if text in named:
            return text, float(named[text])
        try:
            ratio = float(text[:-2]) if text.endswith(":1") else float(text)
        except ValueError:
            raise SetupError("expected low, mid, high or a number such as 2.5", key="ratio",
                             value=ratio) from None
    if isinstance(ratio, bool) or not (isinstance(ratio, int | float) and math.isfinite(ratio)
                                       and ratio > 0):
        raise SetupError("expected a ratio > 0", key="ratio", value=ratio)
    return f"{ratio:g}:1", float(ratio)


def _primary_radius(built, ratio: float) -> float:
    """Primary pitch radius where the belt gives ``ratio`` (an explicit ratio beyond the
    hardware's range: the nearest stop, for the belt's kinetic energy)."""
    cvt = built.cvt
    order = np.argsort(cvt.ratio)
    return float(np.interp(ratio, cvt.ratio[order], cvt.primary_radius[order]))


def run_fixed_ratio(built, ratio="low", *, torque: float | None = None,
                    duration: float | None = None, driven_damping: float = 0.0,
                    equilibrium_speed: float | None = None, include_vehicle: bool = True,
                    samples: int = 401) -> FixedRatioResult:
    """The thesis's fixed-ratio model (section 3.2) of a :class:`~cvtlab.model.Model`.

    Parameters
    ----------
    built : Model
    ratio : {"low", "mid", "high"}, float or str
        ``low``/``high`` are the model's ratio stops, ``mid`` is 1:1.
    torque : float, optional
        Constant engine torque, N m; default: the engine's full-throttle curve.
    duration : float, optional
        Seconds; default :func:`settled_duration`.
    driven_damping : float
        Viscous resistance on the driven shaft, N m s/rad.
    equilibrium_speed : float, optional
        Driver speed (rad/s) the run should settle at: sets ``driven_damping`` so that the
        constant ``torque`` balances there, the road load included (the thesis's 153 rpm).
    include_vehicle : bool
        Reflect the vehicle's inertia and road load to the driven shaft; False gives the
        thesis's bare two-pulley Adams model.
    """
    label, value = resolve_ratio(built, ratio)
    factor = built.wheel_radius / (built.reduction * built.efficiency)

    def road_load_torque(driven_speed):
        speed = driven_speed / built.reduction * built.wheel_radius
        return float(built.road_load(speed)) * factor

    load = road_load_torque if include_vehicle else None
    if equilibrium_speed is not None:
        if torque is None:
            raise SetupError("an equilibrium speed needs a constant torque", key="torque",
                             value=None)
        driven_damping = equilibrium_damping(value, torque, equilibrium_speed, load)
    driven_inertia = built.driven_inertia() if include_vehicle else built.secondary_inertia
    model = FixedRatioModel(
        ratio=value, driver_inertia=built.driver_inertia, driven_inertia=driven_inertia,
        engine_torque=torque if torque is not None else built.engine.torque,
        belt_mass=built.belt_mass, primary_radius=_primary_radius(built, value),
        driven_damping=driven_damping, driven_load=load, name=label)
    if duration is None:
        duration = settled_duration(model)
    result = simulate_fixed_ratio(model, duration, samples=samples)
    result.meta.update(setup=built.name, include_vehicle=include_vehicle,
                       driven_damping_n_m_s_per_rad=driven_damping)
    return result
