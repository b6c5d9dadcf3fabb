"""The compiled path of the time-domain simulation against the reference path.

The compiled path (:mod:`cvtlab.solvers.simulate_compiled`: the right-hand side, DOPRI5
and the output columns as numba kernels) must reproduce the reference (Python) path: the
same modes and events at the same times, the same step sequence (the same number of
right-hand-side calls) and every output column to 1e-6 of the column's scale (max |x|;
they agree to ~1e-14: the right-hand sides and the integrators agree bit for bit, the
columns differ only where the reference computes them vectorised). Where the compiled path
does not cover a run, ``compiled="auto"`` falls back and says why, ``compiled="compiled"``
refuses. Radau (:mod:`cvtlab.solvers.compiled_radau`, against SciPy's) takes SciPy's steps
on stiff test systems, and the reference's port of it does the kernel's arithmetic, so on
the CVT model the two agree as DOPRI5's twins do. Skipped without numba (the optional
``fast`` extra), except the fallback.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import cvtlab
from cvtlab.errors import SetupError
from cvtlab.experiments import Experiment, Step
from cvtlab.model import ModelOptions, build_model
from cvtlab.solvers import simulate_compiled
from cvtlab.solvers.simulate import SolverOptions, simulate
from cvtlab.solvers.simulate_model import SimulationModel

needs_numba = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                 reason="numba is not installed (the optional 'fast' extra): "
                                        "the compiled path is not there to test")
#: a column agrees when max |compiled - reference| <= AGREEMENT * max |reference|
AGREEMENT = 1e-6

EXPERIMENTS = {
    "launch": dict(duration="8 s"), "drag": dict(distance="150 ft"),
    "hill": dict(duration="8 s"), "load_step": dict(step_time="4 s", duration="8 s"),
    "throttle": dict(throttle_table=[(0.0, 0.3), (2.0, 1.0), (5.0, 0.2)], duration="8 s"),
    "cruise": dict(speed="8 m/s", duration="10 s")}
#: peer-reference-b's moving-sheave mass is stiff for RK45 (~10^4 calls per second of run):
#: shorter runs, and RK45 asked for (these hold the DOPRI5 twins; its default, Radau, is
#: held by RADAU_CASES)
PEER = {
    "launch": dict(duration="2 s"), "drag": dict(distance="15 ft"),
    "hill": dict(duration="2 s"), "load_step": dict(step_time="1 s", duration="2 s"),
    "throttle": dict(throttle_table=[(0.0, 0.5), (1.0, 1.0)], duration="2 s"),
    "cruise": dict(speed="3 m/s", duration="2 s")}
CASES = [(example, name) for example in ("baja-gx9-ch440", "thesis-arctic-cat-2004",
                                         "peer-reference-b") for name in EXPERIMENTS]


def _runs(setup, name, arguments, method=None, model_options=None):
    """The same run on both paths (the facade, full output)."""
    return [cvtlab.simulate(setup, name, model_options=model_options,
                            solver_options=SolverOptions(compiled=path, method=method),
                            **arguments) for path in ("reference", "compiled")]


def _assert_same_run(reference, compiled):
    assert reference.statistics["path"] == "reference"
    assert compiled.statistics["path"] == "compiled"
    # the same hybrid modes and events at the same times
    ref, com = reference.meta["transitions"], compiled.meta["transitions"]
    assert [(t["event"], t["mode"]) for t in ref] == [(t["event"], t["mode"]) for t in com]
    np.testing.assert_allclose([t["time_s"] for t in com], [t["time_s"] for t in ref],
                               rtol=1e-12, atol=1e-12)
    # the same steps: DOPRI5's step control saw the same numbers
    assert compiled.statistics["rhs_evaluations"] == reference.statistics["rhs_evaluations"]
    assert list(compiled.columns) == list(reference.columns)  # names and order
    for name, column in reference.columns.items():
        expected = np.asarray(column, float)
        got = np.asarray(compiled.columns[name], float)
        assert got.shape == expected.shape, name
        np.testing.assert_array_equal(np.isnan(got), np.isnan(expected), err_msg=name)
        finite = np.isfinite(expected)
        scale = float(np.max(np.abs(expected[finite]), initial=0.0)) or 1.0
        worst = float(np.max(np.abs(got[finite] - expected[finite]), initial=0.0))
        assert worst <= AGREEMENT * scale, f"{name}: {worst:.3g} of {scale:.3g}"
    for key in ("energy_balance_residual", "final_distance_m", "final_vehicle_speed_mps"):
        assert compiled.summary[key] == pytest.approx(reference.summary[key], rel=1e-6,
                                                      abs=1e-9), key


@needs_numba
@pytest.mark.parametrize("example, name", CASES)
def test_compiled_reproduces_the_reference(example, name):
    peer = example == "peer-reference-b"
    arguments = (PEER if peer else EXPERIMENTS)[name]
    reference, compiled = _runs(cvtlab.example(example), name, arguments,
                                method="RK45" if peer else None)
    _assert_same_run(reference, compiled)
    assert compiled.summary["energy_balance_residual"] < 1e-5
    if name == "drag":
        assert compiled.summary["target_reached"]


@needs_numba
@pytest.mark.parametrize("options", [ModelOptions(shift_model="fixed"),
                                     ModelOptions(belt_slip=False),
                                     ModelOptions(engine_torque=20.0),
                                     ModelOptions(idle_control=False),
                                     ModelOptions(shift_model="quasi_static")])
def test_compiled_model_options(options):
    """The shift models and switches the kernels cover (quasi-static with RK45 asked)."""
    method = "RK45" if options.shift_model == "quasi_static" else None
    _assert_same_run(*_runs(cvtlab.example("baja-gx9-ch440"), "launch", {"duration": "6 s"},
                            method=method, model_options=options))


@needs_numba
def test_compiled_traction_limited_tyre_spins_and_grips_alike():
    setup = cvtlab.example("baja-gx9-ch440", [
        "vehicle.tire_friction=0.7", "vehicle.tire_slip_friction=0.6",
        "vehicle.driven_load_share=0.6", "vehicle.cg_height=20 in", "vehicle.wheelbase=60 in"])
    experiment = Experiment([Step(duration=3.0), Step(duration=1.0, throttle=0.3,
                                                      grade_change="8 %")])
    reference, compiled = (cvtlab.simulate(setup, experiment, solver_options=SolverOptions(
        compiled=path)) for path in ("reference", "compiled"))
    modes = [t["mode"] for t in compiled.meta["transitions"]]
    assert any("tyre spin" in m for m in modes) and "tyre" not in modes[-1]
    _assert_same_run(reference, compiled)
    assert compiled.summary["tire_slip_energy_j"] > 0.0


#: a lagging mechanical governor (one more state) on a rigid tyre and on a spinning one
LAGGING_GOVERNOR = {
    "thesis-arctic-cat-2004": ["engine.governor_band=1500 rpm",
                               "engine.governor_time_constant=0.1 s"],
    "baja-gx9-ch440": ["engine.governor_time_constant=0.2 s"]}


@needs_numba
@pytest.mark.parametrize("example", sorted(LAGGING_GOVERNOR))
def test_compiled_lagging_governor(example):
    setup = cvtlab.example(example, LAGGING_GOVERNOR[example])
    reference, compiled = _runs(setup, "launch", {"duration": "6 s"})
    _assert_same_run(reference, compiled)
    assert compiled.summary["energy_balance_residual"] < 1e-5


@needs_numba
@pytest.mark.parametrize("example", ["baja-gx9-ch440", "peer-reference-b"])
def test_right_hand_side_and_events_agree_bit_for_bit(example):
    """At points of every mode of a run: the same derivatives, auxiliary values and event
    function values from :meth:`SimulationModel.evaluate` and the kernels."""
    from cvtlab.solvers.compiled_integrate import event_value

    built = build_model(cvtlab.example(example))
    experiment = Experiment.launch("2 s")
    run = simulate(built, experiment, SolverOptions(compiled="reference", method="RK45"))
    python = SimulationModel(built, experiment)
    kernel = simulate_compiled.CompiledModel(built, experiment)
    for segment in run._segments:
        _, codes, params, _ = simulate_compiled.event_table(kernel, segment.mode, 10.0)
        events = python.events(segment.mode, 10.0)
        for t in np.linspace(segment.t0, segment.t1, 7):
            y = segment.sol(t).tolist()
            dy_p, aux_p = python.evaluate(t, y, segment.mode)
            dy_k, aux_k = kernel.evaluate(t, y, segment.mode)
            assert list(dy_k) == dy_p
            np.testing.assert_array_equal(np.array(aux_k), np.array(aux_p))
            for (kind, g, _), code, param in zip(events, codes, params, strict=True):
                assert event_value(code, param, np.array(aux_k), np.array(y)) == g(aux_p, y), \
                    kind


def _clamp_variants():
    """Setups whose clamps the examples do not exercise: the creep closure, a two-piece
    helix with helix friction (different levers up and down), sheave friction."""
    import dataclasses

    baja = cvtlab.example("baja-gx9-ch440")
    deg = np.pi / 180.0
    helix = dataclasses.replace(baja.secondary, helix_angle=None, helix_friction=0.08,
                                helix_segments=((40 * deg, 0.006), (33 * deg, None)),
                                helix_transition=0.002)
    return {"creep": baja.replace(belt=dataclasses.replace(baja.belt, thrust_model="creep")),
            "multi-helix": baja.replace(secondary=helix),
            "multi-helix-creep": baja.replace(secondary=helix, belt=dataclasses.replace(
                baja.belt, thrust_model="creep")),
            "sheave-friction": baja.replace(primary=dataclasses.replace(
                baja.primary, sheave_friction=90.0))}


@needs_numba
@pytest.mark.parametrize("variant", ["creep", "multi-helix", "multi-helix-creep",
                                     "sheave-friction"])
def test_right_hand_side_agrees_bit_for_bit_on_every_clamp(variant):
    """The right-hand side with the creep closure, a helix of pieces, helix and sheave
    friction: at points of a run, in its mode and with the sheave free, on either stop or
    stuck and either direction, the same derivatives and auxiliary values from
    :meth:`SimulationModel.evaluate` and the kernel."""
    built = build_model(_clamp_variants()[variant])
    experiment = Experiment.launch("2 s")
    run = simulate(built, experiment, SolverOptions(compiled="reference", method="RK45"))
    python = SimulationModel(built, experiment)
    kernel = simulate_compiled.CompiledModel(built, experiment)
    for segment in run._segments:
        for t in np.linspace(segment.t0, segment.t1, 4):
            y = segment.sol(t).tolist()
            for sheave in ("free", "low", "high", "stuck"):
                for direction in (1, -1):
                    mode = segment.mode._replace(sheave=sheave, direction=direction)
                    dy_p, aux_p = python.evaluate(t, y, mode)
                    dy_k, aux_k = kernel.evaluate(t, y, mode)
                    assert list(dy_k) == dy_p
                    np.testing.assert_array_equal(np.array(aux_k), np.array(aux_p))


@needs_numba
def test_a_second_run_loads_nothing_and_statistics_say_the_path():
    simulate_compiled.load()
    assert simulate_compiled.load_time() is not None
    run = cvtlab.simulate(cvtlab.example("baja-gx9-ch440"), "launch", duration="2 s")
    assert run.statistics["path"] == "compiled" and run.meta["compiled_reason"] is None


def _fallback_cases():
    peer = cvtlab.example("peer-reference-b")
    baja = cvtlab.example("baja-gx9-ch440")
    return [(peer, None, {"method": "BDF"}, "BDF"),
            (baja, ModelOptions(shift_model="lag"), {}, "lag"),
            (baja, ModelOptions(engine_torque=lambda w: 20.0), {}, "callable"),
            (baja, None, {"pieces": "model"}, "pieces"),
            (baja, ModelOptions(shift_model="quasi_static"), {}, "LSODA")]


@pytest.mark.parametrize("case", range(5))
def test_auto_falls_back_where_the_compiled_path_does_not_cover(case):
    setup, options, solver, why = _fallback_cases()[case]
    run = cvtlab.simulate(setup, "launch", duration="1 s", model_options=options,
                          solver_options=SolverOptions(compiled="auto", **solver))
    assert run.success and run.statistics["path"] == "reference"
    assert why in run.meta["compiled_reason"]
    with pytest.raises(SetupError, match=why):
        cvtlab.simulate(setup, "launch", duration="1 s", model_options=options,
                        solver_options=SolverOptions(compiled="compiled", **solver))


def test_without_numba_auto_runs_the_reference(monkeypatch):
    monkeypatch.setattr(simulate_compiled, "available", lambda: False)
    baja = cvtlab.example("baja-gx9-ch440")
    run = cvtlab.simulate(baja, "launch", duration="1 s")
    assert run.statistics["path"] == "reference"
    assert "numba is not installed" in run.meta["compiled_reason"]
    with pytest.raises(SetupError, match="numba"):
        cvtlab.simulate(baja, "launch", duration="1 s",
                        solver_options=SolverOptions(compiled="compiled"))


def test_reference_is_asked_for_by_name():
    run = cvtlab.simulate(cvtlab.example("baja-gx9-ch440"), "launch", duration="1 s",
                          solver_options=SolverOptions(compiled="reference"))
    assert run.statistics["path"] == "reference"
    with pytest.raises(SetupError, match="compiled"):
        SolverOptions(compiled="fastest")


RADAU_CASES = ([("peer-reference-b", name, EXPERIMENTS[name], None) for name in EXPERIMENTS]
               + [("peer-reference-b", "launch", dict(duration="30 s"), None)]
               + [(example, name, EXPERIMENTS[name], "Radau")
                  for example in ("baja-gx9-ch440", "thesis-arctic-cat-2004")
                  for name in ("launch", "drag")])


@needs_numba
@pytest.mark.parametrize("example, name, arguments, method", RADAU_CASES)
def test_compiled_radau_follows_scipys(example, name, arguments, method):
    """The moving-sheave mass (Radau by default) and Radau asked for on the massless sheave:
    the compiled Radau IIA (:mod:`cvtlab.solvers.compiled_radau`) and the reference's port
    (:mod:`cvtlab.solvers.integrate_radau`) do the same arithmetic in the same order, so
    they take the same steps, as DOPRI5's twins do."""
    reference, compiled = _runs(cvtlab.example(example), name, arguments, method=method)
    assert reference.meta["method"] == compiled.meta["method"] == "Radau"
    _assert_same_run(reference, compiled)
    if name == "drag":
        assert compiled.summary["target_reached"]


