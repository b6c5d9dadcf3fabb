"""The compiled path of the time-domain simulation: what it covers, its loader, its driver.

The reference path (:func:`cvtlab.solvers.simulate.reference_segment`,
:func:`~cvtlab.solvers.simulate.hybrid_loop`) evaluates the right-hand side in Python
(:meth:`SimulationModel.evaluate`) and steps with :func:`cvtlab.solvers.integrate.dopri5`
(RK45) or :func:`cvtlab.solvers.integrate_radau.radau5`; a 30 s launch costs tens of
milliseconds, almost all of it interpreter overhead. The compiled path runs the same model
as numba kernels: the right-hand side (:mod:`cvtlab.solvers.compiled_rhs`), DOPRI5
(:mod:`cvtlab.solvers.compiled_integrate`: tableau, error norm, step-size control, event
location) and Radau IIA (:mod:`cvtlab.solvers.compiled_radau`: SciPy's algorithm), and the
hybrid loop with its mode decisions (:mod:`cvtlab.solvers.compiled_hybrid`, the twin of
:class:`~cvtlab.solvers.simulate_modes.ModeLogic`): a whole experiment is one kernel call
(:func:`compiled_hybrid_loop`); then the output grid, its derived columns
(:func:`compiled_table`) and the summary's kernels (:mod:`cvtlab.solvers.
compiled_summary`). With RK45 and with Radau the two paths do the same arithmetic in the
same order, take the same steps and agree to rounding (``tests/test_compiled.py``).

numba is the optional ``fast`` extra: it is imported by :func:`load` only, the first time
the compiled path runs in a process; the kernels compile on first use and are cached on
disk (``cache=True``), so a later process loads them (about a minute to compile once, half
a minute more for Radau's loop; a second or so to load). ``SolverOptions(compiled=...)``
chooses: ``"auto"`` the compiled path where :func:`unsupported` finds nothing against it
and numba is installed, ``"reference"`` always Python, ``"compiled"`` the compiled path or
a :class:`~cvtlab.errors.SetupError` saying why not.

The compiled path covers RK45 (the default of the overdamped, lag and fixed sheaves) and
Radau (the default for a moving-sheave mass, or asked for). LSODA (the quasi-static
sheave's default) and the other SciPy methods run on the reference path; with
``method="RK45"`` or ``"Radau"`` those models compile too.
``benchmarks/bench_compiled.py`` measures both paths.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import time

import numpy as np

from cvtlab.errors import SetupError, SolverError
from cvtlab.parts.driveline import ROLLING_SMOOTHING
from cvtlab.solvers.integrate import interpolate
from cvtlab.solvers.simulate_model import IDLE_BAND, IDLE_THROTTLE, SimulationModel
from cvtlab.solvers.simulate_state import (
    FIXED,
    FREE,
    HIGH,
    LIMIT,
    LOCK,
    LOW,
    SLIP,
    STUCK,
    Aux,
    Mode,
    Segment,
)

#: The integrators the compiled path has (:mod:`~cvtlab.solvers.compiled_integrate`'s DOPRI5,
#: :mod:`~cvtlab.solvers.compiled_radau`).
COMPILED_METHODS = ("RK45", "Radau")
_BELT = {SLIP: 0, LOCK: 1, LIMIT: 2}
_SHEAVE = {FREE: 0, LOW: 1, HIGH: 2, STUCK: 3, FIXED: 4}
_BELT_NAMES = {code: name for name, code in _BELT.items()}
_SHEAVE_NAMES = {code: name for name, code in _SHEAVE.items()}
#: The loaded kernels (None until :func:`load`), and what loading them cost, s.
_KERNELS = {}


def available() -> bool:
    """Whether numba is installed (without importing it; looked up once per process)."""
    if "available" not in _KERNELS:
        _KERNELS["available"] = importlib.util.find_spec("numba") is not None
    return _KERNELS["available"]


def load():
    """The compiled kernels ``(compiled_rhs, compiled_integrate, compiled_output,
    compiled_radau, compiled_hybrid)``: numba imported, the kernels compiled or loaded from
    the disk cache on first call (its cost is :func:`load_time`).

    Raises
    ------
    SetupError
        numba is not installed (``pip install "cvtlab[fast]"``).
    """
    if "modules" in _KERNELS:
        return _KERNELS["modules"]
    if not available():
        raise SetupError("the compiled path needs numba (pip install \"cvtlab[fast]\")",
                         key="compiled", value="compiled")
    start = time.perf_counter()
    from cvtlab.solvers import (
        compiled_hybrid,
        compiled_integrate,
        compiled_output,
        compiled_radau,
        compiled_rhs,
    )

    _KERNELS["modules"] = (compiled_rhs, compiled_integrate, compiled_output, compiled_radau,
                           compiled_hybrid)
    _KERNELS["import_s"] = time.perf_counter() - start
    return _KERNELS["modules"]


def load_time() -> float | None:
    """Seconds the first :func:`load` took (numba's import and the kernels' modules; the
    compilation or cache load of each kernel happens at its first call), None before it."""
    return _KERNELS.get("import_s")


def unsupported(built, method: str, pieces: str) -> str | None:
    """Why the compiled path cannot run the model ``built`` with ``method`` and ``pieces``
    (None: it can): the configurations it does not cover run on the reference path."""
    if method not in COMPILED_METHODS:
        return (f"the compiled path integrates with RK45 (its DOPRI5) or Radau; {method} (the "
                f"default for the quasi-static sheave is LSODA) runs on SciPy: give "
                f"method='RK45' or 'Radau' to compile it")
    if pieces != "fast":
        return "pieces='model' is the modular reference path"
    if built.options.shift_model == "lag":
        return "the lag shift model (a root search per call) is not compiled"
    if callable(built.options.engine_torque):
        return "an engine torque given as a Python callable is not compiled"
    if not available():
        return "numba is not installed (pip install \"cvtlab[fast]\")"
    return None


def mode_vector(mode) -> np.ndarray:
    """The hybrid mode as the kernels' integer vector."""
    belt, sign, held, sheave, direction, case, engaged, tyre = mode
    return np.array([_BELT[belt], sign, int(held), _SHEAVE[sheave], direction, case,
                     int(engaged), tyre], dtype=np.int64)


