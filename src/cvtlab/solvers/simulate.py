"""Time-domain simulation of a CVT-driven vehicle (fidelity rung 4 of docs/physics.md).

:func:`simulate` integrates the hybrid model of :mod:`cvtlab.solvers.simulate_model`
(engine/primary speed, secondary speed, sheave travel; belt stick/slip; sheave stops; a
vehicle held at rest) segment by segment with :func:`scipy.integrate.solve_ivp`: every mode
change is a terminal event located by the integrator's event functions (never stepped over),
after which the mode is decided again from the state and integration restarts. Scenarios
(launch, drag, hill, load step, throttle table, cruise) are in
:mod:`cvtlab.solvers.scenarios`.

Belt modes: ``slip`` (kinetic friction at the primary), ``lock`` (no slip) and ``limit``
(no slip with the belt at its capacity while a massless sheave's own law would need more
torque: the ratio then moves as fast as the capacity allows; this keeps the stick test
consistent when the sheave speed depends on the belt torque, and is rare with the force model).

Energy is booked in integrated states: engine work = kinetic energy + road-load work + belt
slip loss + driveline loss + shift work (the flyweights' work on the sheave); the summary's
``energy_balance_residual`` is the relative misfit (< 0.5 % is required, ~1e-7 is typical).

The result is a :class:`SimulationResult` on a uniform output grid (default 10 ms) taken from
the dense solution.
"""

from __future__ import annotations

import bisect
import math
import time as _time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from cvtlab.conditions import condition, optional_condition
from cvtlab.constants import RPM
from cvtlab.errors import CvtError, SetupError, SolverError
from cvtlab.results import Result
from cvtlab.solvers.simulate_model import SHEAVE_DAMPING, SimulationModel
from cvtlab.solvers.simulate_state import (
    CONTROL,
    DISTANCE,
    E_DRIVELINE,
    E_ENGINE,
    E_ROAD,
    E_SHIFT,
    E_SLIP,
    FREE,
    HIGH,
    LOCK,
    LOW,
    N_STATES,
    SLIP,
    TRAVEL,
    W_E,
    W_S,
)

#: Vehicle speeds (m/s) of the ``time_to_X_mps_s`` summary keys (always present; None where
#: not reached) and further ones reported where reached.
SPEED_MARKS = (5.0, 10.0, 15.0)
EXTRA_SPEED_MARKS = (20.0, 25.0, 30.0)
#: Times (s) of the ``distance_at_T_s_m`` summary keys.
TIME_MARKS = (1.0, 2.0, 5.0, 10.0)
MAX_SEGMENTS = 20000
#: Largest number of points on the output grid; longer runs get a coarser grid.
MAX_OUTPUT_POINTS = 100_001
#: Absolute tolerances at ``rtol = 1e-6`` per state (scaled with rtol): rad/s, rad/s, m, m/s,
#: m, J x 5, controller integral (m).
BASE_ATOL = (1e-4, 1e-4, 1e-9, 1e-6, 1e-5, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-5)


class SimulationResult(Result):
    """Time series of a simulation on a uniform grid, with summary metrics.

    ``columns``: time_s, engine_speed_rpm, secondary_speed_rpm, wheel_speed_rpm,
    vehicle_speed_mps, vehicle_speed_kmh, distance_m, cvt_ratio, sheave_travel_mm,
    sheave_speed_mm_s, slip_speed_mps (belt slip at the primary pitch line), belt_locked (0/1),
    vehicle_held (0/1), throttle, engine_torque_nm, belt_torque_nm (primary),
    primary_capacity_nm, primary_clamp_n (available, >= 0), primary_required_clamp_n,
    secondary_clamp_n, road_load_n, engine_power_kw, ground_power_kw (belt power at the
    secondary x driveline efficiency), slip_loss_kw, engine_work_j, kinetic_energy_j,
    road_work_j, slip_loss_j, driveline_loss_j, shift_work_j, belt_pull_n (T1 - T2 =
    belt torque / r_p), belt_tight_tension_n, belt_slack_tension_n (their level and split
    from creep theory at the secondary clamp, :meth:`CvtModel.belt_state`).

    ``summary``: see :func:`simulate`. ``meta``: options, solver statistics and the list of
    mode ``transitions`` (time, event, mode).
    """

    def plot(self, path=None, **kwargs):
        """2x2 figure: rpm vs time (thesis Figures 31-33 style), speed and distance, ratio,
        and the engine-rpm-vs-speed path over the quasi-static shift curve.

        Forwards to :func:`cvtlab.plotting.simulate.plot_simulation`.
        """
        from cvtlab.plotting.simulate import plot_simulation

        return plot_simulation(self, path, **kwargs)

    @property
    def setup(self):
        """The :class:`~cvtlab.setup.Setup` simulated (not serialised), or None."""
        return getattr(self, "_setup", None)

    def states_at(self, times):
        """Raw states (``N_STATES x len(times)``) from the dense solution (None if the
        segments were not kept)."""
        segments = getattr(self, "_segments", None)
        if segments is None:
            return None
        return _dense_states(segments, np.atleast_1d(np.asarray(times, float)))


