"""cvtlab's Dormand-Prince integrator against scipy.integrate.solve_ivp's RK45 (the same
algorithm): steps, dense output and event location."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cvtlab.solvers.integrate import dopri5


def oscillator(t, y):
    return [y[1], -4.0 * y[0] - 0.1 * y[1]]


def test_same_steps_and_values_as_scipy():
    ours = dopri5(oscillator, 0.0, 10.0, [1.0, 0.0], rtol=1e-6, atol=1e-9)
    theirs = solve_ivp(oscillator, (0.0, 10.0), [1.0, 0.0], method="RK45", rtol=1e-6,
                       atol=1e-9, dense_output=True)
    assert ours.status == 0 and ours.t[-1] == 10.0
    np.testing.assert_allclose(ours.sol.ends, theirs.t[1:], rtol=1e-9)  # same steps, to rounding
    np.testing.assert_allclose(ours.y[:, -1], theirs.y[:, -1], rtol=1e-10, atol=1e-13)
    times = np.linspace(0.0, 10.0, 1001)
    np.testing.assert_allclose(ours.sol(times), theirs.sol(times), rtol=1e-9, atol=1e-12)
    assert ours.nfev == theirs.nfev


def test_a_terminal_event_is_located_as_scipy_does():
    def crossing(t, y):
        return y[0]

    crossing.terminal, crossing.direction = True, -1.0
    ours = dopri5(oscillator, 0.0, 10.0, [1.0, 0.0], rtol=1e-8, atol=1e-10,
                  events=[crossing])
    theirs = solve_ivp(oscillator, (0.0, 10.0), [1.0, 0.0], rtol=1e-8, atol=1e-10,
                       events=crossing)
    assert ours.status == 1 and theirs.status == 1
    assert ours.t_events[0][0] == pytest.approx(theirs.t_events[0][0], abs=1e-13)
    # x'' + 0.1 x' + 4 x = 0 from (1, 0): the first zero of the damped cosine
    wd = math.sqrt(4.0 - 0.05**2)
    exact = (math.pi / 2 + math.atan(0.05 / wd)) / wd
    assert ours.t[-1] == pytest.approx(exact, abs=1e-7)
    assert abs(ours.y[0, -1]) < 1e-12


def test_exponential_to_its_tolerance():
    run = dopri5(lambda t, y: [-y[0]], 0.0, 5.0, [1.0], rtol=1e-10, atol=1e-14)
    assert run.y[0, -1] == pytest.approx(math.exp(-5.0), rel=1e-9)