def _stiff_systems():
    """Robertson's chemical kinetics and a stiff damped oscillator (eigenvalues -1 and
    -1000, forced, and a fast lag) in the kernels' signature (``mode[0]`` picks the system),
    with the event functions ``y[code] - param``."""
    from numba import njit

    @njit
    def rhs(t, y, mode, data, dy, aux, events=True):  # events: as compiled_rhs.evaluate
        k = data[0]
        if mode[0] == 0:
            dy[0] = -k[0] * y[0] + k[2] * y[1] * y[2]
            dy[1] = k[0] * y[0] - k[2] * y[1] * y[2] - k[1] * y[1] ** 2
            dy[2] = k[1] * y[1] ** 2
        else:
            dy[0] = y[1]
            dy[1] = -k[4] * y[0] - k[3] * y[1] + np.sin(t)
            dy[2] = 1000.0 * (np.cos(t) - y[2])

    @njit
    def event(code, param, aux, y):
        return y[code] - param

    k = np.array([0.04, 3e7, 1e4, 1001.0, 1000.0])

    def python(system):
        def fun(t, y):
            if system == 0:
                return [-k[0] * y[0] + k[2] * y[1] * y[2],
                        k[0] * y[0] - k[2] * y[1] * y[2] - k[1] * y[1] ** 2,
                        k[1] * y[1] ** 2]
            return [y[1], -k[4] * y[0] - k[3] * y[1] + np.sin(t), 1000.0 * (np.cos(t) - y[2])]
        return fun

    return rhs, event, (k,), python