class _Segment:
    __slots__ = ("t0", "t1", "sol", "mode")

    def __init__(self, t0, t1, sol, mode):
        self.t0, self.t1, self.sol, self.mode = t0, t1, sol, mode


def _dense_states(segments, times):
    starts = [seg.t0 for seg in segments]
    index = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(segments) - 1)
    states = np.empty((N_STATES, times.size))
    for k in np.unique(index):
        sel = index == k
        states[:, sel] = segments[k].sol(times[sel])
    return states, index


def _default_method(model):
    """RK45 for the (non-stiff) overdamped, lag and fixed sheaves; Radau for a moving-sheave
    mass (fast mode c / m); LSODA for the stiff quasi-static sheave."""
    if model.sheave_mass > 0:
        return "Radau"
    return "LSODA" if model.shift_model == "quasi_static" else "RK45"


def _integrate(model, y0, duration, *, stop_distance, rtol, atol, method):
    """Segment loop: integrate a mode until a terminal event or an input breakpoint."""
    t = 0.0
    mode, y = model.decide(0.0, y0, None, None)
    transitions = [(0.0, "start", mode)]
    segments = []
    breakpoints = [b for b in model.breakpoints if b < duration] + [float(duration)]
    stalls = 0
    nfev = 0
    while True:
        t_end = next(b for b in breakpoints if b > t * (1 + 1e-14) + 1e-14)
        current = mode
        cache = [None, None, None]

        def evaluate(tt, yy, current=current, cache=cache):
            values = yy.tolist()
            if tt == cache[0] and values == cache[1]:
                return cache[2]
            try:
                out = model.evaluate(tt, values, current)
            except CvtError:
                raise
            except (ArithmeticError, ValueError) as exc:
                raise SolverError(f"the right-hand side failed at t = {tt:.6g} s in mode "
                                  f"{current}: {exc}") from exc
            cache[0], cache[1], cache[2] = tt, values, out
            return out

        def fun(tt, yy, evaluate=evaluate):
            return evaluate(tt, yy)[0]

        kinds, functions = [], []
        for kind, g, direction in model.events(current, stop_distance):
            kinds.append(kind)
            functions.append(_event(g, direction, t, evaluate))
        sol = solve_ivp(fun, (t, t_end), np.asarray(y, float), method=method,
                        events=functions or None, dense_output=True, rtol=rtol, atol=atol)
        nfev += sol.nfev
        if sol.status == -1:
            raise SolverError(f"solve_ivp ({method}) failed at t = {sol.t[-1]:.6g} s "
                              f"(segment from {t:.6g} s, mode {current}): {sol.message}")
        t_new = float(sol.t[-1])
        segments.append(_Segment(t, t_new, sol.sol, current))
        y_new = sol.y[:, -1].tolist()
        model.check_finite(t_new, y_new, current)
        event = None
        if sol.status == 1:
            fired = [(float(te[0]), i) for i, te in enumerate(sol.t_events) if te.size]
            event = kinds[min(fired)[1]]
        stalls = stalls + 1 if t_new - t <= 1e-12 * max(1.0, t) else 0
        if stalls > 50:
            raise SolverError(f"the hybrid model chatters at t = {t_new:.9g} s: 50 mode "
                              f"changes without progress (last event {event!r}, mode "
                              f"{current})")
        if len(segments) > MAX_SEGMENTS:
            raise SolverError(f"more than {MAX_SEGMENTS} mode segments by t = {t_new:.6g} s")
        t = t_new
        if event == "distance" or (event is None and t_end >= duration):
            return segments, transitions, nfev, event
        mode, y = model.decide(t, y_new, current, event)
        if event is not None or mode != current:
            transitions.append((t, event or "input", mode))