def pack(model: SimulationModel) -> tuple:
    """The model's parameters and tables as the kernels' arrays (the layout of
    :mod:`cvtlab.solvers.compiled_rhs`), from its :class:`FastPieces` and its own fields:
    the very numbers the reference path computes with."""
    rhs = load()[0]
    pieces = model.pieces.export()
    motor = model.engine_override
    par = np.zeros(rhs.N_PAR)
    fields = {
        rhs.LOW: "low", rhs.HIGH: "high", rhs.LAST: "last", rhs.LAST_WIDTH: "last_width",
        rhs.SCALE: "scale", rhs.TAN_P: "tan_p", rhs.TAN_S: "tan_s", rhs.MU_P: "mu_eff_p",
        rhs.MU_S: "mu_eff_s", rhs.M_PER_LENGTH: "mass_per_length", rhs.R_H: "helix_radius",
        rhs.SHARE: "torque_share", rhs.KAPPA: "torsion_rate", rhs.PHI0: "torsion_preload",
        rhs.K_S: "spring_rate", rhs.F0_S: "spring_preload", rhs.RHO: "rho",
        rhs.SHEAVE_FRICTION: "sheave_friction", rhs.CREEP: "creep",
        rhs.HELIX_SINGLE: "helix_single", rhs.DEN_UP: "den_up", rhs.DEN_DOWN: "den_down",
        rhs.DEN_ZERO: "den_zero", rhs.TQ_TOP: "torque_top", rhs.TQ_SCALE: "torque_scale",
        rhs.TQ_LAST: "torque_last", rhs.TRACK: "track", rhs.AERO: "aero"}
    for index, name in fields.items():
        par[index] = float(pieces[name])
    own = {
        rhs.RW_OVER_G: model.rw_over_G, rhs.LOAD_FACTOR: model.load_factor, rhs.J0: model.J0,
        rhs.JV: model.Jv, rhs.J_ROT: model.J_rot, rhs.VEHICLE_MASS: model.vehicle_mass,
        rhs.LOSS_SHARE: model.loss_share, rhs.BELT_MASS: model.belt_mass,
        rhs.K_CAP: model.k_cap, rhs.BELT_SLIP: model.belt_slip,
        rhs.HYSTERESIS: model.hysteresis, rhs.IDLE_SPEED: model.idle_speed,
        rhs.IDLE_CONTROL: model.idle_control, rhs.HAS_MOTOR: motor is not None,
        rhs.MOTOR: 0.0 if motor is None else float(motor), rhs.DAMPING: model.damping,
        rhs.SHEAVE_MASS: model.sheave_mass, rhs.TYRE: model.tyre is not None,
        rhs.N_STATES: model.n_states, rhs.ROLLING_SMOOTHING: ROLLING_SMOOTHING,
        rhs.IDLE_BAND: IDLE_BAND, rhs.IDLE_THROTTLE: IDLE_THROTTLE}
    if model.governor_index is not None:
        own.update({rhs.GOVERNOR_LAG: model.governor_lag,
                    rhs.GOVERNED_SPEED: model._governed_speed,
                    rhs.GOVERNOR_BAND: model._governor_band,
                    rhs.GOVERNOR_EXPONENT: model._governor_exponent})
    cases = np.zeros((len(model.cases), 4))
    cases[:, :2] = pieces["cases"]
    if model.tyre is not None:
        tyre = model.tyre.export()
        own.update({rhs.TYRE_PEAK: tyre["peak"], rhs.TYRE_SLIDE: tyre["slide"],
                    rhs.TYRE_TRANSFER: tyre["transfer"], rhs.TYRE_MASS: tyre["mass"],
                    rhs.TYRE_DEN_UP: tyre["den_up"], rhs.TYRE_DEN_DOWN: tyre["den_down"]})
        cases[:, 2:] = tyre["cases"]
    for index, value in own.items():
        par[index] = float(value)
    steps = np.zeros((len(model.steps), 8))
    rows = []
    for k, (start, step) in enumerate(zip(model.schedule, model.steps, strict=True)):
        steps[k, rhs.STEP_START] = start
        if step.hold_speed is not None:
            steps[k, rhs.STEP_KIND] = 2.0
            (steps[k, rhs.STEP_KP], steps[k, rhs.STEP_KI]), steps[k, rhs.STEP_SPEED] = \
                step.cruise_gains, step.hold_speed
        elif isinstance(step.throttle, tuple):
            steps[k, rhs.STEP_KIND] = 1.0
            steps[k, rhs.STEP_ROW], steps[k, rhs.STEP_ROWS] = len(rows), len(step.throttle)
            rows += step.throttle
        else:
            steps[k, rhs.STEP_THROTTLE] = step.throttle
    table = np.array(rows, float).T.copy() if rows else np.zeros((2, 1))
    return (par, pieces["travel"], pieces["tables"], pieces["slopes"], pieces["helix"],
            pieces["engine"], cases, steps, table)


