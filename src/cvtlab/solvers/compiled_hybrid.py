"""The compiled hybrid loop of the time-domain model (numba; the optional ``fast`` extra).

A twin of :func:`cvtlab.solvers.simulate.hybrid_loop` and of the mode logic it calls
(:class:`cvtlab.solvers.simulate_modes.ModeLogic`: ``decide`` with its belt, tyre and
sheave decisions, ``events``): the same tests in the same order on the compiled right-hand
side, so that one kernel call runs a whole experiment: decide the mode, integrate it to its
first event or the next input breakpoint (:func:`cvtlab.solvers.compiled_integrate.segment`,
DOPRI5, or :func:`cvtlab.solvers.compiled_radau.segment`), decide again. The segments'
dense output comes back as one set of step arrays with each segment's offsets, the
transitions as times, event kinds (:data:`KINDS`) and mode vectors (the layout of
:func:`cvtlab.solvers.simulate_compiled.mode_vector`). ``tests/test_compiled.py`` holds it
to the reference path: the same modes, events and event times, the same right-hand-side
count.

Only :mod:`cvtlab.solvers.simulate_compiled` imports this module (it imports numba).
"""

from __future__ import annotations

import math

import numpy as np
from numba import literally, njit, types
from numba.extending import overload

from cvtlab.solvers import compiled_integrate, compiled_radau
from cvtlab.solvers.compiled_rhs import (
    A_CAP,
    A_DOWN,
    A_DSLIP,
    A_FT,
    A_MARGIN,
    A_NT,
    A_R,
    A_TAU,
    A_TE,
    A_TL0,
    A_UP,
    BELT_LIMIT_CODE,
    BELT_LOCK_CODE,
    BELT_SLIP_CODE,
    N_AUX,
    SHEAVE_FIXED,
    SHEAVE_FREE,
    SHEAVE_HIGH,
    SHEAVE_LOW,
    SHEAVE_STUCK,
    evaluate,
    geometry,
)

#: The event kinds of :meth:`SimulationModel.events` by number (-1: none, an input
#: breakpoint or the end).
KINDS = ("distance", "stopped", "release", "lock", "relock", "slip_out", "unlock",
         "tyre_grip", "tyre_spin", "engage", "disengage", "low_stop", "high_stop", "reverse",
         "leave_low", "leave_high", "unstick_up", "unstick_down")
(DISTANCE, STOPPED, RELEASE, LOCK_EVENT, RELOCK, SLIP_OUT, UNLOCK, TYRE_GRIP, TYRE_SPIN,
 ENGAGE, DISENGAGE, LOW_STOP, HIGH_STOP, REVERSE, LEAVE_LOW, LEAVE_HIGH, UNSTICK_UP,
 UNSTICK_DOWN) = range(len(KINDS))
NONE = -1
_CODE = compiled_integrate.EVENT_CODES
# the kind's function code in compiled_integrate.event_value (release: below)
_CODES = np.array([_CODE.get(kind, -1) for kind in KINDS], np.int64)
#: The shift models (``ModelOptions.shift_model``) by number in :data:`CONFIG`.
SHIFT_MODELS = ("force", "quasi_static", "lag", "fixed")
FORCE, QUASI_STATIC, LAG, FIXED_MODEL = range(4)
# the configuration vector (pack_config)
(C_LOW, C_HIGH, C_TOLERANCE, C_SHEAVE_MASS, C_BELT_SLIP, C_HAS_ENGAGE, C_ENGAGE,
 C_SHIFT_MODEL, C_HYSTERESIS, C_TYRE, C_TYRE_PEAK, C_RW_OVER_G, C_HAS_STOP, C_STOP,
 N_CONFIG) = range(15)
# the state vector's indices (simulate_state)
W_E, W_S, TRAVEL, SHEAVE_SPEED, DISTANCE_STATE, VEHICLE_SPEED = 0, 1, 2, 3, 4, 11
# status of a run: as a segment's (REACHED: ended at its duration or distance), plus
CHATTER, TOO_MANY_SEGMENTS, NOT_FINITE = -3, -4, -5
# the belt, sheave and tyre fields of a mode vector
BELT, SIGN, HELD, SHEAVE, DIRECTION, CASE, ENGAGED, TYRE = range(8)