def _event(g, direction, t0, evaluate):
    """A solve_ivp event from ``g(aux, y)``; at the segment start it reports a value on the
    safe side (an event function that is 0 there would otherwise fire at once)."""
    safe = 1.0 if direction < 0 else -1.0

    def event(tt, yy):
        if tt == t0:
            return safe
        return g(evaluate(tt, yy)[1], yy)

    event.terminal = True
    event.direction = direction
    return event


def simulate(setup, *, duration: float = 30.0, throttle=1.0, cruise_speed: float | None = None,
             cruise_gains=(0.25, 0.05), grade: float | None = None, extra_force: float = 0.0,
             load_steps=(), extra_mass: float = 0.0, extra_inertia: float = 0.0,
             snow_condition: str | None = None, stop_distance: float | None = None,
             shift_model: str = "force", sheave_damping: float | None = None,
             shift_time_constant: float = 0.1, sheave_mass: float | None = None,
             fixed_travel: float | None = None, belt_slip: bool = True, engine_torque=None,
             initial_engine_speed: float | None = None, idle_control: bool = True,
             rtol: float = 1e-6, atol=None, method: str | None = None,
             output_step: float = 0.01, pieces: str = "fast",
             name: str = "simulation") -> SimulationResult:
    """Integrate a CVT-driven vehicle from rest (engine at idle, sheave on its low stop).

    Parameters
    ----------
    setup : Setup
    duration : float
        End time, s (a ``stop_distance`` may end the run earlier).
    throttle : float, sequence of (time s, throttle) or callable
        Constant throttle (default 1, opened at t = 0), a piecewise-linear table, or
        ``f(t)``. Ignored with ``cruise_speed``.
    cruise_speed : float, optional
        Hold this vehicle speed (m/s) with a PI throttle controller ``cruise_gains`` =
        (kp per m/s, ki per m).
    grade : float, optional
        Road grade, rad (default the setup's).
    extra_force : float
        Constant extra resistance, N.
    load_steps : sequence of (time s, extra grade rad, extra force N)
        Resistance steps added from the given times on (cumulative).
    extra_mass : float
        Payload, kg (inertia and road load).
    extra_inertia : float
        Inertia at the wheel axle, kg m^2 (an inertia dyno; slows the run without load).
    snow_condition : str, optional
    stop_distance : float, optional
        End the run when the vehicle has covered this distance, m (drag race).
    shift_model : {"force", "quasi_static", "lag", "fixed"}
        See :mod:`cvtlab.solvers.simulate_model`.
    sheave_damping : float, optional
        c of the force-driven sheave, N s/m; default ``primary.sheave_damping`` of the setup,
        else :data:`~cvtlab.solvers.simulate_model.SHEAVE_DAMPING`.
    shift_time_constant : float
        Time constant of the ``lag`` model, s.
    sheave_mass : float, optional
        Moving-sheave mass, kg (force and quasi-static models; 0 = overdamped, massless);
        default ``primary.moving_sheave_mass`` of the setup.
    fixed_travel : float, optional
        Sheave travel of the ``fixed`` model, m (default the low stop).
    belt_slip : bool
        False: ideal non-slipping belt (the thesis's Adams models).
    engine_torque : float or callable, optional
        Constant torque (N m) or ``f(omega)`` replacing the engine curve x throttle.
    initial_engine_speed : float, optional
        rad/s; default the idle speed.
    idle_control : bool
        Idle governor holding the idle speed at closed throttle.
    rtol : float
        Relative tolerance of solve_ivp.
    atol : float or sequence, optional
        Absolute tolerances; default :data:`BASE_ATOL` x rtol / 1e-6.
    method : str, optional
        solve_ivp method; default RK45 (Radau with a moving-sheave mass, LSODA for the stiff
        quasi-static sheave).
    output_step : float
        Spacing of the output grid, s (coarser for runs longer than
        :data:`MAX_OUTPUT_POINTS` steps, so memory stays bounded).
    pieces : {"fast", "model"}
        Scalar fast path or the CvtModel's own methods (reference, ~20x slower).
    name : str
        Label stored in ``meta``.

    Returns
    -------
    SimulationResult
        ``summary`` keys: ``time_to_X_mps_s`` (X = 5, 10, 15; 20, 25, 30 where reached),
        ``distance_at_T_s_m`` (T = 1, 2, 5, 10), ``elapsed_time_s`` and ``trap_speed_mps``
        (with ``stop_distance``: time and speed at the line), ``held_shift_speed_rpm``,
        ``held_shift_band``, ``launch_speed_rpm`` (as :func:`cvtlab.metrics.run_metrics`
        defines them, the same as for a logged run),
        ``engagement_speed_rpm`` (engine speed when the vehicle starts to move),
        ``vehicle_start_time_s``, ``lock_up_time_s``, ``shift_out_time_s``,
        ``shift_end_time_s``, ``max_slip_speed_mps`` (while the belt is clamped),
        ``slip_energy_j``, energy totals, ``energy_balance_residual``, top and final speeds,
        ``wall_time_s``.

    Raises
    ------
    SetupError
        Bad options.
    SolverError
        The integration failed (with the time and the reason) or the hybrid model chatters.

    Examples
    --------
    >>> import cvtlab
    >>> from cvtlab.solvers.simulate import simulate
    >>> run = simulate(cvtlab.example("baja-gx9-ch440"), duration=3.0)
    >>> run.summary["energy_balance_residual"] < 5e-3
    True
    """
    wall = _time.perf_counter()
    duration = condition("duration", duration)
    output_step = condition("output_step", output_step)
    if not (isinstance(rtol, int | float) and math.isfinite(rtol) and 0 < rtol < 0.1):
        raise SetupError("expected a relative tolerance in (0, 0.1)", key="rtol", value=rtol)
    stop_distance = optional_condition("distance", stop_distance)
    grade = optional_condition("grade", grade)
    extra_mass = condition("extra_mass", extra_mass)
    extra_force = condition("extra_force", extra_force)
    extra_inertia = condition("extra_inertia", extra_inertia)
    cruise_speed = optional_condition("speed", cruise_speed)
    if duration / output_step > MAX_OUTPUT_POINTS:
        # long runs: a coarser grid keeps the output (and memory) bounded
        output_step = duration / MAX_OUTPUT_POINTS
    if sheave_mass is None:
        sheave_mass = setup.primary.moving_sheave_mass if shift_model in (
            "force", "quasi_static") else 0.0
    steps = sorted((condition("step_time", t), float(g), float(f)) for t, g, f in load_steps)
    if any(t <= 0 for t, _, _ in steps):
        raise SetupError("load steps need times > 0 (s)", key="load_steps", value=load_steps)
    base_grade = setup.vehicle.grade if grade is None else float(grade)
    loads, schedule = [(base_grade, float(extra_force))], [0.0]
    for t, g, f in steps:
        loads.append((loads[-1][0] + g, loads[-1][1] + f))
        schedule.append(t)
    cruise = None if cruise_speed is None else (cruise_speed, *cruise_gains)
    if sheave_damping is None:
        sheave_damping = setup.primary.sheave_damping or SHEAVE_DAMPING
    model = SimulationModel(
        setup, loads=loads, schedule=schedule, throttle=throttle, cruise=cruise,
        shift_model=shift_model, sheave_damping=sheave_damping,
        shift_time_constant=shift_time_constant, sheave_mass=sheave_mass,
        fixed_travel=fixed_travel, belt_slip=belt_slip, engine_torque=engine_torque,
        extra_mass=extra_mass, extra_inertia=extra_inertia, snow_condition=snow_condition,
        idle_control=idle_control, pieces=pieces)
    if atol is None:
        atol = [a * rtol / 1e-6 for a in BASE_ATOL]
    method = method or _default_method(model)
    y0 = model.initial_state(initial_engine_speed)
    build = _time.perf_counter()
    segments, transitions, nfev, last_event = _integrate(
        model, y0, duration, stop_distance=stop_distance, rtol=rtol, atol=atol, method=method)
    integrated = _time.perf_counter()
    result = _assemble(model, segments, transitions, output_step, stop_distance, last_event)
    result.meta.update(
        name=name, setup=setup.name, solver="simulate", shift_model=shift_model,
        sheave_damping_n_s_per_m=model.damping, shift_time_constant_s=shift_time_constant,
        sheave_mass_kg=sheave_mass, belt_slip=belt_slip, method=method, rtol=rtol,
        pieces=pieces, duration_s=float(duration), stop_distance_m=stop_distance,
        grade_rad=base_grade, extra_mass_kg=extra_mass, extra_inertia_kg_m2=extra_inertia,
        extra_force_n=extra_force, load_steps=[list(s) for s in steps],
        cruise_speed_mps=cruise_speed, throttle=throttle if isinstance(throttle, int | float)
        else ("callable" if callable(throttle) else [list(p) for p in throttle]),
        engine_torque=None if engine_torque is None else (
            "callable" if callable(engine_torque) else float(engine_torque)),
        wheel_radius_m=model.wheel_radius, reduction=model.reduction,
        ratio_low=float(model.model.ratio_at(model.low)),
        ratio_high=float(model.model.ratio_at(model.high)),
        rhs_evaluations=int(nfev), segments=len(segments),
        build_time_s=build - wall, integration_time_s=integrated - build,
        output_time_s=_time.perf_counter() - integrated)
    result._setup = setup
    result._segments = segments
    result.summary["wall_time_s"] = _time.perf_counter() - wall
    return result