def table_constants(model: SimulationModel) -> np.ndarray:
    """The constants of :func:`cvtlab.solvers.compiled_output.grid_table`."""
    from cvtlab.constants import RPM

    out = load()[2]
    constants = np.zeros(out.N_CONSTANTS)
    constants[out.K_RPM], constants[out.K_REDUCTION] = RPM, model.reduction
    constants[out.K_EFFICIENCY], constants[out.K_J0] = model.built.efficiency, model.J0
    constants[out.K_JV] = model.Jv if model.tyre is None else model.J_rot
    constants[out.K_BELT_MASS], constants[out.K_VEHICLE_MASS] = (model.belt_mass,
                                                                 model.vehicle_mass)
    constants[out.K_TYRE] = model.tyre is not None
    return constants


class CompiledModel(SimulationModel):
    """:class:`SimulationModel` whose :meth:`evaluate` is the compiled right-hand side (the
    mode decisions, events and parameters are the reference's own)."""

    def __init__(self, built, experiment, *, pieces="fast"):
        super().__init__(built, experiment, pieces=pieces)
        self.data = pack(self)
        self._modes = {}
        self._event_tables = {}  # what a run's loop reads: by stop distance, by tolerances
        self._mode_names = {}  # a kernel's mode vector (bytes) -> Mode
        self._table_constants = table_constants(self)
        # the geometry the mode decisions and the kinetic energy look up, from the kernel
        # (the same interpolation as FastPieces.at): the pieces' Python tables are then
        # never built on this path
        geometry, (par, travel, values, slopes) = _KERNELS["modules"][0].geometry, self.data[:4]
        self.pieces.at = lambda s: geometry(float(s), par, travel, values, slopes)

    def mode_vector(self, mode) -> np.ndarray:
        found = self._modes.get(mode)
        if found is None:
            found = self._modes[mode] = mode_vector(mode)
        return found

    def moving_median(self, values, half):
        """:func:`cvtlab.metrics.moving_median` (the summary's smoothing), compiled: the same
        values."""
        return self.summary_kernels().smooth(np.asarray(values, float), int(half))

    def evaluate(self, t, y, mode):
        """Derivatives (array) and :data:`Aux` at ``(t, y)`` in ``mode``, compiled."""
        rhs = _KERNELS["modules"][0]
        y = np.asarray(y, float)
        dy, aux = np.empty(y.size), np.empty(rhs.N_AUX)
        try:
            # the kernel itself, into new arrays (a leaf kernel: its call costs ~0.7 us)
            rhs.evaluate(float(t), y, self.mode_vector(mode), self.data, dy, aux)
        except (ArithmeticError, ValueError) as exc:
            raise SolverError(f"the right-hand side failed at t = {t:.6g} s in mode "
                              f"{mode}: {exc}") from exc
        return dy, Aux(*aux.tolist())

    def summary_kernels(self):
        """The compiled twins of the summary's scans and searches
        (:mod:`cvtlab.solvers.compiled_summary`: :func:`cvtlab.metrics.launch_metrics`'
        kernel, the column scan, the root search on a segment's dense output), the same
        values as the reference's."""
        found = _KERNELS.get("summary")
        if found is None:
            from cvtlab.solvers import compiled_summary

            found = _KERNELS["summary"] = compiled_summary
        return found


