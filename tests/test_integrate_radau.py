"""cvtlab's Radau IIA integrator against scipy.integrate.solve_ivp's Radau (the same
algorithm): steps, counts, dense output, events, the Jacobian; and the time-domain model
run on it against the same model run on SciPy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.integrate._ivp.common import num_jac

import cvtlab
from cvtlab.solvers.integrate_radau import numerical_jacobian, radau5


def robertson(t, y):
    """Robertson's chemical kinetics (Hairer & Wanner II, IV.1): the classic stiff test."""
    return [-0.04 * y[0] + 1e4 * y[1] * y[2],
            0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] ** 2,
            3e7 * y[1] ** 2]


def stiff_oscillator(t, y):
    """x'' + 101 x' + 1e4 x = 0: a damped oscillator (eigenvalues -50.5 +- 86.3i), followed
    while it rings down (beyond ~0.25 s its size is the tolerance's and the steps follow
    rounding)."""
    return [y[1], -1e4 * y[0] - 101.0 * y[1]]


@pytest.mark.parametrize("fun, y0, t_end", [(robertson, [1.0, 0.0, 0.0], 100.0),
                                           (stiff_oscillator, [1.0, 0.0], 0.25)])
def test_same_steps_counts_and_values_as_scipy(fun, y0, t_end):
    ours = radau5(fun, 0.0, t_end, y0, rtol=1e-6, atol=1e-9)
    theirs = solve_ivp(fun, (0.0, t_end), y0, method="Radau", rtol=1e-6, atol=1e-9,
                       dense_output=True)
    assert ours.status == 0 and ours.t[-1] == t_end
    # the same steps, to rounding: the error estimate subtracts nearly equal numbers, and
    # where it cancels a last-bit difference of the linear algebra (LAPACK's recursive LU
    # and BLAS triangular solves against the compiled kernel's row-by-row ones, which this
    # port follows) becomes part of the next step. On Robertson's kinetics the steps agree
    # to 1.2e-8 up to the 22nd, which moves by 1.3e-6 and pulls the rest by 1.5e-7.
    assert len(ours.sol.ends) == theirs.t.size - 1
    np.testing.assert_allclose(ours.sol.ends, theirs.t[1:], rtol=3e-6)
    assert (ours.nfev, ours.njev) == (theirs.nfev, theirs.njev)
    np.testing.assert_allclose(ours.y[:, -1], theirs.y[:, -1], rtol=1e-9, atol=1e-14)
    times = np.linspace(0.0, t_end, 1001)
    np.testing.assert_allclose(ours.sol(times), theirs.sol(times), rtol=1e-7, atol=1e-11)
    # a float gives the states at that time, as an array of times does
    np.testing.assert_allclose(ours.sol(0.5 * t_end), ours.sol(np.array([0.5 * t_end]))[:, 0])


def test_robertson_conserves_mass_and_reaches_the_known_state():
    # y1 + y2 + y3 = 1 is an invariant of the reaction; at t = 40 the reference solution
    # (Hairer & Wanner II, IV.1, Table 1.1 / E. Hairer's RADAU5 at tol 1e-10) has
    # y1 = 0.7158, y3 = 0.2842 to four digits
    run = radau5(robertson, 0.0, 40.0, [1.0, 0.0, 0.0], rtol=1e-8, atol=1e-12)
    times = np.linspace(0.0, 40.0, 401)
    assert np.max(np.abs(run.sol(times).sum(axis=0) - 1.0)) < 1e-9
    assert run.y[0, -1] == pytest.approx(0.7158, abs=1e-4)
    assert run.y[2, -1] == pytest.approx(0.2842, abs=1e-4)


def test_the_stiff_oscillator_matches_its_closed_form():
    # x'' + 101 x' + 1e4 x = 0, x(0) = 1, x'(0) = 0: roots -50.5 +- i sqrt(1e4 - 50.5^2)
    run = radau5(stiff_oscillator, 0.0, 0.2, [1.0, 0.0], rtol=1e-9, atol=1e-12)
    damping, frequency = 50.5, math.sqrt(1e4 - 50.5 ** 2)
    t = 0.2
    exact = math.exp(-damping * t) * (math.cos(frequency * t)
                                      + damping / frequency * math.sin(frequency * t))
    assert run.y[0, -1] == pytest.approx(exact, abs=1e-9)