def _mode_label(mode):
    held = " held" if mode.held else ""
    sign = "" if mode.belt == LOCK else ("+" if mode.sign > 0 else "-")
    return f"belt {mode.belt}{sign}{held}, sheave {mode.sheave}"


def _assemble(model, segments, transitions, output_step, stop_distance, last_event):
    t_final = segments[-1].t1
    grid = np.arange(0.0, t_final + 1e-12, output_step)
    if t_final - grid[-1] > 1e-9 * max(1.0, t_final):
        grid = np.append(grid, t_final)
    states, index = _dense_states(segments, grid)
    names = ("we ws R v s sd r_p slip cap tau_b T_e throttle F_av F_req F_s F_road T_L "
             "locked held").split()
    cols = {n: np.empty(grid.size) for n in names}
    ke = np.empty(grid.size)
    evaluate = model.evaluate
    for i, (t, y, k) in enumerate(zip(grid.tolist(), states.T.tolist(), index.tolist(),
                                      strict=True)):
        mode = segments[k].mode
        aux = evaluate(t, y, mode)[1]
        cols["we"][i], cols["ws"][i], cols["R"][i], cols["v"][i] = aux.we, aux.ws, aux.R, aux.v
        cols["s"][i], cols["sd"][i], cols["r_p"][i], cols["slip"][i] = (aux.s, aux.sd, aux.r_p,
                                                                        aux.slip)
        cols["cap"][i], cols["tau_b"][i], cols["T_e"][i] = aux.cap, aux.tau_b, aux.T_e
        cols["throttle"][i], cols["F_av"][i], cols["F_req"][i] = (aux.throttle, aux.F_av,
                                                                  aux.F_req)
        cols["F_s"][i], cols["F_road"][i], cols["T_L"][i] = aux.F_s, aux.F_road, aux.T_L
        cols["locked"][i] = mode.belt != SLIP
        cols["held"][i] = mode.held
        ke[i] = model.kinetic_energy(aux.we, aux.ws, aux.s)
    we, ws, R, v = cols["we"], cols["ws"], cols["R"], cols["v"]
    slip_speed = cols["r_p"] * cols["slip"]
    slip_power = cols["tau_b"] * cols["slip"] * (1.0 - cols["locked"])
    eta = model.setup.driveline.efficiency
    columns = {
        "time_s": grid,
        "engine_speed_rpm": we / RPM,
        "secondary_speed_rpm": ws / RPM,
        "wheel_speed_rpm": ws / model.reduction / RPM,
        "vehicle_speed_mps": v,
        "vehicle_speed_kmh": v * 3.6,
        "distance_m": states[DISTANCE],
        "cvt_ratio": R,
        "sheave_travel_mm": cols["s"] * 1e3,
        "sheave_speed_mm_s": cols["sd"] * 1e3,
        "slip_speed_mps": slip_speed,
        "belt_locked": cols["locked"].astype(int),
        "vehicle_held": cols["held"].astype(int),
        "throttle": cols["throttle"],
        "engine_torque_nm": cols["T_e"],
        "belt_torque_nm": cols["tau_b"],
        "primary_capacity_nm": cols["cap"],
        "primary_clamp_n": np.maximum(cols["F_av"], 0.0),
        "primary_required_clamp_n": cols["F_req"],
        "secondary_clamp_n": cols["F_s"],
        "road_load_n": cols["F_road"],
        "engine_power_kw": cols["T_e"] * we / 1e3,
        "ground_power_kw": R * cols["tau_b"] * ws * eta / 1e3,
        "slip_loss_kw": slip_power / 1e3,
        "engine_work_j": states[E_ENGINE],
        "kinetic_energy_j": ke,
        "road_work_j": states[E_ROAD],
        "slip_loss_j": states[E_SLIP],
        "driveline_loss_j": states[E_DRIVELINE],
        "shift_work_j": states[E_SHIFT],
    }
    # belt tensions: the pull T1 - T2 = tau_b / r_p exactly; their level and split from
    # creep theory at the secondary clamp (physics.cvt.CvtModel.belt_state)
    cvt = model.model
    pull = cols["tau_b"] / cols["r_p"]
    tensions = cvt.belt_state(np.abs(cols["tau_b"]), we, cols["s"])
    columns.update(belt_pull_n=pull, belt_tight_tension_n=tensions.tight_tension,
                   belt_slack_tension_n=tensions.slack_tension)
    result = SimulationResult(columns)
    result.summary.update(_summary(model, segments, transitions, result, stop_distance,
                                   last_event))
    result.meta["transitions"] = [
        {"time_s": t, "event": e, "mode": _mode_label(m)} for t, e, m in transitions]
    return result