@njit(cache=True)
def _probe(t, y, mode, data, dy, aux, belt, sign, held, sheave, direction, tyre, probe):
    """The auxiliary values of ``y`` in ``mode`` with the fields given replaced (the mode
    decisions' probes, :meth:`ModeLogic.evaluate` of ``Mode(...)``) into ``aux``."""
    probe[:] = mode
    probe[BELT], probe[SIGN], probe[HELD], probe[SHEAVE] = belt, sign, held, sheave
    probe[DIRECTION], probe[TYRE] = direction, tyre
    evaluate(t, y, probe, data, dy, aux)


@njit(cache=True)
def _sheave_candidate(y, has_previous, previous, event, config):
    """``ModeLogic._sheave_candidate`` (``y``'s travel and sheave speed set on a stop)."""
    shift_model = int(config[C_SHIFT_MODEL])
    if shift_model == FIXED_MODEL:
        return SHEAVE_FIXED
    if shift_model == LAG:
        return SHEAVE_FREE
    if event == LEAVE_LOW or event == LEAVE_HIGH or event == UNSTICK_UP or \
            event == UNSTICK_DOWN:
        return SHEAVE_FREE
    s = y[TRAVEL]
    if event == LOW_STOP or s <= config[C_LOW] + config[C_TOLERANCE]:
        y[TRAVEL] = config[C_LOW]
        return SHEAVE_LOW
    if event == HIGH_STOP or s >= config[C_HIGH] - config[C_TOLERANCE]:
        y[TRAVEL] = config[C_HIGH]
        return SHEAVE_HIGH
    if config[C_SHEAVE_MASS] > 0.0 and (event == REVERSE or y[SHEAVE_SPEED] == 0.0):
        y[SHEAVE_SPEED] = 0.0
        return SHEAVE_STUCK
    if has_previous and previous[SHEAVE] == SHEAVE_STUCK and event != NONE:
        return SHEAVE_STUCK
    return SHEAVE_FREE


@njit(cache=True)
def _belt_mode(t, y, mode, event, has_previous, previous, config, data, dy, aux, probe):
    """``ModeLogic._belt_mode``: ``(belt, sign, held)`` for ``mode``'s sheave, direction,
    case, engagement and tyre."""
    sheave, direction, tyre = mode[SHEAVE], mode[DIRECTION], mode[TYRE]
    ws = y[W_S]
    if config[C_BELT_SLIP] == 0.0:
        if ws <= 0.0 and event != RELEASE and tyre == 0:
            _probe(t, y, mode, data, dy, aux, BELT_LOCK_CODE, 1, 1, sheave, direction, 0,
                   probe)
            if aux[A_R] * aux[A_TE] - aux[A_TL0] <= 0.0:
                return BELT_LOCK_CODE, 1, 1
        return BELT_LOCK_CODE, 1, 0
    if ws <= 0.0 and y[W_E] > 0.0 and event != RELEASE and tyre == 0:
        _probe(t, y, mode, data, dy, aux, BELT_SLIP_CODE, 1, 1, sheave, direction, 0, probe)
        if aux[A_R] * aux[A_CAP] - aux[A_TL0] <= 0.0:
            return BELT_SLIP_CODE, 1, 1
    par, travel, values, slopes = data[0], data[1], data[2], data[3]
    geo = geometry(y[TRAVEL], par, travel, values, slopes)
    slip = y[W_E] - geo[1] / geo[0] * y[W_S]
    if event == RELOCK:
        return BELT_LOCK_CODE, 1, 0
    if event == SLIP_OUT:
        return BELT_SLIP_CODE, previous[SIGN], 0
    if event == UNLOCK or event == LOCK_EVENT or abs(slip) <= 1e-10 * max(
            abs(y[W_E]), 1.0) or (has_previous and previous[BELT] != BELT_SLIP_CODE):
        _probe(t, y, mode, data, dy, aux, BELT_LOCK_CODE, 1, 0, sheave, direction, tyre,
               probe)
        # Karnopp stick test (after an unlock event only with a clear margin)
        margin = 1.0 - 1e-6 if event == UNLOCK else 1.0
        if abs(aux[A_TAU]) <= aux[A_CAP] * margin:
            return BELT_LOCK_CODE, 1, 0
        sign = 1 if aux[A_TAU] >= 0.0 else -1
        if sheave == SHEAVE_FREE and config[C_SHEAVE_MASS] == 0.0:
            _probe(t, y, mode, data, dy, aux, BELT_SLIP_CODE, sign, 0, sheave, direction,
                   tyre, probe)
            if sign * aux[A_DSLIP] <= 0.0:
                return BELT_LIMIT_CODE, sign, 0
        return BELT_SLIP_CODE, sign, 0
    return BELT_SLIP_CODE, (1 if slip > 0.0 else -1), 0