class StepsDense:
    """The dense solution of a compiled segment (its steps as arrays); called like
    :class:`cvtlab.solvers.integrate.DenseSolution`: a float gives the states, an array of
    times an (n_states, n_times) array. DOPRI5's steps (``Qs`` m x n x 4) interpolate with
    Shampine's quartic, Radau's (m x n x 3) with their cubic collocation polynomial
    ``y_old + Q [x, x^2, x^3]``."""

    def __init__(self, ends, t_olds, hs, y_olds, Qs, run=None):
        self.ends, self.t_olds, self.hs, self.y_olds, self.Qs = ends, t_olds, hs, y_olds, Qs
        #: the whole run's segments and steps (``compiled_output.grid_table``'s arguments)
        self.run = run

    def __call__(self, t):
        if np.ndim(t) == 0:
            return _KERNELS["modules"][2].dense_value(self.ends, self.t_olds, self.hs,
                                                      self.y_olds, self.Qs, float(t))
        times = np.atleast_1d(np.asarray(t, float))
        k = np.minimum(np.searchsorted(self.ends, times, side="left"), self.ends.size - 1)
        h = self.hs[k]
        x = (times - self.t_olds[k]) / h
        Q = self.Qs[k].transpose(1, 2, 0)  # (n_states, 4 or 3, n_times)
        if Q.shape[1] == 3:
            x2 = x * x
            return Q[:, 0] * x + Q[:, 1] * x2 + Q[:, 2] * (x2 * x) + self.y_olds[k].T
        return interpolate(self.t_olds[k], h, self.y_olds[k].T, Q, x)


def event_table(model, mode, stop_distance):
    """The kinds of the events of ``mode`` (:meth:`SimulationModel.events`, the one list of
    which events a mode has) and their codes, parameters and directions for the kernel."""
    from cvtlab.solvers.compiled_integrate import EVENT_CODES

    kinds, codes, params, directions = [], [], [], []
    for kind, _, direction in model.events(mode, stop_distance):
        key = kind
        param = 0.0
        if kind == "release":
            key = "release_slip" if mode.belt == SLIP else "release_lock"
        elif kind == "distance":
            param = stop_distance
        elif kind in ("lock", "relock", "slip_out"):
            param = mode.sign
        elif kind == "tyre_grip":
            param = mode.tyre
        elif kind == "engage":
            param = model.engage_speed
        elif kind == "low_stop":
            param = model.low
        elif kind == "high_stop":
            param = model.high
        elif kind == "reverse":
            param = mode.direction
        kinds.append(kind)
        codes.append(EVENT_CODES[key])
        params.append(param)
        directions.append(direction)
    return (kinds, np.array(codes, dtype=np.int64), np.array(params, float),
            np.array(directions, float))


