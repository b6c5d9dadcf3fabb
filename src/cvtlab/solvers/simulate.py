"""Time-domain simulation of a CVT-driven vehicle (fidelity rung 4 of docs/physics.md).

:func:`simulate` integrates the hybrid model of :mod:`cvtlab.solvers.simulate_model`
(engine/primary speed, secondary speed, sheave travel; belt stick/slip; sheave stops; a
vehicle held at rest) through the steps of an :class:`~cvtlab.experiments.Experiment`,
segment by segment with :func:`scipy.integrate.solve_ivp`: every mode change is a terminal
event located by the integrator's event functions (never stepped over), after which the mode
is decided again from the state and integration restarts.

Belt modes: ``slip`` (kinetic friction at the primary), ``lock`` (no slip) and ``limit``
(no slip with the belt at its capacity while a massless sheave's own law would need more
torque: the ratio then moves as fast as the capacity allows; this keeps the stick test
consistent when the sheave speed depends on the belt torque, and is rare with the force model).

Energy is booked in integrated states: engine work = kinetic energy + road-load work + belt
slip loss + driveline loss + shift work (the flyweights' work on the sheave) + the tyre slip
loss (a traction-limited tyre, docs/tyre.md); the summary's ``energy_balance_residual`` is
the relative misfit (~1e-7 is typical).

The result is a :class:`SimulationResult` on a uniform output grid (default 10 ms) taken from
the dense solution (:mod:`cvtlab.solvers.simulate_output`).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from cvtlab.conditions import MAX_DURATION, condition
from cvtlab.constants import MPH
from cvtlab.errors import CvtError, SetupError, SolverError
from cvtlab.solvers.simulate_model import SimulationModel
from cvtlab.solvers.simulate_result import SimulationResult
from cvtlab.solvers.simulate_state import W_E, Segment

MAX_SEGMENTS = 20000
#: Largest number of points on the output grid; longer runs get a coarser grid.
MAX_OUTPUT_POINTS = 100_001
#: Absolute tolerances at ``rtol = 1e-6`` per state (scaled with rtol): rad/s, rad/s, m, m/s,
#: m, J x 5, controller integral (m); with a traction-limited tyre also vehicle speed (m/s)
#: and tyre slip loss (J).
BASE_ATOL = (1e-4, 1e-4, 1e-9, 1e-6, 1e-5, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-5, 1e-6, 1e-3)
#: A distance step without a duration lasts at least this long, s.
MIN_DISTANCE_DURATION = 120.0
#: Runs prepared per built model and kept for its next run (:func:`_prepared`).
PREPARED_PER_MODEL = 8
#: The name of that memo in the model's instance dict.
MEMO = "_prepared_runs"


@dataclass(frozen=True)
class SolverOptions:
    """How the time domain is integrated and reported (kept apart from the model's physics).

    Parameters
    ----------
    rtol : float
        Relative tolerance of the integrator.
    atol : float or sequence, optional
        Absolute tolerances, one per state (11; 13 with a traction-limited tyre); default
        :data:`BASE_ATOL` x rtol / 1e-6.
    method : str, optional
        solve_ivp method; default RK45 (Radau with a moving-sheave mass, LSODA for the stiff
        quasi-static sheave).
    integrator : {"cvtlab", "scipy"}
        ``"cvtlab"``: RK45 and Radau on cvtlab's own ports of SciPy's algorithms
        (:func:`cvtlab.solvers.integrate.dopri5`,
        :func:`cvtlab.solvers.integrate_radau.radau5`: the same steps, without importing
        :mod:`scipy.integrate`), the other methods on SciPy; ``"scipy"``: every method on
        :func:`scipy.integrate.solve_ivp` (a cross-check; the reference path only).
    output_step : float
        Spacing of the output grid, s (coarser for runs longer than
        :data:`MAX_OUTPUT_POINTS` steps, so memory stays bounded).
    output : {"full", "summary"}
        ``"full"``: every column on the output grid; ``"summary"``: the summary and only
        the columns it is computed from (:data:`cvtlab.solvers.simulate_output.
        SUMMARY_COLUMNS`: speeds, distance, ratio, travel, throttle, clamp and capacity,
        slip, the energies), the same values: for sweeps, whose launches are read by their
        summaries (on the compiled path its grid pass skips the forces and belt tensions).
    pieces : {"fast", "model"}
        The scalar fast path, or the CvtModel's vectorised methods (reference, ~20x slower).
    compiled : {"auto", "reference", "compiled"}
        ``"auto"``: the compiled path (:mod:`cvtlab.solvers.simulate_compiled`: the same
        right-hand side and DOPRI5 or Radau as numba kernels) where it covers the run
        (RK45, Radau) and numba is installed, else the reference path; ``"reference"``:
        always the Python path; ``"compiled"``: the compiled path, or a SetupError saying
        why it cannot. The result's ``statistics["path"]`` says which ran (and
        ``meta["compiled_reason"]`` why not the compiled one).
    threads : int, optional
        The compiled path's output grid pass on up to this many threads (numba's, on GNU
        OpenMP or TBB): its points are cut into the same chunks on any machine, so the
        values do not depend on it. Default: the cores this process may use (at most
        ``OMP_NUM_THREADS``) with ``output="full"``, one with ``output="summary"`` (a
        sweep's launches run side by side). The result's ``statistics["grid_threads"]``
        says how many ran.
    """

    rtol: float = 1e-6
    atol: object = None
    method: str | None = None
    output_step: float = 0.01
    output: str = "full"
    pieces: str = "fast"
    compiled: str = "auto"
    integrator: str = "cvtlab"
    threads: int | None = None

    def __post_init__(self):
        if not (isinstance(self.rtol, int | float) and math.isfinite(self.rtol)
                and 0 < self.rtol < 0.1):
            raise SetupError("expected a relative tolerance in (0, 0.1)", key="rtol",
                             value=self.rtol)
        object.__setattr__(self, "output_step", condition("output_step", self.output_step))
        if self.atol is not None:
            values = np.atleast_1d(np.asarray(self.atol, dtype=object))
            if not all(isinstance(a, int | float) and not isinstance(a, bool)
                       and math.isfinite(a) and a > 0 for a in values.tolist()):
                raise SetupError("expected absolute tolerances > 0 (a number, or one per "
                                 "state)", key="atol", value=self.atol)
        if self.output not in ("full", "summary"):
            raise SetupError("expected 'full' or 'summary'", key="output", value=self.output)
        if self.pieces not in ("fast", "model"):
            raise SetupError("expected 'fast' or 'model'", key="pieces", value=self.pieces)
        if self.compiled not in ("auto", "reference", "compiled"):
            raise SetupError("expected 'auto', 'reference' or 'compiled'", key="compiled",
                             value=self.compiled)
        if self.integrator not in ("cvtlab", "scipy"):
            raise SetupError("expected 'cvtlab' or 'scipy'", key="integrator",
                             value=self.integrator)
        if self.threads is not None and (isinstance(self.threads, bool) or not isinstance(
                self.threads, int) or self.threads < 1):
            raise SetupError("expected a whole number of threads >= 1", key="threads",
                             value=self.threads)
        if self.method not in (None, "RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA"):
            raise SetupError("expected a solve_ivp method (RK45, RK23, DOP853, Radau, BDF, "
                             "LSODA)", key="method", value=self.method)


def reference_segment(model, *, stop_distance, rtol, atol, method, integrator="cvtlab"):
    """The segment solver of the reference path: ``solve(t, t_end, y, mode)`` integrates
    ``mode`` with :meth:`SimulationModel.evaluate` until a terminal event or ``t_end``,
    returning ``(t_new, y_new, event, dense, nfev)`` (``event`` the kind that fired, or
    None; ``(t_new, y_new)`` on its far side, :func:`past_event`).

    RK45 runs on :func:`cvtlab.solvers.integrate.dopri5` (SciPy's algorithm on plain
    floats), Radau on :func:`cvtlab.solvers.integrate_radau.radau5` (SciPy's algorithm on
    NumPy alone); the other methods on :func:`scipy.integrate.solve_ivp`."""
    if integrator == "cvtlab" and method in ("RK45", "Radau"):
        if method == "RK45":
            from cvtlab.solvers.integrate import dopri5

            def run(fun, span, y, events):
                return dopri5(fun, span[0], span[1], y, rtol=rtol, atol=atol, events=events)
        else:
            from cvtlab.solvers.integrate_radau import radau5

            def run(fun, span, y, events):
                return radau5(fun, span[0], span[1], y, rtol=rtol, atol=atol, events=events,
                              active=model.active_states)
    else:
        from scipy.integrate import solve_ivp

        def run(fun, span, y, events):
            return solve_ivp(fun, span, np.asarray(y, float), method=method,
                             events=events or None, dense_output=True, rtol=rtol,
                             atol=atol)

    def solve(t, t_end, y, current):
        cache = [None, None, None]

        def evaluate(tt, yy, current=current, cache=cache):
            values = yy if isinstance(yy, list) else yy.tolist()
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
        try:
            sol = run(fun, (t, t_end), y, functions)
        except CvtError:
            raise
        except (ArithmeticError, ValueError) as exc:
            raise SolverError(f"the integrator ({method}) failed in the segment from "
                              f"{t:.6g} s (mode {current}): {exc}") from exc
        if sol.status == -1:
            raise SolverError(f"the integrator ({method}) failed at t = {sol.t[-1]:.6g} s "
                              f"(segment from {t:.6g} s, mode {current}): {sol.message}")
        t_new = float(sol.t[-1])
        y_new = sol.y[:, -1].tolist()
        event = None
        if sol.status == 1:
            fired = [(float(te[0]), i) for i, te in enumerate(sol.t_events) if te.size]
            k = min(fired)[1]
            event = kinds[k]
            t_new, y_new = past_event(functions[k], sol.sol, t_new, y_new)
        return t_new, y_new, event, sol.sol, sol.nfev

    return solve


def hybrid_loop(model, y0, duration, solve):
    """Segment loop: integrate a mode with ``solve`` (:func:`reference_segment`, or the
    compiled path's) until a terminal event or an input breakpoint, decide the mode again
    (:meth:`SimulationModel.decide`) and go on; stops at ``duration`` or the ``distance``
    event. Returns the segments, the mode transitions, the RHS count and the last event."""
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
        t_new, y_new, event, dense, count = solve(t, t_end, y, current)
        nfev += count
        segments.append(Segment(t, t_new, dense, current))
        model.check_finite(t_new, y_new, current)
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


def past_event(event, dense, t_event, y_event):
    """The event time moved to where the event function has crossed (as CVODE's root finding
    returns the right end of its last bracket).

    Brent's method returns a root to within a few ulp on either side of it. Where the event
    function jumps (the mode's right-hand side is discontinuous, e.g. the lag model's
    equilibrium travel moving to another root of the force balance), the state on the near
    side still has the old dynamics: the mode decision would keep the old mode and the event
    would fire again at once, without progress. Stepping forward by a few ulp (doubling, at
    most 1e-9 s) to the far side lets the decision see the dynamics after the event."""
    direction = event.direction
    if direction * event(t_event, y_event) >= 0.0:
        return t_event, y_event
    step = 4.0 * abs(math.nextafter(t_event, math.inf) - t_event)
    limit = t_event + 1e-9 * max(1.0, abs(t_event))
    t = t_event + step
    while t <= limit:
        y = np.asarray(dense(t), float).tolist()
        if direction * event(t, y) >= 0.0:
            return t, y
        step *= 2.0
        t = t_event + step
    return t_event, y_event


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


def _top_speed(built, conditions) -> float:
    """Full-throttle top speed (m/s) of the quasi-static curve under ``conditions``."""
    from cvtlab.solvers.shift_curve import solve_shift_curve

    curve = solve_shift_curve(built.cvt, built.drive(conditions))
    return float(curve.summary["top_vehicle_speed_mps"])


def _resolved(built, experiment):
    """The experiment with every step's duration known, checked against what the vehicle
    can do: a distance step without a duration lasts as long as the distance needs at the
    quasi-static top speed (at least :data:`MIN_DISTANCE_DURATION`); a speed above the top
    speed, or a distance that the longest run cannot cover, is refused up front."""
    import dataclasses

    from cvtlab.solvers.simulate_model import load_cases

    cases, _ = load_cases(built, experiment)
    steps = list(experiment.steps)
    for k, (step, case) in enumerate(zip(steps, cases, strict=True)):
        if step.hold_speed is None and (step.duration is not None or
                                        step.until_distance is None):
            continue
        top = _top_speed(built, case)
        if step.hold_speed is not None and step.hold_speed > top:
            raise SetupError(f"the vehicle's full-throttle top speed is {top:.3g} m/s "
                             f"({top / MPH:.3g} mph) under this load; it cannot hold "
                             f"{step.hold_speed:.3g} m/s ({step.hold_speed / MPH:.3g} mph)",
                             key="speed", value=step.hold_speed)
        if step.duration is None:
            needed = step.until_distance / max(top, 1e-9)
            if needed > MAX_DURATION:
                raise SetupError(
                    f"at its top speed of {top:.3g} m/s ({top / MPH:.3g} mph) the vehicle "
                    f"needs {needed / 3600:.3g} h for {step.until_distance / 1000:.4g} km, "
                    f"beyond the longest run ({MAX_DURATION / 3600:g} h)", key="distance",
                    value=step.until_distance)
            so_far = sum(s.duration for s in steps[:k])
            duration = min(MAX_DURATION - so_far, max(MIN_DISTANCE_DURATION,
                                                     2.0 * needed + 30.0))
            steps[k] = dataclasses.replace(step, duration=duration)
    return dataclasses.replace(experiment, steps=tuple(steps))


def _default_method(built):
    """RK45 for the (non-stiff) overdamped, lag and fixed sheaves; Radau for a moving-sheave
    mass (fast mode c / m); LSODA for the stiff quasi-static sheave."""
    shift_model = built.options.shift_model
    if shift_model in ("force", "quasi_static") and built.sheave_mass > 0:
        return "Radau"
    return "LSODA" if shift_model == "quasi_static" else "RK45"


def _path(built, options, method):
    """``(path, reason)``: ``"compiled"`` (right-hand side, DOPRI5 and output compiled) or
    ``"reference"``, and why the compiled path does not run where it does not
    (:class:`SolverOptions` ``compiled``)."""
    if options.compiled == "reference":
        return "reference", "compiled='reference'"
    if options.integrator == "scipy":
        if options.compiled == "compiled":
            raise SetupError("the compiled path runs cvtlab's own integrators, not SciPy's",
                             key="integrator", value="scipy")
        return "reference", "integrator='scipy'"
    from cvtlab.solvers.simulate_compiled import unsupported

    reason = unsupported(built, method, options.pieces)
    if reason is None:
        return "compiled", None
    if options.compiled == "compiled":
        raise SetupError(f"the compiled path cannot run this: {reason}", key="compiled",
                         value="compiled")
    return "reference", reason


def _memo(built) -> dict:
    """The dict of runs prepared on ``built``: kept in the model's instance dict beside its
    fields (a frozen dataclass compares, hashes and copies by its fields only; its
    ``__getstate__`` leaves the memo out), so it lives and dies with the model."""
    memo = built.__dict__.get(MEMO)
    if memo is None:
        memo = built.__dict__[MEMO] = {}
    return memo


def _prepared(built, experiment, path, pieces):
    """``(experiment, model)``: the experiment with its durations resolved and the
    :class:`SimulationModel` (or :class:`~cvtlab.solvers.simulate_compiled.CompiledModel`)
    of ``built`` under it. Both are pure functions of their inputs and the model holds no
    state of a run, so a repeated run of the same built model and experiment reuses them
    (a sweep's warm launch then spends nothing on them); an experiment that cannot be a
    dict key is prepared afresh."""
    try:
        key = (experiment, path, pieces)
        hash(key)
    except TypeError:
        key = None
    memo = _memo(built) if key is not None else {}
    found = memo.get(key)
    if found is None or found[1].built is not built:  # (a shallow copy shares the dict)
        resolved = _resolved(built, experiment)
        if path == "reference":
            model = SimulationModel(built, resolved, pieces=pieces)
        else:
            from cvtlab.solvers.simulate_compiled import CompiledModel

            model = CompiledModel(built, resolved, pieces=pieces)
        if len(memo) >= PREPARED_PER_MODEL:
            del memo[next(iter(memo))]
        found = memo[key] = (resolved, model)
    return found


def simulate(built, experiment, options: SolverOptions | None = None) -> SimulationResult:
    """Run ``experiment`` on the model ``built`` from rest (engine at idle, sheave open or on
    its low stop, the throttle opening at time 0).

    Parameters
    ----------
    built : Model
        :func:`cvtlab.model.build_model` of a setup (its options choose the shift model,
        the sheave's damping and mass, the belt slip, the idle governor).
    experiment : Experiment
        The steps of the run (:mod:`cvtlab.experiments`).
    options : SolverOptions, optional

    Returns
    -------
    SimulationResult
        ``success``/``message`` say how it ended; ``summary`` keys (as
        :func:`cvtlab.metrics.run_metrics` defines them where they are metrics):
        ``time_to_X_mps_s`` (X = 5, 10, 15; 20, 25, 30 where reached),
        ``distance_at_T_s_m`` (T = 1, 2, 5, 10), ``held_shift_speed_rpm``,
        ``held_shift_spread_rpm``, ``launch_speed_rpm``, ``engagement_speed_rpm`` (engine
        speed when the vehicle starts to move), ``vehicle_start_time_s``,
        ``lock_up_time_s``, ``shift_out_time_s``, ``shift_end_time_s``,
        ``max_slip_speed_mps`` (while the belt is clamped), ``slip_energy_j``, energy
        totals, ``energy_balance_residual``, top and final speeds, ``steps`` (one record per
        step), and per kind of step: ``elapsed_time_s``, ``trap_speed_mps`` and
        ``target_reached`` (a distance), ``cruise_*`` (a held speed), ``ratio_before_step``
        ... ``backshift`` (a load step). ``meta``: options, the solver's statistics and the
        mode ``transitions``.

    Raises
    ------
    SetupError
        An experiment the vehicle cannot do (a speed above its top speed), bad options.
    SolverError
        The integration failed (with the time and the reason) or the hybrid model chatters.

    Examples
    --------
    >>> import cvtlab
    >>> from cvtlab.experiments import Experiment
    >>> from cvtlab.model import build_model
    >>> run = simulate(build_model(cvtlab.example("baja-gx9-ch440")), Experiment.launch("3 s"))
    >>> run.success, run.summary["energy_balance_residual"] < 1e-5
    (True, True)
    """
    from cvtlab.solvers.simulate_output import assemble

    wall = _time.perf_counter()
    options = options or SolverOptions()
    method = options.method or _default_method(built)
    path, reason = _path(built, options, method)
    experiment, model = _prepared(built, experiment, path, options.pieces)
    duration = experiment.duration
    output_step = options.output_step
    if duration / output_step > MAX_OUTPUT_POINTS:
        output_step = duration / MAX_OUTPUT_POINTS  # long runs: memory stays bounded
    table = None
    grid_threads = [1]  # the compiled grid pass's threads
    if path == "compiled":
        from cvtlab.solvers.simulate_compiled import compiled_table

        def table(model, segments, grid, output):
            columns, grid_threads[0] = compiled_table(model, segments, grid, output,
                                                      options.threads)
            return columns
    rtol = options.rtol
    base = BASE_ATOL[:model.n_states if model.governor_index is None else model.governor_index]
    atol = options.atol if options.atol is not None else [
        a * rtol / 1e-6 for a in base + ((BASE_ATOL[W_E],) if model.governor_index else ())]
    y0 = model.initial_state(experiment.initial_engine_speed)
    build = _time.perf_counter()
    if path == "compiled":
        from cvtlab.solvers.simulate_compiled import compiled_hybrid_loop

        segments, transitions, nfev, last_event = compiled_hybrid_loop(
            model, y0, duration, stop_distance=experiment.until_distance, rtol=rtol,
            atol=atol, method=method, max_segments=MAX_SEGMENTS)
    else:
        segment = reference_segment(model, stop_distance=experiment.until_distance,
                                    rtol=rtol, atol=atol, method=method,
                                    integrator=options.integrator)
        segments, transitions, nfev, last_event = hybrid_loop(model, y0, duration, segment)
    integrated = _time.perf_counter()
    result = assemble(model, segments, transitions, output_step, last_event, table,
                      options.output)
    mo = built.options
    result.meta.update(
        name=experiment.name, setup=built.name, solver="simulate",
        experiment=_experiment_record(experiment), shift_model=mo.shift_model,
        sheave_damping_n_s_per_m=model.damping, shift_time_constant_s=mo.shift_time_constant,
        sheave_mass_kg=model.sheave_mass, belt_slip=mo.belt_slip, method=method, rtol=rtol,
        pieces=options.pieces, compiled_reason=reason, duration_s=float(duration),
        stop_distance_m=experiment.until_distance, grade_rad=model.cases[0].grade
        if model.cases[0].grade is not None else built.vehicle.grade,
        extra_mass_kg=experiment.extra_mass, extra_inertia_kg_m2=experiment.extra_inertia,
        engine_torque=None if mo.engine_torque is None else (
            "callable" if callable(mo.engine_torque) else float(mo.engine_torque)),
        wheel_radius_m=model.wheel_radius, reduction=model.reduction,
        ratio_low=built.low_ratio, ratio_high=built.high_ratio, output_step_s=output_step,
        tire=None if built.vehicle.tire is None else dict(vars(built.vehicle.tire)))
    result.meta["statistics"] = result.statistics = {
        "path": path,
        "rhs_evaluations": int(nfev), "segments": len(segments),
        "mode_changes": len(transitions) - 1, "build_time_s": build - wall,
        "integration_time_s": integrated - build,
        "output_time_s": _time.perf_counter() - integrated,
        "columns_time_s": result.meta.pop("columns_time_s"),
        "summary_time_s": result.meta.pop("summary_time_s"), "grid_threads": grid_threads[0]}
    result.meta.update(result.statistics)  # flat copies, as before
    result._setup = built.setup
    result._model = built
    result._segments = segments
    result.summary["wall_time_s"] = _time.perf_counter() - wall
    return result


def _experiment_record(experiment) -> dict:
    """The experiment as plain data for ``meta`` (and JSON): a step's fields are numbers,
    strings and tuples (a throttle table as a list of ``[time, throttle]``)."""
    import dataclasses

    steps = []
    for step in experiment.steps:
        record = {}
        for field in dataclasses.fields(step):
            value = getattr(step, field.name)
            if value is None:
                continue
            if isinstance(value, tuple) and value and isinstance(value[0], tuple):
                value = [list(row) for row in value]
            record[field.name] = value
        steps.append(record)
    return {"name": experiment.name, "extra_mass_kg": experiment.extra_mass,
            "extra_inertia_kg_m2": experiment.extra_inertia, "steps": steps}


__all__ = ["SimulationModel", "SimulationResult", "SolverOptions", "simulate"]
