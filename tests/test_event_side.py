"""Event location on the far side of a crossing (hybrid loop of cvtlab.solvers.simulate).

Regression: the ``lag`` shift model with a weak belt chattered at t = 0.64 s ("50 mode
changes without progress", event ``unlock``). There the lag model's equilibrium travel jumps
to another root of the force balance, so the locked belt torque (the engine's inertia
through the moving ratio) jumps above the capacity: the ``unlock`` event function is
discontinuous. Brent's method returned the event time on the near side of the jump, where the
stick test still saw the old torque and kept the belt locked; the event fired again at once.
"""

import numpy as np
import pytest
from conftest import baja_before_tyre

import cvtlab
from cvtlab.solvers.integrate import dopri5
from cvtlab.solvers.simulate import past_event


def _jump_event(t_jump):
    def event(t, y):
        return 1.0 if t < t_jump else -1.0

    event.direction = -1
    event.terminal = True
    return event


def test_a_jump_of_the_event_function_is_reported_on_its_far_side():
    """A switching function that jumps from +1 to -1 at t = 0.3 s, located by Brent's
    method a few ulp before the jump (as happened in the lag model): the time must move to
    one where it reads -1 (the dynamics after the event), within 1e-12 s of the jump, with
    the state taken from the dense solution there."""
    event = _jump_event(0.3)
    sol = dopri5(lambda t, y: [1.0], 0.0, 1.0, [0.0], rtol=1e-6, atol=1e-9, events=[event])
    near = 0.3 - 3 * np.spacing(0.3)
    assert event(near, None) == 1.0
    t, y = past_event(event, sol.sol, near, [near])
    assert event(t, y) == -1.0
    assert 0.3 <= t <= 0.3 + 1e-12
    assert y[0] == pytest.approx(t, abs=1e-9)  # y = t on the dense solution
    # already on the far side: unchanged
    assert past_event(event, sol.sol, 0.5, [0.5]) == (0.5, [0.5])


def test_a_continuous_crossing_moves_by_a_few_ulp_at_most():
    def event(t, y):
        return y[0] - 0.25

    event.direction = 1
    sol = dopri5(lambda t, y: [1.0], 0.0, 1.0, [0.0], rtol=1e-8, atol=1e-12, events=[event])
    t_event = float(sol.t[-1])
    t, y = past_event(event, sol.sol, t_event, sol.y[:, -1].tolist())
    assert event(t, y) >= 0.0
    assert abs(t - t_event) <= 1e-14


def test_lag_model_with_a_weak_belt_no_longer_chatters():
    """The issue's call runs to the end; at 0.64 s the upshift demands more torque than the
    belt carries, so after ``unlock`` the belt runs at its capacity (``limit``) or slips, not
    locked again; energy still balances."""
    run = cvtlab.simulate(baja_before_tyre(["belt.friction=0.5"]), "launch",
                          duration=8.0, model_options=cvtlab.ModelOptions(
                              shift_model="lag", shift_time_constant=0.05))
    assert run.success
    assert run.summary["final_time_s"] == pytest.approx(8.0)
    assert run.summary["energy_balance_residual"] < 1e-5
    after_unlock = [tr["mode"] for tr in run.meta["transitions"] if tr["event"] == "unlock"]
    assert after_unlock and all(not mode.startswith("belt lock") for mode in after_unlock)
    # the belt torque never exceeds its capacity by more than the integration tolerance
    torque, capacity = np.abs(run["belt_torque_nm"]), run["primary_capacity_nm"]
    assert np.all(torque <= capacity * (1 + 1e-6) + 1e-9)