def config_vector(model: CompiledModel, stop_distance) -> np.ndarray:
    """What the compiled mode logic reads of ``model`` besides the right-hand side's
    parameters (the layout of :mod:`cvtlab.solvers.compiled_hybrid`)."""
    hybrid = load()[4]
    config = np.zeros(hybrid.N_CONFIG)
    config[hybrid.C_LOW], config[hybrid.C_HIGH] = model.low, model.high
    config[hybrid.C_TOLERANCE] = model.travel_tolerance
    config[hybrid.C_SHEAVE_MASS] = model.sheave_mass
    config[hybrid.C_BELT_SLIP] = model.belt_slip
    config[hybrid.C_HAS_ENGAGE] = model.engage_speed is not None
    config[hybrid.C_ENGAGE] = model.engage_speed or 0.0
    config[hybrid.C_SHIFT_MODEL] = hybrid.SHIFT_MODELS.index(model.shift_model)
    config[hybrid.C_HYSTERESIS] = model.hysteresis
    config[hybrid.C_TYRE] = model.tyre is not None
    config[hybrid.C_TYRE_PEAK] = model.tyre.peak if model.tyre is not None else 0.0
    config[hybrid.C_RW_OVER_G] = model.rw_over_G
    config[hybrid.C_HAS_STOP] = stop_distance is not None
    config[hybrid.C_STOP] = stop_distance or 0.0
    return config


def mode_of(vector) -> Mode:
    """The :class:`Mode` of a kernel's mode vector (:func:`mode_vector`'s inverse)."""
    belt, sign, held, sheave, direction, case, engaged, tyre = (int(v) for v in vector)
    return Mode(_BELT_NAMES[belt], sign, bool(held), _SHEAVE_NAMES[sheave], direction, case,
                bool(engaged), tyre)