def test_a_terminal_event_is_located_as_scipy_does():
    def crossing(t, y):
        return y[0] - 0.8

    crossing.terminal, crossing.direction = True, -1.0
    ours = radau5(robertson, 0.0, 100.0, [1.0, 0.0, 0.0], rtol=1e-8, atol=1e-12,
                  events=[crossing])
    theirs = solve_ivp(robertson, (0.0, 100.0), [1.0, 0.0, 0.0], method="Radau",
                       rtol=1e-8, atol=1e-12, events=crossing)
    assert ours.status == 1 and theirs.status == 1
    assert ours.t_events[0][0] == pytest.approx(theirs.t_events[0][0], rel=1e-9)
    assert ours.y[0, -1] == pytest.approx(0.8, abs=1e-9)
    assert 4.0 < ours.t[-1] < 40.0  # y1 passes 0.9055 at t = 4 and 0.7158 at 40


def test_the_jacobian_is_scipys_and_inactive_columns_are_skipped():
    def vectorised(t, states):
        return np.column_stack([robertson(t, states[:, i]) for i in range(states.shape[1])])

    y = np.array([0.9, 1e-5, 0.1])
    f = np.asarray(robertson(0.0, y))
    atol = np.full(3, 1e-9)
    theirs, their_factor = num_jac(vectorised, 0.0, y, f, atol, None)
    ours, our_factor, calls = numerical_jacobian(
        lambda t, s: np.asarray(robertson(t, s)), 0.0, y, f, atol, None)
    np.testing.assert_array_equal(ours, theirs)
    np.testing.assert_array_equal(our_factor, their_factor)
    assert calls == 3
    # y3 appears in no derivative of this augmented system (an integral of y2): skipping
    # its column gives the same matrix with one call fewer
    def augmented(t, s):
        return np.array(robertson(t, s[:3]) + [s[1]])

    y4 = np.append(y, 2.0)
    f4 = augmented(0.0, y4)
    full, _, full_calls = numerical_jacobian(augmented, 0.0, y4, f4, np.full(4, 1e-9), None)
    skipped, _, skipped_calls = numerical_jacobian(augmented, 0.0, y4, f4,
                                                   np.full(4, 1e-9), None, (0, 1, 2))
    np.testing.assert_array_equal(full, skipped)
    assert skipped_calls < full_calls


@pytest.mark.parametrize("name", ["peer-reference-b", "baja-gx9-ch440"])
def test_the_models_accumulators_are_read_by_no_derivative(name):
    # the Jacobian skips the work and loss integrals: perturbing them at points of every
    # mode of a launch must change no derivative
    from cvtlab.experiments import Experiment
    from cvtlab.model import build_model
    from cvtlab.solvers.simulate import SolverOptions, simulate
    from cvtlab.solvers.simulate_model import SimulationModel

    built = build_model(cvtlab.example(name))
    experiment = Experiment.launch("6 s")
    run = simulate(built, experiment, SolverOptions(compiled="reference"))
    model = SimulationModel(built, experiment)
    passive = sorted(set(range(model.n_states)) - set(model.active_states))
    assert passive  # the five work integrals at least
    for segment in run._segments:
        for t in np.linspace(segment.t0, segment.t1, 4).tolist():
            y = segment.sol(t).tolist()
            base = model.evaluate(t, y, segment.mode)[0]
            for index in passive:
                shifted = list(y)
                shifted[index] += 123.0
                assert model.evaluate(t, shifted, segment.mode)[0] == base, (index, t)


@pytest.mark.parametrize("name, method", [("peer-reference-b", None),
                                          ("thesis-arctic-cat-2004", "Radau")])
def test_a_launch_on_cvtlabs_radau_agrees_with_scipys(name, method):
    setup = cvtlab.example(name)
    runs = {integrator: cvtlab.simulate(setup, "launch", duration=30.0,
                                        solver_options=cvtlab.SolverOptions(
                                            compiled="reference", integrator=integrator,
                                            method=method))
            for integrator in ("cvtlab", "scipy")}
    ours, theirs = runs["cvtlab"], runs["scipy"]
    assert [t["mode"] for t in ours.meta["transitions"]] == [
        t["mode"] for t in theirs.meta["transitions"]]
    # the same modes at the same times, to the integration's tolerance (rtol 1e-6)
    for a, b in zip(ours.meta["transitions"], theirs.meta["transitions"], strict=True):
        assert a["time_s"] == pytest.approx(b["time_s"], rel=1e-5, abs=1e-6)
    for key in ("engine_speed_rpm", "vehicle_speed_mps", "distance_m", "cvt_ratio"):
        scale = np.max(np.abs(theirs.columns[key]))
        assert np.max(np.abs(ours.columns[key] - theirs.columns[key])) < 1e-4 * scale, key
    assert ours.summary["final_distance_m"] == pytest.approx(
        theirs.summary["final_distance_m"], rel=1e-6)