def _first_crossing(segments, times, values, level, component, scale=1.0):
    """First time the dense ``component`` (x ``scale``) reaches ``level``, or None."""
    above = np.flatnonzero(values >= level)
    if above.size == 0:
        return None
    i = int(above[0])
    if i == 0:
        return float(times[0])
    lo, hi = float(times[i - 1]), float(times[i])
    starts = [seg.t0 for seg in segments]

    def f(t):
        k = max(bisect.bisect_right(starts, t) - 1, 0)
        return float(segments[k].sol(t)[component]) * scale - level

    if f(lo) >= 0.0:
        return lo
    if f(hi) < 0.0:
        return hi
    return float(brentq(f, lo, hi, xtol=1e-9))


def _summary(model, segments, transitions, result, stop_distance, last_event):
    time = result["time_s"]
    v = result["vehicle_speed_mps"]
    t_final = float(time[-1])
    summary = {}
    scale = model.rw_over_G
    for mark in SPEED_MARKS + EXTRA_SPEED_MARKS:
        reached = _first_crossing(segments, time, v, mark, W_S, scale)
        if mark in SPEED_MARKS or reached is not None:
            summary[f"time_to_{mark:g}_mps_s"] = reached
    final_states = _dense_states(segments, np.array([t_final]))[0][:, 0]
    for mark in TIME_MARKS:
        summary[f"distance_at_{mark:g}_s_m"] = (
            float(_dense_states(segments, np.array([mark]))[0][DISTANCE, 0])
            if mark <= t_final + 1e-12 else None)
    finished = stop_distance is not None and last_event == "distance"
    summary["elapsed_time_s"] = t_final if finished else None
    summary["trap_speed_mps"] = float(v[-1]) if finished else None
    # held shift: the one definition of cvtlab.metrics (median engine speed while the ratio
    # is inside the band 10 % within its range), so a run and a log compare like for like
    from cvtlab.metrics import run_metrics

    s = result["sheave_travel_mm"] / 1e3
    margin = 1e-4 * (model.high - model.low)
    rpm = result["engine_speed_rpm"]
    setup = model.setup
    metrics = run_metrics(result, reduction=model.reduction, ratio_range=(
        setup.ratio_range.low_ratio, setup.ratio_range.high_ratio),
        governed_speed_rpm=setup.engine.top_speed / RPM)

    def finite(key):
        value = metrics[key]
        return value if np.isfinite(value) else None

    summary["held_shift_speed_rpm"] = finite("held_shift_speed_rpm")
    summary["held_shift_spread_rpm"] = finite("held_shift_spread_rpm")
    summary["held_shift_band"] = metrics["held_shift_band"]
    summary["held_shift_on_governor_s"] = metrics["held_shift_on_governor_s"]
    summary["launch_speed_rpm"] = finite("launch_speed_rpm")
    # the vehicle starts with the first segment not held (t = 0 if the clutch drags at idle)
    start = next(((t, m) for t, _, m in transitions if not m.held), None)
    summary["vehicle_start_time_s"] = start[0] if start else None
    if start:
        k = max(bisect.bisect_right([seg.t0 for seg in segments], start[0]) - 1, 0)
        y = segments[k].sol(start[0]).tolist()
        summary["engagement_speed_rpm"] = model.evaluate(start[0], y, segments[k].mode)[
            1].we / RPM
    else:
        summary["engagement_speed_rpm"] = None
    summary["lock_up_time_s"] = next((t for t, _, m in transitions if m.belt != SLIP), None)
    if model.shift_model == "lag":
        off = np.flatnonzero(s > model.low + margin)
        top = np.flatnonzero(s > model.high - margin)
        summary["shift_out_time_s"] = float(time[off[0]]) if off.size else None
        summary["shift_end_time_s"] = float(time[top[0]]) if top.size else None
    else:
        summary["shift_out_time_s"] = next(
            (t for (t, _, m), (_, _, p) in zip(transitions[1:], transitions, strict=False)
             if p.sheave == LOW and m.sheave == FREE), None)
        summary["shift_end_time_s"] = next((t for t, _, m in transitions if m.sheave == HIGH),
                                           None)
    clamped = result["primary_capacity_nm"] > 0
    slip = np.abs(result["slip_speed_mps"]) * (result["belt_locked"] == 0)
    summary["max_slip_speed_mps"] = float(slip[clamped].max()) if clamped.any() else 0.0
    ke0 = model.kinetic_energy(*_initial_speeds(model, segments), segments[0].sol(0.0)[TRAVEL])
    we_f, ws_f = float(result["engine_speed_rpm"][-1] * RPM), float(
        result["secondary_speed_rpm"][-1] * RPM)
    ke = model.kinetic_energy(we_f, ws_f, float(s[-1]))
    engine = float(final_states[E_ENGINE])
    parts = {"slip_energy_j": float(final_states[E_SLIP]),
             "engine_work_j": engine, "kinetic_energy_j": ke - ke0,
             "road_work_j": float(final_states[E_ROAD]),
             "driveline_loss_j": float(final_states[E_DRIVELINE]),
             "shift_work_j": float(final_states[E_SHIFT])}
    summary.update(parts)
    misfit = engine - parts["kinetic_energy_j"] - parts["road_work_j"] - parts[
        "slip_energy_j"] - parts["driveline_loss_j"] - parts["shift_work_j"]
    summary["energy_balance_residual"] = abs(misfit) / engine if engine > 0 else None
    summary["max_vehicle_speed_mps"] = float(v.max())
    summary["final_vehicle_speed_mps"] = float(v[-1])
    summary["final_distance_m"] = float(result["distance_m"][-1])
    summary["final_engine_speed_rpm"] = float(rpm[-1])
    summary["final_cvt_ratio"] = float(result["cvt_ratio"][-1])
    summary["max_engine_speed_rpm"] = float(rpm.max())
    summary["final_time_s"] = t_final
    summary["controller_integral"] = float(final_states[CONTROL])
    return summary


def _initial_speeds(model, segments):
    y = segments[0].sol(segments[0].t0)
    mode = segments[0].mode
    we = y[W_E] if mode.belt == SLIP else y[W_S] * float(model.model.ratio_at(y[TRAVEL]))
    return float(we), float(y[W_S])


__all__ = ["SimulationModel", "SimulationResult", "simulate"]