def compiled_hybrid_loop(model: CompiledModel, y0, duration, *, stop_distance, rtol, atol,
                         method="RK45", max_segments=20000):
    """The compiled path's :func:`cvtlab.solvers.simulate.hybrid_loop`: the whole loop
    (mode decisions, segments on DOPRI5 or Radau, events) in one kernel call
    (:func:`cvtlab.solvers.compiled_hybrid.run`). Returns the same
    ``(segments, transitions, nfev, last_event)``; raises the reference loop's errors."""
    hybrid, integrate = load()[4], load()[1]
    key = ("loop", stop_distance)
    prepared = model._event_tables.get(key)
    if prepared is None:
        breakpoints = np.array([b for b in model.breakpoints if b < duration], float)
        prepared = model._event_tables[key] = (
            config_vector(model, stop_distance), np.asarray(model.schedule, float),
            breakpoints)
    config, schedule, breakpoints = prepared
    key = ("atol", len(y0), atol if np.ndim(atol) == 0 else tuple(atol))
    found = model._event_tables.get(key)
    if found is None:
        found = np.asarray(atol, float) * np.ones(len(y0))
        if len(model._event_tables) < 64:  # the tolerances a model is run with
            model._event_tables[key] = found
    atol = found
    try:
        (status, detail, last, t_end, y_end, counts, seg_t, seg_modes, seg_first, ends, t_olds,
         hs, y_olds, Qs, tr_t, tr_kind, tr_modes) = (
            hybrid.run_radau if method == "Radau" else hybrid.run_dopri5)(
            np.asarray(y0, float), float(duration), breakpoints, config,
            schedule, model.data, float(rtol), atol, max_segments)
    except (ArithmeticError, ValueError) as exc:
        raise SolverError(f"the right-hand side failed in the run: {exc}") from exc
    modes = model._mode_names
    segments = []
    run = (np.ascontiguousarray(seg_t[:, 0]), seg_first, seg_modes, ends, t_olds, hs, y_olds,
           Qs)
    first = seg_first.tolist()
    for k, (t0, t1) in enumerate(seg_t.tolist()):
        key = seg_modes[k].tobytes()
        mode = modes.get(key)
        if mode is None:
            mode = modes[key] = mode_of(seg_modes[k])
        a, b = first[k], first[k + 1]
        segments.append(Segment(t0, t1, StepsDense(ends[a:b], t_olds[a:b], hs[a:b],
                                                   y_olds[a:b], Qs[a:b], run), mode))
    if status < 0:
        start, current = segments[-1].t0, segments[-1].mode
        if status == integrate.STEP_TOO_SMALL:
            raise SolverError(f"the integrator ({method}, compiled) failed at t = {t_end:.6g} "
                              f"s (segment from {start:.6g} s, mode {current}): the step size "
                              f"fell below {detail:.3g} s at t = {t_end:.9g} s")
        if status == integrate.NO_ROOT:
            raise SolverError(f"the event {hybrid.KINDS[last]!r} could not be located in the "
                              f"step ending at {detail:.9g} s (mode {current})")
        if status == hybrid.NOT_FINITE:
            model.check_finite(t_end, y_end.tolist(), current)
        if status == hybrid.CHATTER:
            raise SolverError(f"the hybrid model chatters at t = {detail:.9g} s: 50 mode "
                              f"changes without progress (mode {current})")
        raise SolverError(f"more than {max_segments} mode segments by t = {detail:.6g} s")
    transitions = [(0.0, "start", segments[0].mode)]
    for t, kind, vector in zip(tr_t[1:].tolist(), tr_kind[1:].tolist(), tr_modes[1:],
                               strict=True):
        key = vector.tobytes()
        mode = modes.get(key)
        if mode is None:
            mode = modes[key] = mode_of(vector)
        transitions.append((t, hybrid.KINDS[kind] if kind >= 0 else "input", mode))
    return segments, transitions, int(counts[0]), (hybrid.KINDS[last] if last >= 0 else None)


def _layout(full: bool, tyre: bool) -> tuple:
    """The result's columns after ``time_s`` as ``(name, integer?, row)`` of
    :func:`~cvtlab.solvers.compiled_output.grid_table`'s float and integer tables, in the
    order of :func:`cvtlab.solvers.simulate_output.column_names` (only
    :data:`~cvtlab.solvers.simulate_output.SUMMARY_COLUMNS` not ``full``), and the float
    table's rows to allocate; looked up once per layout."""
    key = ("layout", full, tyre)
    found = _KERNELS.get(key)
    if found is None:
        from cvtlab.solvers.simulate_output import SUMMARY_COLUMNS, column_names

        out = load()[2]
        names = column_names(tyre)[1:]  # after time_s
        if not full:
            names = [name for name in SUMMARY_COLUMNS if name in names]
        columns = tuple((name, True, out.FLAGS.index(name)) if name in out.FLAGS
                        else (name, False, out.ROWS.index(name)) for name in names)
        rows = (out.SUMMARY_ROWS if not full else
                out.FULL_TYRE_ROWS if tyre else out.FULL_ROWS)
        found = _KERNELS[key] = (columns, rows)
    return found


#: The output grid's points are cut into this many chunks (of at least
#: :data:`GRID_CHUNK_POINTS` each), on any machine: a chunk's belt tensions start their warm
#: start afresh, so the chunks, and not the threads that run them, set the bits.
GRID_CHUNKS, GRID_CHUNK_POINTS = 4, 256