@njit(cache=True)
def _tyre_mode(t, y, mode, event, has_previous, previous, config, data, dy, aux, probe):
    """``ModeLogic._tyre_mode``: grip (0) or spin (+-1) of a traction-limited tyre."""
    if config[C_TYRE] == 0.0 or mode[HELD] != 0:
        return 0
    current = previous[TYRE] if has_previous else 0
    slip = y[W_S] * config[C_RW_OVER_G] - y[VEHICLE_SPEED]
    if current != 0 and event != TYRE_GRIP and current * slip > 0.0:
        return current
    _probe(t, y, mode, data, dy, aux, mode[BELT], mode[SIGN], mode[HELD], mode[SHEAVE],
           mode[DIRECTION], 0, probe)
    margin = 1e-6 * config[C_TYRE_PEAK] * aux[A_NT] if event == TYRE_SPIN else 0.0
    if aux[A_MARGIN] > margin:
        return 0
    return 1 if aux[A_FT] > 0.0 else -1


@njit(cache=True)
def _sheave_final(t, y, mode, event, config, data, dy, aux, probe):
    """``ModeLogic._sheave_final``: ``(sheave, direction)`` after the stop and stick tests."""
    sheave, direction = mode[SHEAVE], mode[DIRECTION]
    if event == LEAVE_LOW or event == UNSTICK_UP:
        return SHEAVE_FREE, 1
    if event == LEAVE_HIGH or event == UNSTICK_DOWN:
        return SHEAVE_FREE, -1
    if (sheave == SHEAVE_FREE or sheave == SHEAVE_FIXED) and not (
            config[C_SHEAVE_MASS] > 0.0 and sheave == SHEAVE_FREE and y[SHEAVE_SPEED] == 0.0):
        return sheave, direction
    _probe(t, y, mode, data, dy, aux, mode[BELT], mode[SIGN], mode[HELD],
           SHEAVE_STUCK if sheave == SHEAVE_FREE else sheave, direction, mode[TYRE], probe)
    if sheave == SHEAVE_LOW:
        if event == LOW_STOP or aux[A_UP] <= 0.0:
            return SHEAVE_LOW, 1
        return SHEAVE_FREE, 1
    if sheave == SHEAVE_HIGH:
        if event == HIGH_STOP or aux[A_DOWN] >= 0.0:
            return SHEAVE_HIGH, -1
        return SHEAVE_FREE, -1
    if aux[A_UP] > 0.0:
        return SHEAVE_FREE, 1
    if aux[A_DOWN] < 0.0:
        return SHEAVE_FREE, -1
    return SHEAVE_STUCK, direction


@njit(cache=True)
def decide(t, y, has_previous, previous, event, config, schedule, data, mode, dy, aux, probe):
    """``ModeLogic.decide``: the mode to continue in from ``y`` at ``t`` (after ``event``)
    into ``mode``, with ``y``'s jumps applied in place."""
    case = max(np.searchsorted(schedule, t, side="right") - 1, 0)
    if event == LOW_STOP or event == HIGH_STOP:
        y[TRAVEL] = config[C_LOW] if event == LOW_STOP else config[C_HIGH]
        y[SHEAVE_SPEED] = 0.0
    if event == STOPPED or y[W_S] < 0.0:
        y[W_S] = 0.0
    direction = previous[DIRECTION] if has_previous else 1
    if config[C_HAS_ENGAGE] == 0.0 or event == ENGAGE:
        engaged = 1
    elif event == DISENGAGE:
        engaged = 0
    elif has_previous:
        engaged = previous[ENGAGED]
    else:
        engaged = 1 if y[W_E] >= config[C_ENGAGE] else 0
    sheave = _sheave_candidate(y, has_previous, previous, event, config)
    if engaged == 0 and sheave != SHEAVE_FIXED:
        y[TRAVEL] = config[C_LOW]
        sheave = SHEAVE_LOW
    if config[C_SHEAVE_MASS] > 0.0 and sheave == SHEAVE_FREE and y[SHEAVE_SPEED] != 0.0:
        direction = 1 if y[SHEAVE_SPEED] > 0.0 else -1
    tyre = previous[TYRE] if has_previous else 0
    mode[CASE], mode[ENGAGED] = case, engaged
    for _ in range(4):
        mode[SHEAVE], mode[DIRECTION], mode[TYRE] = sheave, direction, tyre
        belt, sign, held = _belt_mode(t, y, mode, event, has_previous, previous, config,
                                      data, dy, aux, probe)
        mode[BELT], mode[SIGN], mode[HELD] = belt, sign, held
        new_tyre = _tyre_mode(t, y, mode, event, has_previous, previous, config, data, dy,
                              aux, probe)
        new_sheave, direction = _sheave_final(t, y, mode, event, config, data, dy, aux,
                                              probe)
        if new_sheave == sheave and direction == mode[DIRECTION] and new_tyre == tyre:
            break
        sheave, tyre = new_sheave, new_tyre
        mode[SHEAVE], mode[DIRECTION], mode[TYRE] = sheave, direction, tyre
    if mode[BELT] != BELT_SLIP_CODE:
        par, travel, values, slopes = data[0], data[1], data[2], data[3]
        geo = geometry(y[TRAVEL], par, travel, values, slopes)
        y[W_E] = geo[1] / geo[0] * y[W_S]
    if mode[SHEAVE] != SHEAVE_FREE or config[C_SHEAVE_MASS] == 0.0:
        y[SHEAVE_SPEED] = 0.0
    if config[C_TYRE] != 0.0 and (mode[TYRE] == 0 or event == TYRE_GRIP):
        y[VEHICLE_SPEED] = y[W_S] * config[C_RW_OVER_G]


