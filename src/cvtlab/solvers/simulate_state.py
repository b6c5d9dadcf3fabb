"""States, hybrid-mode labels and the records of the time-domain model (plain constants).

Shared by :mod:`cvtlab.solvers.simulate_model` (the right-hand side),
:mod:`cvtlab.solvers.simulate_modes` (mode decisions, events) and
:mod:`cvtlab.solvers.simulate` (the integrator and the result).
"""

from __future__ import annotations

from collections import namedtuple

# state indices
W_E, W_S, TRAVEL, SHEAVE_SPEED, DISTANCE = 0, 1, 2, 3, 4
E_ENGINE, E_ROAD, E_SLIP, E_DRIVELINE, E_SHIFT, CONTROL = 5, 6, 7, 8, 9, 10
#: with a traction-limited tyre only (:attr:`SimulationModel.n_states`)
VEHICLE_SPEED, E_TYRE = 11, 12
N_STATES = 11
N_STATES_TYRE = 13
#: the states some derivative reads: the work and loss integrals only accumulate (no
#: derivative depends on them), so their columns of the Jacobian are zero (a lagging
#: governor's sensed speed, the last state where there is one, is read:
#: :attr:`SimulationModel.active_states`)
ACTIVE_STATES = (W_E, W_S, TRAVEL, SHEAVE_SPEED, DISTANCE, CONTROL)
ACTIVE_STATES_TYRE = ACTIVE_STATES + (VEHICLE_SPEED,)
STATE_NAMES = ("engine_speed", "secondary_speed", "sheave_travel", "sheave_speed", "distance",
               "engine_work", "road_work", "slip_loss", "driveline_loss", "shift_work",
               "controller_integral", "vehicle_speed", "tyre_slip_loss")

#: A massless sheave slower than this (m/s) is at rest: round-off of its rate (1e-17 m/s at a
#: quasi-static balance) must not choose the side of the helix friction's dead band; at rest
#: the required force and the secondary clamp are taken in the mode's direction.
SHEAVE_AT_REST = 1e-12

SLIP, LOCK, LIMIT = "slip", "lock", "limit"
FREE, LOW, HIGH, STUCK, FIXED = "free", "low", "high", "stuck", "fixed"
Mode = namedtuple("Mode", "belt sign held sheave direction case engaged tyre",
                  defaults=(True, 0))
Mode.__doc__ = """Hybrid mode of a segment: belt ``slip``/``lock``, slip sign (+1/-1), vehicle
held at rest, sheave ``free``/``low``/``high``/``stuck``/``fixed``, sheave direction for the
moving-sheave model, load case index, clutch engaged (False: open in its dead zone), driven
tyres gripping (0) or spinning with the sign of their slip (+1: faster than the vehicle, -1)."""

Aux = namedtuple("Aux", "we ws s R v r_p r_s throttle T_e T_L T_L0 F_road F_av cap cap_signed "
                        "tau_b slip sd a F_req F_s force_up force_down tau_demand dslip "
                        "F_t N_t tyre_margin tyre_slip")


class Segment:
    """One hybrid-mode segment of a run: from ``t0`` to ``t1`` in ``mode``, its dense
    solution ``sol`` (called with a time, the states)."""

    __slots__ = ("t0", "t1", "sol", "mode")

    def __init__(self, t0, t1, sol, mode):
        self.t0, self.t1, self.sol, self.mode = t0, t1, sol, mode
