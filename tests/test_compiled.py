"""The compiled path of the time-domain simulation against the reference path.

The compiled path (:mod:`cvtlab.solvers.simulate_compiled`: the right-hand side, DOPRI5
and the output columns as numba kernels) must reproduce the reference (Python) path: the
same modes and events at the same times, the same step sequence (the same number of
right-hand-side calls) and every output column to 1e-6 of the column's scale (max |x|;
they agree to ~1e-14: the right-hand sides and the integrators agree bit for bit, the
columns differ only where the reference computes them vectorised). Where the compiled path
does not cover a run, ``compiled="auto"`` falls back and says why, ``compiled="compiled"``
refuses. Skipped without numba (the optional ``fast`` extra), except the fallback.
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
#: shorter runs, and RK45 asked for (its default is Radau, which only the reference has)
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
    assert set(compiled.columns) == set(reference.columns)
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


@needs_numba
def test_a_second_run_loads_nothing_and_statistics_say_the_path():
    simulate_compiled.load()
    assert simulate_compiled.load_time() is not None
    run = cvtlab.simulate(cvtlab.example("baja-gx9-ch440"), "launch", duration="2 s")
    assert run.statistics["path"] == "compiled" and run.meta["compiled_reason"] is None


def _fallback_cases():
    peer = cvtlab.example("peer-reference-b")
    baja = cvtlab.example("baja-gx9-ch440")
    return [(peer, None, {}, "Radau"),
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


@needs_numba
def test_compiled_moving_median_and_grid_output_are_the_reference_ones():
    """The summary's moving median (kernel) gives the very values of
    :func:`cvtlab.metrics.moving_median` (NaN, inf, ties, short windows at the ends and next
    to holes); the grid kernel's states are the segments' own dense output, bit for bit."""
    from cvtlab.metrics import moving_median

    kernels = simulate_compiled.load()[2]
    rng = np.random.default_rng(7)
    for _ in range(400):
        n = int(rng.integers(1, 70))
        x = np.round(rng.normal(size=n), int(rng.integers(0, 3)))
        x[rng.random(n) < 0.1] = np.nan
        x[rng.random(n) < 0.05] = rng.choice([np.inf, -np.inf])
        half = int(rng.integers(0, 8))
        np.testing.assert_array_equal(kernels.moving_median(x, half), moving_median(x, half))
    run = cvtlab.simulate(cvtlab.example("baja-gx9-ch440"), "launch", duration="4 s",
                          solver_options=SolverOptions(compiled="compiled"))
    grid = np.asarray(run["time_s"], float)
    distance = np.asarray(run["distance_m"], float)
    from cvtlab.solvers.simulate_result import dense_states
    from cvtlab.solvers.simulate_state import DISTANCE

    np.testing.assert_array_equal(distance, dense_states(run._segments, grid)[0][DISTANCE])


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