@njit(cache=True)
def events(mode, config, kinds, codes, params, directions):
    """``ModeLogic.events`` of ``mode`` in its order, as kinds, the codes and parameters of
    :func:`cvtlab.solvers.compiled_integrate.event_value` and directions (the layout of
    :func:`cvtlab.solvers.simulate_compiled.event_table`); returns their number."""
    n = 0
    held, belt, sheave = mode[HELD] != 0, mode[BELT], mode[SHEAVE]
    if config[C_HAS_STOP] != 0.0:
        kinds[n], params[n], directions[n] = DISTANCE, config[C_STOP], 1.0
        n += 1
    if held:
        if mode[ENGAGED] != 0:
            kinds[n], directions[n] = RELEASE, 1.0
            codes[n] = 2 if belt == BELT_SLIP_CODE else 3  # release_slip, release_lock
            params[n] = 0.0
            n += 1
    else:
        kinds[n], params[n], directions[n] = STOPPED, 0.0, -1.0
        n += 1
        if belt == BELT_SLIP_CODE:
            kinds[n], params[n], directions[n] = LOCK_EVENT, mode[SIGN], -1.0
            n += 1
        elif belt == BELT_LIMIT_CODE:
            kinds[n], params[n], directions[n] = RELOCK, mode[SIGN], 1.0
            kinds[n + 1], params[n + 1], directions[n + 1] = SLIP_OUT, mode[SIGN], 1.0
            n += 2
        elif config[C_BELT_SLIP] != 0.0:
            kinds[n], params[n], directions[n] = UNLOCK, 0.0, -1.0
            n += 1
    if config[C_TYRE] != 0.0 and not held:
        if mode[TYRE] != 0:
            kinds[n], params[n], directions[n] = TYRE_GRIP, mode[TYRE], -1.0
        else:
            kinds[n], params[n], directions[n] = TYRE_SPIN, 0.0, -1.0
        n += 1
    if mode[ENGAGED] == 0:
        kinds[n], params[n], directions[n] = ENGAGE, config[C_ENGAGE], 1.0
        n += 1
    elif config[C_HAS_ENGAGE] != 0.0 and sheave == SHEAVE_LOW:
        kinds[n], params[n], directions[n] = DISENGAGE, 0.0, -1.0
        n += 1
    shift_model = int(config[C_SHIFT_MODEL])
    if sheave == SHEAVE_FREE and (shift_model == FORCE or shift_model == QUASI_STATIC):
        kinds[n], params[n], directions[n] = LOW_STOP, config[C_LOW], -1.0
        kinds[n + 1], params[n + 1], directions[n + 1] = HIGH_STOP, config[C_HIGH], 1.0
        n += 2
        if config[C_SHEAVE_MASS] > 0.0 and config[C_HYSTERESIS] != 0.0:
            kinds[n], params[n], directions[n] = REVERSE, mode[DIRECTION], -1.0
            n += 1
    elif sheave == SHEAVE_LOW:
        kinds[n], params[n], directions[n] = LEAVE_LOW, 0.0, 1.0
        n += 1
    elif sheave == SHEAVE_HIGH:
        kinds[n], params[n], directions[n] = LEAVE_HIGH, 0.0, -1.0
        n += 1
    elif sheave == SHEAVE_STUCK:
        kinds[n], params[n], directions[n] = UNSTICK_UP, 0.0, 1.0
        kinds[n + 1], params[n + 1], directions[n + 1] = UNSTICK_DOWN, 0.0, -1.0
        n += 2
    for k in range(n):
        if kinds[k] != RELEASE:
            codes[k] = _CODES[kinds[k]]
    return n