def grid_chunks(m: int) -> np.ndarray:
    """The chunks' first points and the end ``m`` (:data:`GRID_CHUNKS`; kept by ``m``: not
    to be written to)."""
    key = ("chunks", m)
    found = _KERNELS.get(key)
    if found is None:
        count = max(1, min(GRID_CHUNKS, m // GRID_CHUNK_POINTS))
        found = (np.arange(count + 1, dtype=np.int64) * m) // count
        if len(_KERNELS) < 256:  # a few grid sizes a process
            _KERNELS[key] = found
    return found


def _forked():
    """In a child process made by ``fork``: GNU OpenMP's threads did not come along (numba
    stops a child that uses them), so the grid pass runs on this thread."""
    _KERNELS["forked"] = True


os.register_at_fork(after_in_child=_forked)


def threads_available() -> bool:
    """Whether the grid pass may run on numba's threads: a thread-safe threading layer (GNU
    OpenMP or TBB; the ``workqueue`` fallback is not thread-safe and starts its threads at
    every call) and not in a forked child (:func:`_forked`); looked up once."""
    if _KERNELS.get("forked"):
        return False
    found = _KERNELS.get("threads")
    if found is None:
        import numba

        found = _KERNELS["threads"] = numba.config.THREADING_LAYER != "workqueue" and any(
            _loads(pool) for pool in ("tbbpool", "omppool"))
    return found


def _loads(pool: str) -> bool:
    """Whether numba's threading pool ``pool`` loads (its library is installed)."""
    try:
        importlib.import_module(f"numba.np.ufunc.{pool}")
    except (ImportError, OSError):
        return False
    return True


def default_threads() -> int:
    """The grid pass's threads when none are asked for: the cores this process may run on,
    at most numba's thread count and ``OMP_NUM_THREADS`` (which a Dask worker sets to 1);
    looked up once per process."""
    found = _KERNELS.get("default_threads")
    if found is None:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
            os.cpu_count() or 1)
        limit = os.environ.get("OMP_NUM_THREADS", "")
        if limit.isdigit() and int(limit) > 0:
            cores = min(cores, int(limit))
        import numba

        found = _KERNELS["default_threads"] = max(1, min(cores,
                                                         numba.config.NUMBA_NUM_THREADS))
    return found


def grid_threads(threads, full: bool, m: int) -> int:
    """The threads the grid pass of ``m`` points runs on: ``threads`` (None: by default
    :func:`default_threads` with the full output, one for a summary's, whose grid pass is
    short and whose launches a sweep runs side by side), at most one per chunk
    (:func:`grid_chunks`) and numba's thread count on this thread, one where
    :func:`threads_available` says no."""
    if threads is None:
        threads = default_threads() if full else 1
    threads = min(threads, grid_chunks(m).size - 1)
    if threads == 1 or not threads_available():
        return 1
    import numba

    return min(threads, numba.get_num_threads())  # numba.set_num_threads lowers it


def compiled_table(model: CompiledModel, segments, grid, output="full",
                   threads=None) -> tuple[dict, int]:
    """The compiled twin of :func:`cvtlab.solvers.simulate_output.reference_table`: the
    result's columns on ``grid``, each a row of the tables the kernels on the run's steps
    fill (:func:`~cvtlab.solvers.compiled_output.grid_chunks`: the dense states, the
    auxiliary values, the belt tensions and the derived columns of every grid point; the
    mode flags as integers), the grid's chunks (:func:`grid_chunks`) on
    :func:`grid_threads` threads: the same values on any number; ``output="summary"``: only
    the columns a summary reads, no forces or tensions computed. Returns the columns and
    the threads the pass ran on."""
    full = output == "full"
    columns, rows = _layout(full, model.tyre is not None)
    out = load()[2]
    m = grid.size
    table, flags = np.empty((rows, m)), np.empty((3, m), dtype=int)
    chunks = grid_chunks(m)
    scratch = np.empty((chunks.size - 1, 3, out.SCRATCH))
    used = grid_threads(threads, full, m)
    (out.grid_chunks_threaded if used > 1 else out.grid_chunks)(
        chunks, grid, *segments[0].sol.run, model.data, model._table_constants, table, flags,
        scratch, full)
    if used > 1 and "layer" not in _KERNELS:
        import numba

        # the layer numba chose at its first parallel call: not workqueue after all, or
        # the grid pass stays on one thread from now on
        _KERNELS["layer"] = numba.threading_layer()
        _KERNELS["threads"] = _KERNELS["layer"] != "workqueue"
    floats, integers = list(table), list(flags)  # the rows, as views
    found = {"time_s": grid}
    for name, integer, row in columns:
        found[name] = integers[row] if integer else floats[row]
    return found, used
