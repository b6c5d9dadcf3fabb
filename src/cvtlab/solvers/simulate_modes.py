"""Hybrid modes of the time-domain model: the initial state, mode decisions and events.

Mixed into :class:`cvtlab.solvers.simulate_model.SimulationModel` (which holds the parameters
and the right-hand side). After every located event the integrator asks :meth:`decide` for
the mode to continue in: the clutch open or closed (dead zone), the belt slipping, locked or
at its capacity limit (Karnopp stick test), the vehicle held at rest on a grade, the sheave
free, on a stop or stuck (helix-friction dead band); :meth:`events` lists the event
functions that end a segment in that mode.
"""

from __future__ import annotations

import math

from cvtlab.errors import SolverError
from cvtlab.solvers.simulate_state import (
    CONTROL,
    DISTANCE,
    FIXED,
    FREE,
    HIGH,
    LIMIT,
    LOCK,
    LOW,
    N_STATES,
    N_STATES_TYRE,
    SHEAVE_SPEED,
    SLIP,
    STATE_NAMES,
    STUCK,
    TRAVEL,
    VEHICLE_SPEED,
    W_E,
    W_S,
    Mode,
)


class ModeLogic:
    """Mode decisions and event functions of :class:`SimulationModel` (a mixin)."""

    def initial_state(self, engine_speed=None, controller=0.0):
        y = [0.0] * (N_STATES if self.tyre is None else N_STATES_TYRE)
        y[W_E] = self.idle_speed if engine_speed is None else float(engine_speed)
        y[TRAVEL] = self.fixed_travel if self.shift_model == "fixed" else self.low
        y[CONTROL] = controller
        if self.governor_index is not None:
            y.append(y[W_E])  # the lagging governor starts settled at the engine's speed
        return y

    def decide(self, t, y, previous=None, event=None):
        """The mode to continue in from state ``y`` at ``t`` (after ``event``), and ``y``
        with its jumps applied (sheave on a stop at rest, locked engine speed = R omega_s)."""
        y = list(y)
        case = self.case_at(t)
        if event in ("low_stop", "high_stop"):
            y[TRAVEL] = self.low if event == "low_stop" else self.high
            y[SHEAVE_SPEED] = 0.0
        if event == "stopped" or y[W_S] < 0.0:
            y[W_S] = 0.0
        direction = previous.direction if previous is not None else 1
        if self.engage_speed is None or event == "engage":
            engaged = True
        elif event == "disengage":
            engaged = False
        elif previous is not None:
            engaged = previous.engaged
        else:
            engaged = y[W_E] >= self.engage_speed
        sheave = self._sheave_candidate(y, previous, event)
        if not engaged and sheave != FIXED:
            y[TRAVEL] = self.low
            sheave = LOW
        if self.sheave_mass > 0.0 and sheave == FREE and y[SHEAVE_SPEED] != 0.0:
            direction = 1 if y[SHEAVE_SPEED] > 0.0 else -1
        tyre = previous.tyre if previous is not None else 0
        mode = None
        for _ in range(4):
            belt, sign, held = self._belt_mode(t, y, sheave, direction, case, event, previous,
                                               engaged, tyre)
            mode = Mode(belt, sign, held, sheave, direction, case, engaged, tyre)
            new_tyre = self._tyre_mode(t, y, mode, event, previous)
            new_sheave, direction = self._sheave_final(t, y, mode, event)
            if new_sheave == sheave and direction == mode.direction and new_tyre == tyre:
                break
            sheave, tyre = new_sheave, new_tyre
            mode = Mode(belt, sign, held, sheave, direction, case, engaged, tyre)
        if mode.belt != SLIP:
            geo = self.pieces.at(y[TRAVEL])
            y[W_E] = geo[1] / geo[0] * y[W_S]
        if mode.sheave != FREE or self.sheave_mass == 0.0:
            y[SHEAVE_SPEED] = 0.0
        if self.tyre is not None and (not mode.tyre or event == "tyre_grip"):
            y[VEHICLE_SPEED] = y[W_S] * self.rw_over_G  # gripping, or leaving zero slip
        return mode, y

    def _tyre_mode(self, t, y, mode, event, previous):
        """Grip (0) or spin (+-1) of a traction-limited tyre: a spinning tyre keeps spinning
        until its slip speed crosses zero (event ``tyre_grip``); there, and while gripping, a
        Karnopp stick test: it grips if the force gripping needs is within the peak traction
        (after a ``tyre_spin`` event only with a clear margin, as the belt's ``unlock``)."""
        if self.tyre is None or mode.held:
            return 0
        current = previous.tyre if previous is not None else 0
        slip = y[W_S] * self.rw_over_G - y[VEHICLE_SPEED]
        if current and event != "tyre_grip" and current * slip > 0.0:
            return current
        probe = self.evaluate(t, y, mode._replace(tyre=0))[1]
        margin = 1e-6 * self.tyre.peak * probe.N_t if event == "tyre_spin" else 0.0
        if probe.tyre_margin > margin:
            return 0
        return 1 if probe.F_t > 0.0 else -1

    def _sheave_candidate(self, y, previous, event):
        if self.shift_model == "fixed":
            return FIXED
        if self.shift_model == "lag":
            return FREE
        if event in ("leave_low", "leave_high", "unstick_up", "unstick_down"):
            return FREE
        s = y[TRAVEL]
        if event == "low_stop" or s <= self.low + self.travel_tolerance:
            y[TRAVEL] = self.low
            return LOW
        if event == "high_stop" or s >= self.high - self.travel_tolerance:
            y[TRAVEL] = self.high
            return HIGH
        if self.sheave_mass > 0.0 and (event == "reverse" or y[SHEAVE_SPEED] == 0.0):
            y[SHEAVE_SPEED] = 0.0
            return STUCK
        if previous is not None and previous.sheave == STUCK and event is not None:
            return STUCK
        return FREE

    def _belt_mode(self, t, y, sheave, direction, case, event, previous, engaged=True,
                   tyre=0):
        ws = y[W_S]
        if not self.belt_slip:
            if ws <= 0.0 and event != "release" and not tyre:
                probe = self.evaluate(t, y, Mode(LOCK, 1, True, sheave, direction, case,
                                                 engaged))[1]
                if probe.R * probe.T_e - probe.T_L0 <= 0.0:
                    return LOCK, 1, True
            return LOCK, 1, False
        if ws <= 0.0 and y[W_E] > 0.0 and event != "release" and not tyre:
            probe = self.evaluate(t, y, Mode(SLIP, 1, True, sheave, direction, case, engaged))[1]
            if probe.R * probe.cap - probe.T_L0 <= 0.0:
                return SLIP, 1, True
        geo = self.pieces.at(y[TRAVEL])
        slip = y[W_E] - geo[1] / geo[0] * y[W_S]
        if event == "relock":
            return LOCK, 1, False
        if event == "slip_out":
            return SLIP, previous.sign, False
        if event == "unlock" or event == "lock" or abs(slip) <= 1e-10 * max(
                abs(y[W_E]), 1.0) or (previous is not None and previous.belt != SLIP):
            probe = self.evaluate(t, y, Mode(LOCK, 1, False, sheave, direction, case, engaged,
                                             tyre))[1]
            # Karnopp stick test (after an unlock event only a clear margin keeps it locked:
            # the event located a torque crossing, or a jump of the demanded torque)
            margin = 1.0 - 1e-6 if event == "unlock" else 1.0
            if abs(probe.tau_b) <= probe.cap * margin:
                return LOCK, 1, False
            sign = 1 if probe.tau_b >= 0.0 else -1
            if sheave == FREE and self.sheave_mass == 0.0:
                # the sheave speed depends on the belt torque: slipping is consistent only if
                # the slip then grows; else the belt stays at zero slip, torque-limited
                slipping = self.evaluate(t, y, Mode(SLIP, sign, False, sheave, direction,
                                                    case, engaged, tyre))[1]
                if sign * slipping.dslip <= 0.0:
                    return LIMIT, sign, False
            return SLIP, sign, False
        return SLIP, (1 if slip > 0.0 else -1), False

    def _sheave_final(self, t, y, mode, event):
        sheave, direction = mode.sheave, mode.direction
        if event in ("leave_low", "unstick_up"):
            return FREE, 1
        if event in ("leave_high", "unstick_down"):
            return FREE, -1
        if sheave in (FREE, FIXED) and not (self.sheave_mass > 0.0 and sheave == FREE
                                            and y[SHEAVE_SPEED] == 0.0):
            return sheave, direction
        aux = self.evaluate(t, y, mode._replace(sheave=STUCK if sheave == FREE else sheave))[1]
        if sheave == LOW:
            if event == "low_stop" or aux.force_up <= 0.0:
                return LOW, 1
            return FREE, 1
        if sheave == HIGH:
            if event == "high_stop" or aux.force_down >= 0.0:
                return HIGH, -1
            return FREE, -1
        # stuck (moving-mass model, s' = 0 inside the travel)
        if aux.force_up > 0.0:
            return FREE, 1
        if aux.force_down < 0.0:
            return FREE, -1
        return STUCK, direction

    def events(self, mode, stop_distance=None):
        """``[(kind, g(aux, y), direction)]`` for a segment in ``mode``."""
        found = []
        if stop_distance is not None:
            found.append(("distance", lambda aux, y: y[DISTANCE] - stop_distance, 1))
        if mode.held:
            if not mode.engaged:
                pass  # an open clutch passes no torque: the "engage" event comes first
            elif mode.belt == SLIP:
                found.append(("release", lambda aux, y: aux.R * aux.cap_signed - aux.T_L0, 1))
            else:
                found.append(("release", lambda aux, y: aux.R * aux.T_e - aux.T_L0, 1))
        else:
            found.append(("stopped", lambda aux, y: aux.ws, -1))
            if mode.belt == SLIP:
                sign = mode.sign
                found.append(("lock", lambda aux, y: sign * aux.slip, -1))
            elif mode.belt == LIMIT:
                sign = mode.sign
                found.append(("relock", lambda aux, y: aux.cap - sign * aux.tau_demand, 1))
                found.append(("slip_out", lambda aux, y: sign * aux.dslip, 1))
            elif self.belt_slip:
                found.append(("unlock", lambda aux, y: aux.cap - abs(aux.tau_b), -1))
        if self.tyre is not None and not mode.held:
            if mode.tyre:
                sigma = mode.tyre
                found.append(("tyre_grip", lambda aux, y: sigma * aux.tyre_slip, -1))
            else:
                found.append(("tyre_spin", lambda aux, y: aux.tyre_margin, -1))
        if not mode.engaged:
            speed = self.engage_speed
            found.append(("engage", lambda aux, y: aux.we - speed, 1))
        elif self.engage_speed is not None and mode.sheave == LOW:
            found.append(("disengage", lambda aux, y: aux.F_av, -1))
        if mode.sheave == FREE and self.shift_model in ("force", "quasi_static"):
            low, high = self.low, self.high
            found.append(("low_stop", lambda aux, y: aux.s - low, -1))
            found.append(("high_stop", lambda aux, y: aux.s - high, 1))
            if self.sheave_mass > 0.0 and self.hysteresis:
                d = mode.direction
                found.append(("reverse", lambda aux, y: d * aux.sd, -1))
        elif mode.sheave == LOW:
            found.append(("leave_low", lambda aux, y: aux.force_up, 1))
        elif mode.sheave == HIGH:
            found.append(("leave_high", lambda aux, y: aux.force_down, -1))
        elif mode.sheave == STUCK:
            found.append(("unstick_up", lambda aux, y: aux.force_up, 1))
            found.append(("unstick_down", lambda aux, y: aux.force_down, -1))
        return found

    def check_finite(self, t, y, mode):
        if not all(math.isfinite(v) for v in y):
            names = [n for n, v in zip(STATE_NAMES[:len(y)], y, strict=True)
                     if not math.isfinite(v)]
            raise SolverError(f"non-finite state ({', '.join(names)}) at t = {t:.6g} s in mode "
                              f"{mode}")