@njit(cache=True)
def _rk45(t0, t_bound, y0, mode, data, rtol, atol, codes, params, directions):
    """DOPRI5's segment with its count as Radau's ``(calls, 0, 0)``."""
    (status, t, y, k, nfev, ends, t_olds, hs, y_olds, Qs,
     detail) = compiled_integrate.segment(t0, t_bound, y0, mode, data, rtol, atol, codes,
                                          params, directions)
    counts = np.zeros(3, np.int64)
    counts[0] = nfev
    return status, t, y, k, counts, ends, t_olds, hs, y_olds, Qs, detail


def integrate_segment(radau, t0, t_bound, y0, mode, data, rtol, atol, codes, params,
                      directions):
    """One segment on Radau (``radau`` True) or DOPRI5, chosen when the loop compiles (its
    ``radau`` a literal): only that integrator is compiled into it."""
    segment = compiled_radau.segment if radau else _rk45
    return segment(t0, t_bound, y0, mode, data, rtol, atol, codes, params, directions)


@overload(integrate_segment)
def _integrate_segment(radau, t0, t_bound, y0, mode, data, rtol, atol, codes, params,
                       directions):
    if not isinstance(radau, types.BooleanLiteral):
        return None
    segment = compiled_radau.segment if radau.literal_value else _rk45

    def implementation(radau, t0, t_bound, y0, mode, data, rtol, atol, codes, params,
                       directions):
        return segment(t0, t_bound, y0, mode, data, rtol, atol, codes, params, directions)

    return implementation