@needs_numba
def test_compiled_radau_takes_scipys_steps_on_stiff_systems():
    """The kernel's own code (:func:`compiled_radau.on`) against
    :func:`scipy.integrate.solve_ivp` with ``method="Radau"``: the same numbers of
    right-hand-side calls, Jacobians, LU factorisations and steps, the steps and the event
    to rounding (amplified where the error estimate cancels: ~1e-8 on Robertson), the same
    dense output."""
    solve_ivp = pytest.importorskip("scipy.integrate").solve_ivp
    from cvtlab.solvers import compiled_integrate, compiled_radau

    simulate_compiled.load()
    rhs, event, data, python = _stiff_systems()
    kernel = compiled_radau.on(rhs, event)
    cases = [  # system, span, y0, atol, event (code, level, direction) or None
        (0, (0.0, 1e4), [1.0, 0.0, 0.0], [1e-8, 1e-10, 1e-8], (2, 0.3, 1.0)),
        (1, (0.0, 20.0), [2e-3, 0.0, 0.0], [1e-9, 1e-8, 1e-8], (0, 5e-4, -1.0)),
        (1, (0.0, 2.0), [2e-3, 0.0, 0.0], [1e-9, 1e-8, 1e-8], None)]
    for system, (t0, t1), y0, atol, fires in cases:
        mode = np.array([system], dtype=np.int64)
        codes, params, directions = (np.array([fires[0]], np.int64), np.array([fires[1]]),
                                     np.array([fires[2]])) if fires else (
            np.zeros(0, np.int64), np.zeros(0), np.zeros(0))
        (status, t, y, fired, counts, ends, t_olds, hs, y_olds, Qs,
         _) = kernel(t0, t1, np.array(y0), mode, data, 1e-6, np.array(atol), codes, params,
                     directions)
        events = None
        if fires:
            def g(t, y, code=fires[0], level=fires[1]):
                return y[code] - level

            g.terminal, g.direction = True, fires[2]
            events = [g]
        ref = solve_ivp(python(system), (t0, t1), y0, method="Radau", rtol=1e-6, atol=atol,
                        events=events, dense_output=True)
        assert status == (compiled_integrate.EVENT if fires else compiled_integrate.REACHED)
        assert ref.status == (1 if fires else 0)
        assert list(counts) == [ref.nfev, ref.njev, ref.nlu]
        steps = ref.sol.ts[1:]
        assert ends.size == steps.size
        np.testing.assert_allclose(ends[:-1], steps[:-1], rtol=1e-6)
        np.testing.assert_allclose(t, ref.t[-1], rtol=1e-12)
        np.testing.assert_allclose(y, ref.y[:, -1], rtol=1e-7, atol=1e-12)
        if fires:
            assert fired == 0 and t == pytest.approx(ref.t_events[0][0], rel=1e-9)
        else:
            assert t == t1 and ends[-1] == t1
        # the dense output: Radau's cubic on each step
        dense = simulate_compiled.StepsDense(ends, t_olds, hs, y_olds, Qs)
        times = np.linspace(t0, float(t), 101)
        scale = np.max(np.abs(ref.y), axis=1)[:, None]
        np.testing.assert_allclose(dense(times) / scale, ref.sol(times) / scale, rtol=0.0,
                                   atol=1e-6)
        assert np.allclose(dense(float(times[37])), dense(times)[:, 37], rtol=1e-14,
                           atol=0.0)