@njit(cache=True)
def run(radau, y0, duration, breakpoints, config, schedule, data, rtol, atol, max_segments):
    """The hybrid loop of :func:`cvtlab.solvers.simulate.hybrid_loop` on Radau IIA
    (``radau`` True) or DOPRI5: ``(status, detail, last event, t, y, counts, segment
    times, segment modes, each segment's first step, the steps' ends, t_olds, hs, y_olds,
    Qs, transition times, kinds, modes)``. ``radau`` is taken as a literal, so each
    integrator's loop is compiled (and cached) apart: an RK45 run never compiles Radau.
    Called from Python through :func:`run_dopri5` or :func:`run_radau`, whose constant
    argument is that literal (a call from Python with a bool would miss the compiled
    literal signature and re-enter numba's typing on every call)."""
    literally(radau)
    n = y0.size
    y = y0.copy()
    mode, previous, probe = np.zeros(8, np.int64), np.zeros(8, np.int64), np.zeros(8, np.int64)
    dy, aux = np.empty(n), np.empty(N_AUX)
    decide(0.0, y, False, previous, NONE, config, schedule, data, mode, dy, aux, probe)
    kinds, codes = np.empty(12, np.int64), np.empty(12, np.int64)
    params, directions = np.empty(12), np.empty(12)
    # the segments: start, end, mode, first step; their steps; the transitions
    room, steps_room = 16, 256
    seg_t, seg_modes = np.empty((room, 2)), np.empty((room, 8), np.int64)
    seg_first = np.zeros(room + 1, np.int64)
    ends, t_olds, hs = np.empty(steps_room), np.empty(steps_room), np.empty(steps_room)
    y_olds, Qs = np.empty((steps_room, n)), np.empty((steps_room, n, 4))
    tr_t, tr_kind, tr_modes = np.empty(room), np.empty(room, np.int64), np.empty(
        (room, 8), np.int64)
    tr_t[0], tr_kind[0] = 0.0, NONE
    tr_modes[0] = mode
    n_tr, n_seg, n_steps = 1, 0, 0
    counts = np.zeros(3, np.int64)
    t, stalls, last = 0.0, 0, NONE
    status, detail = 0, 0.0
    while True:
        t_end = duration
        for b in breakpoints:
            if b > t * (1 + 1e-14) + 1e-14:
                t_end = b
                break
        n_events = events(mode, config, kinds, codes, params, directions)
        (status, t_new, y_new, k, count, s_ends, s_olds, s_hs, s_yolds, s_Qs,
         detail) = integrate_segment(radau, t, t_end, y, mode, data, rtol, atol,
                                     codes[:n_events], params[:n_events],
                                     directions[:n_events])
        counts += count
        if n_seg == seg_t.shape[0]:
            seg_t = np.concatenate((seg_t, np.empty_like(seg_t)))
            seg_modes = np.concatenate((seg_modes, np.empty_like(seg_modes)))
            seg_first = np.concatenate((seg_first, np.zeros(seg_first.size, np.int64)))
        m = s_ends.size
        if n_steps + m > ends.size or s_Qs.shape[2] != Qs.shape[2]:
            size = max(2 * ends.size, n_steps + m)
            width = s_Qs.shape[2]
            e2, o2, h2 = np.empty(size), np.empty(size), np.empty(size)
            y2, q2 = np.empty((size, n)), np.empty((size, n, width))
            e2[:n_steps], o2[:n_steps], h2[:n_steps] = ends[:n_steps], t_olds[:n_steps], \
                hs[:n_steps]
            y2[:n_steps] = y_olds[:n_steps]
            if width == Qs.shape[2]:
                q2[:n_steps] = Qs[:n_steps]
            ends, t_olds, hs, y_olds, Qs = e2, o2, h2, y2, q2
        ends[n_steps:n_steps + m], t_olds[n_steps:n_steps + m] = s_ends, s_olds
        hs[n_steps:n_steps + m] = s_hs
        y_olds[n_steps:n_steps + m], Qs[n_steps:n_steps + m] = s_yolds, s_Qs
        n_steps += m
        seg_t[n_seg, 0], seg_t[n_seg, 1] = t, t_new
        seg_modes[n_seg] = mode
        n_seg += 1
        seg_first[n_seg] = n_steps
        event = kinds[k] if status == compiled_integrate.EVENT else NONE
        if status < 0:  # the step size fell too low, or an event's root was not found
            last = kinds[k] if k >= 0 else NONE
            break
        finite = True
        for i in range(n):
            if not math.isfinite(y_new[i]):
                finite = False
        if not finite:
            status = NOT_FINITE
            break
        stalls = stalls + 1 if t_new - t <= 1e-12 * max(1.0, t) else 0
        if stalls > 50:
            status, detail = CHATTER, t_new
            break
        if n_seg > max_segments:
            status, detail = TOO_MANY_SEGMENTS, t_new
            break
        t = t_new
        last = event
        if event == DISTANCE or (event == NONE and t_end >= duration):
            status = compiled_integrate.REACHED
            break
        previous[:] = mode
        y[:] = y_new
        decide(t, y, True, previous, event, config, schedule, data, mode, dy, aux, probe)
        changed = False
        for i in range(8):
            if mode[i] != previous[i]:
                changed = True
        if event != NONE or changed:
            if n_tr == tr_t.size:
                tr_t = np.concatenate((tr_t, np.empty_like(tr_t)))
                tr_kind = np.concatenate((tr_kind, np.empty_like(tr_kind)))
                tr_modes = np.concatenate((tr_modes, np.empty_like(tr_modes)))
            tr_t[n_tr], tr_kind[n_tr] = t, event
            tr_modes[n_tr] = mode
            n_tr += 1
    return (status, detail, last, t_new, y_new, counts, seg_t[:n_seg], seg_modes[:n_seg],
            seg_first[:n_seg + 1], ends[:n_steps], t_olds[:n_steps], hs[:n_steps],
            y_olds[:n_steps], Qs[:n_steps], tr_t[:n_tr], tr_kind[:n_tr], tr_modes[:n_tr])


@njit(cache=True)
def run_dopri5(y0, duration, breakpoints, config, schedule, data, rtol, atol, max_segments):
    """:func:`run` on DOPRI5."""
    return run(False, y0, duration, breakpoints, config, schedule, data, rtol, atol,
               max_segments)


@njit(cache=True)
def run_radau(y0, duration, breakpoints, config, schedule, data, rtol, atol, max_segments):
    """:func:`run` on Radau IIA."""
    return run(True, y0, duration, breakpoints, config, schedule, data, rtol, atol,
               max_segments)