@needs_numba
def test_compiled_moving_median_and_grid_output_are_the_reference_ones():
    """The summary's moving median (kernel) gives the very values of
    :func:`cvtlab.metrics.moving_median` (NaN, inf, ties, short windows at the ends and next
    to holes); the grid kernel's states are the segments' own dense output, bit for bit."""
    from cvtlab.metrics import moving_median

    simulate_compiled.load()  # numba imported (the kernels' modules)
    from cvtlab.solvers.compiled_summary import smooth

    rng = np.random.default_rng(7)
    for _ in range(400):
        n = int(rng.integers(1, 70))
        x = np.round(rng.normal(size=n), int(rng.integers(0, 3)))
        x[rng.random(n) < 0.1] = np.nan
        x[rng.random(n) < 0.05] = rng.choice([np.inf, -np.inf])
        half = int(rng.integers(0, 8))
        np.testing.assert_array_equal(smooth(x, half), moving_median(x, half))
    run = cvtlab.simulate(cvtlab.example("baja-gx9-ch440"), "launch", duration="4 s",
                          solver_options=SolverOptions(compiled="compiled"))
    grid = np.asarray(run["time_s"], float)
    distance = np.asarray(run["distance_m"], float)
    from cvtlab.solvers.simulate_result import dense_states
    from cvtlab.solvers.simulate_state import DISTANCE

    np.testing.assert_array_equal(distance, dense_states(run._segments, grid)[0][DISTANCE])


@needs_numba
def test_grid_kernels_travel_interpolation_is_numpys_bit_for_bit():
    """The kinetic energy's flyweight inertia and secondary radius come from one walk of the
    travel grid per point (:func:`~cvtlab.solvers.compiled_output.interp_row`): the very
    values of ``np.interp`` (the reference's ``CvtModel.at``) on and between grid points, at
    and beyond the ends, for NaN, and where the slope is infinite or the table holds a NaN
    (numpy's other-side rule), whichever segment the previous point left it on."""
    simulate_compiled.load()
    from cvtlab.solvers.compiled_output import interp_row

    rng = np.random.default_rng(11)
    for uniform in (True, False):
        n = 41
        travel = (np.linspace(0.0, 0.02, n) if uniform
                  else np.cumsum(rng.uniform(1e-4, 1e-3, n)) - 5e-4)
        values = np.ascontiguousarray(rng.normal(size=(n, 8)))
        values[7, 3], values[20, 3] = np.inf, np.nan
        values[30:32, 3] = np.inf  # inf - inf: NaN both ways, the equal ends' value
        slopes = np.diff(values, axis=0) / np.diff(travel)[:, None]
        x = np.concatenate([travel, travel[[0, -1]] + [-1e-3, 1e-3], [np.nan],
                            rng.uniform(travel[0] - 1e-3, travel[-1] + 1e-3, 300)])
        x = np.concatenate([x, np.sort(x)])
        for col in range(8):
            expected = np.interp(x, travel, values[:, col])
            j, got = 0, np.empty(x.size)
            for i, value in enumerate(x):
                got[i], j = interp_row(value, travel, values, slopes, col, j)
            assert got.tobytes() == expected.tobytes(), (uniform, col)


@needs_numba
def test_creep_closure_is_the_scalar_one_bit_for_bit():
    """The compiled creep closure (which skips the Halley iteration where its result is
    not used: gross slip, no pull) returns exactly what FastPieces' does."""
    from cvtlab.solvers.simulate_pieces import _creep_solve

    creep_solve = simulate_compiled.load()[0].creep_solve
    rng = np.random.default_rng(11)
    for _ in range(2000):
        S, theta, mu = rng.uniform(0.0, 5000.0), rng.uniform(1.5, 4.0), rng.uniform(0.2, 1.5)
        D = float(rng.choice([0.0, rng.uniform(0.0, 4000.0), mu * S * 1.5]))
        assert creep_solve(S, D, theta, mu) == _creep_solve(S, D, theta, mu)


def _kernel_mode_logic(model, stop_distance):
    """The compiled decide and events of ``model`` as Python-callable functions."""
    hybrid = simulate_compiled.load()[4]
    config = simulate_compiled.config_vector(model, stop_distance)
    schedule = np.asarray(model.schedule, float)
    n = model.n_states + (model.governor_index is not None)

    def decide(t, y, previous, event):
        y = np.array(y, float)
        vector = (simulate_compiled.mode_vector(previous) if previous is not None
                  else np.zeros(8, np.int64))
        mode = np.zeros(8, np.int64)
        kind = hybrid.KINDS.index(event) if event is not None else hybrid.NONE
        hybrid.decide(t, y, previous is not None, vector, kind, config, schedule, model.data,
                      mode, np.empty(n), np.empty(hybrid.N_AUX), np.zeros(8, np.int64))
        return simulate_compiled.mode_of(mode), y.tolist()

    def events(mode):
        kinds, codes = np.empty(12, np.int64), np.empty(12, np.int64)
        params, directions = np.empty(12), np.empty(12)
        count = hybrid.events(simulate_compiled.mode_vector(mode), config, kinds, codes,
                              params, directions)
        return ([hybrid.KINDS[k] for k in kinds[:count]], codes[:count], params[:count],
                directions[:count])

    return decide, events


def _outcome(decide, *arguments):
    """``decide(*arguments)``, or the kind of arithmetic error it raises (a state of one
    mode paired with another mode's event can divide by zero: both paths must then fail)."""
    try:
        return decide(*arguments)
    except ArithmeticError as exc:
        return "raises", type(exc).__name__


@needs_numba
@pytest.mark.parametrize("example, options", [
    ("baja-gx9-ch440", None), ("thesis-arctic-cat-2004", None),
    ("peer-reference-b", None), ("baja-gx9-ch440", ModelOptions(belt_slip=False)),
    ("thesis-arctic-cat-2004", ModelOptions(shift_model="fixed"))])
def test_compiled_mode_decisions_and_events_are_the_reference_ones(example, options):
    """The compiled hybrid loop's mode logic (:mod:`cvtlab.solvers.compiled_hybrid`) against
    :class:`~cvtlab.solvers.simulate_modes.ModeLogic` at states of a run, after every event
    kind from every mode the run visits (and with no previous mode): the same mode, the
    same state with its jumps, the same events in the same order."""
    built = build_model(cvtlab.example(example), options)
    experiment = Experiment.launch("3 s")
    run = simulate(built, experiment, SolverOptions(compiled="reference", method="RK45"))
    python = SimulationModel(built, experiment)
    kernel = simulate_compiled.CompiledModel(built, experiment)
    decide, events = _kernel_mode_logic(kernel, 10.0)
    modes = {segment.mode for segment in run._segments}
    checked = 0
    for segment in run._segments:
        for t in np.linspace(segment.t0, segment.t1, 4):
            y = segment.sol(t).tolist()
            assert decide(t, y, None, None) == python.decide(t, y, None, None)
            for previous in modes:
                # after an input breakpoint or any event of the previous mode
                for event in (None, *(kind for kind, _, _ in python.events(previous, 10.0))):
                    assert _outcome(decide, t, y, previous, event) == _outcome(
                        python.decide, t, y, previous, event), (previous, event)
                    checked += 1
    assert checked >= 20
    for mode in modes | {mode._replace(sheave=sheave) for mode in modes
                         for sheave in ("free", "low", "high", "stuck")}:
        names, codes, params, directions = events(mode)
        reference = simulate_compiled.event_table(kernel, mode, 10.0)
        assert names == [kind for kind, _, _ in python.events(mode, 10.0)]
        np.testing.assert_array_equal(codes, reference[1])
        np.testing.assert_array_equal(params, reference[2])
        np.testing.assert_array_equal(directions, reference[3])


@needs_numba
def test_compiled_loop_failures_are_solver_errors():
    """The compiled loop's own limits raise the reference loop's errors, not a traceback
    from the kernel."""
    from cvtlab.errors import SolverError

    built = build_model(cvtlab.example("baja-gx9-ch440"))
    experiment = Experiment.launch("5 s")
    model = simulate_compiled.CompiledModel(built, experiment)
    y0 = model.initial_state()
    with pytest.raises(SolverError, match="more than 2 mode segments"):
        simulate_compiled.compiled_hybrid_loop(model, y0, 5.0, stop_distance=None,
                                               rtol=1e-6, atol=1e-6, max_segments=2)
    # an absolute tolerance no step can meet: both paths fail with a SolverError
    for path in ("reference", "compiled"):
        with pytest.raises(SolverError, match="failed"):
            simulate(built, experiment, SolverOptions(compiled=path, atol=1e-300))


@pytest.mark.parametrize("atol", [-1e-6, 0.0, float("nan"), "1e-6", [1e-6, float("inf")], True])
def test_absolute_tolerances_are_checked(atol):
    with pytest.raises(SetupError, match="absolute tolerances"):
        SolverOptions(atol=atol)


@needs_numba
def test_warm_started_creep_closure_agrees_with_the_cold_one():
    """The output tensions' creep closure, its Halley iteration started from a guess (the
    previous grid points' exponent), returns the cold one's (u, diff, alpha) to rounding,
    from near and far guesses alike, and the exponent it converged to."""
    rhs = simulate_compiled.load()[0]
    rng = np.random.default_rng(12)
    for _ in range(3000):
        S, theta, mu = rng.uniform(0.0, 5000.0), rng.uniform(1.5, 4.0), rng.uniform(0.2, 1.5)
        D = float(rng.choice([0.0, rng.uniform(0.0, 4000.0), mu * S * 1.5,
                              mu * S * rng.uniform(0.0, 1e-3), mu * S * rng.uniform(0.9, 1.0)]))
        cold = rhs.creep_solve(S, D, theta, mu)
        x = cold[2] * mu
        for guess in (-1.0, x, x * (1.0 + rng.normal(0.0, 1e-3)), x * rng.uniform(0.0, 3.0),
                      rng.uniform(0.0, 2.0 * mu * theta), 0.0):
            *warm, exponent = rhs.creep_solve_from(S, D, theta, mu, guess)
            np.testing.assert_allclose(warm, cold, rtol=1e-12, atol=0.0)
            if mu * S < D or D == 0.0:
                assert exponent == -1.0
            else:
                assert exponent == pytest.approx(x, rel=1e-12)


def _same(a, b):
    """Summary values alike: floats to 1e-9 relative (NaN with NaN), the rest equal."""
    if isinstance(a, float) and isinstance(b, float):
        return (np.isnan(a) and np.isnan(b)) or a == pytest.approx(b, rel=1e-9, abs=1e-12)
    if isinstance(a, list | tuple):
        return type(a) is type(b) and len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


#: the summary on both paths: the three examples, peer-reference-b with RK45 and shorter
SUMMARY_CASES = [("baja-gx9-ch440", "launch", dict(duration="30 s"), None),
                 ("baja-gx9-ch440", "drag", dict(distance="150 ft"), None),
                 ("baja-gx9-ch440", "cruise", dict(speed="8 m/s", duration="10 s"), None),
                 ("thesis-arctic-cat-2004", "launch", dict(duration="30 s"), None),
                 ("thesis-arctic-cat-2004", "load_step",
                  dict(step_time="4 s", duration="8 s"), None),
                 ("peer-reference-b", "launch", dict(duration="3 s"), "RK45")]


@needs_numba
@pytest.mark.parametrize("example, name, arguments, method", SUMMARY_CASES)
def test_compiled_summary_is_the_reference_summary_key_by_key(example, name, arguments,
                                                               method):
    """The compiled path's summary (its kernels: the launch metrics, the column scan, the
    root search of the speed marks) has the reference path's keys, in its order, and its
    values (to 1e-9; they agree to rounding)."""
    reference, compiled = _runs(cvtlab.example(example), name, arguments, method=method)
    ref, com = dict(reference.summary), dict(compiled.summary)
    ref.pop("wall_time_s", None)
    com.pop("wall_time_s", None)
    assert list(com) == list(ref)
    for key, value in ref.items():
        assert _same(com[key], value), (key, com[key], value)


@needs_numba
def test_compiled_launch_metrics_are_run_metrics_bit_for_bit():
    """:func:`cvtlab.metrics.launch_metrics` with the kernel gives :func:`run_metrics`' own
    values (NaN holes, negative times, a governed speed, unreached thresholds, no
    smoothing), bit for bit; its pieces are numpy's (pairwise sum, moving median)."""
    from cvtlab.metrics import LAUNCH_KEYS, launch_metrics, moving_median, run_metrics

    kernels = simulate_compiled.CompiledModel.summary_kernels(None)
    rng = np.random.default_rng(5)
    for n in (*range(1, 300), 1000, 3001, 20000):
        x = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, size=n)
        assert kernels.pairwise_sum(x, 0, n) == np.sum(x)
    for _ in range(300):
        n = int(rng.integers(1, 300))
        x = [np.round(rng.normal(size=n), 1), np.cumsum(rng.normal(size=n)),
             np.sin(np.linspace(0.0, rng.uniform(1, 60), n))][int(rng.integers(0, 3))]
        if rng.random() < 0.3:
            x[rng.random(n) < 0.05] = np.nan
        half = int(rng.integers(0, 12))
        np.testing.assert_array_equal(kernels.smooth(x, half), moving_median(x, half))
    run = cvtlab.simulate(cvtlab.example("baja-gx9-ch440"), "launch", duration="8 s",
                          solver_options=SolverOptions(compiled="compiled"))
    columns = {name: np.asarray(run[name], float)
               for name in ("time_s", "engine_speed_rpm", "wheel_speed_rpm")}
    holed = {name: values.copy() for name, values in columns.items()}
    for name in ("engine_speed_rpm", "wheel_speed_rpm"):
        holed[name][rng.random(holed[name].size) < 0.03] = np.nan
    shifted = dict(columns, time_s=columns["time_s"] - 0.5)
    options = [dict(reduction=8.32, ratio_range=(3.9, 0.9), governed_speed_rpm=3600),
               dict(reduction=8.32, shift_band=(1.2, 2.5)),
               dict(reduction=7.0, ratio_range=(3.9, 0.9), governed_speed_rpm=2000,
                    smooth_s=0),
               dict(reduction=8.32, ratio_range=(3.9, 0.9), move_threshold_rpm=1e6)]
    for trace in (columns, holed, shifted):
        for option in options:
            expected = run_metrics(trace, **option)
            found = launch_metrics(trace, kernel=kernels.launch_metrics, **option)
            assert list(found) == list(LAUNCH_KEYS)
            for key in LAUNCH_KEYS:
                assert _same(found[key], expected[key]) and (
                    found[key] == expected[key] or np.isnan(expected[key])), key


@needs_numba
def test_compiled_column_scan_is_the_reference_one():
    """The summary's column scan (maxima, first samples at the speed marks, the largest
    slip speed where clamped), kernel against numpy: never clamped, locked, NaN, unreached
    marks."""
    from cvtlab.solvers.simulate_output import _SPEED_LEVELS, column_scan

    kernels = simulate_compiled.CompiledModel.summary_kernels(None)
    rng = np.random.default_rng(2)
    for _ in range(300):
        n = int(rng.integers(1, 200))
        v = np.cumsum(rng.uniform(-0.5, 1.0, n)) * rng.uniform(0.1, 1.0)
        rpm, slip = rng.uniform(1000, 4000, n), rng.normal(size=n)
        capacity = rng.choice([-1.0, 0.0, 5.0], n)
        locked = rng.integers(0, 2, n)
        for x in (v, rpm, slip):
            if rng.random() < 0.1:
                x[int(rng.integers(0, n))] = np.nan
        expected = column_scan(v, rpm, capacity, slip, locked, _SPEED_LEVELS)
        found = kernels.column_scan(v, rpm, capacity, slip, locked, _SPEED_LEVELS)
        np.testing.assert_array_equal(found[:3], expected[:3])
        assert found[3].tolist() == expected[3]


@needs_numba
@pytest.mark.parametrize("example", ["baja-gx9-ch440", "thesis-arctic-cat-2004",
                                     "peer-reference-b"])
def test_compiled_radau_factors_the_states_the_model_calls_active(example):
    """The compiled Radau's active states (the block it factors; the Jacobian's other
    columns are zero) are :attr:`SimulationModel.active_states`, with and without a tyre
    or a lagging governor."""
    radau = simulate_compiled.load()[3]
    for options in (None, ModelOptions(belt_slip=False)):
        model = simulate_compiled.CompiledModel(build_model(cvtlab.example(example), options),
                                                Experiment.launch("1 s"))
        assert tuple(radau.active_states(model.data, model.n_states)) == tuple(
            model.active_states)


@pytest.mark.parametrize("output", ["x", "", None, True])
def test_the_output_option_is_checked(output):
    with pytest.raises(SetupError, match="'full' or 'summary'"):
        SolverOptions(output=output)


@needs_numba
@pytest.mark.parametrize("example, method", [("baja-gx9-ch440", "RK45"),
                                             ("peer-reference-b", "Radau")])
def test_a_repeated_run_enters_its_compiled_kernels_without_typing(example, method,
                                                                    monkeypatch):
    # A kernel called from Python with arguments that miss its compiled signatures (a bool
    # where the signature holds a literal) re-enters numba's typing on every call: a 30 s
    # launch then took 75 ms, not 2 ms. After a first run, no entry point may compile again.
    from numba.core.registry import CPUDispatcher

    built = build_model(cvtlab.example(example))
    options = SolverOptions(compiled="compiled", method=method)
    simulate(built, Experiment.launch("2 s"), options)

    def refuse(self, *args, **kwargs):
        raise AssertionError(f"{self.py_func.__qualname__} typed its arguments again")

    monkeypatch.setattr(CPUDispatcher, "_compile_for_args", refuse)
    run = simulate(built, Experiment.launch("2 s"), options)
    assert run.success and run.statistics["path"] == "compiled"
    # a summary-only run enters the same grid kernel (its output flag a bool, its tables of
    # the same types), without typing either
    summary = simulate(built, Experiment.launch("2 s"),
                       SolverOptions(compiled="compiled", method=method, output="summary"))
    assert summary.summary["final_distance_m"] == run.summary["final_distance_m"]
