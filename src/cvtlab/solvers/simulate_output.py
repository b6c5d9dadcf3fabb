"""The output of a time-domain run: columns on the output grid, the summary, the steps.

Columns come from the dense solution of every segment (:func:`assemble`); the summary's
metrics are those of :func:`cvtlab.metrics.run_metrics`, the one definition for runs and
logs (its launch and held-shift part, :func:`cvtlab.metrics.launch_metrics`);
:func:`step_summaries` reports what each step of the experiment asked for (the line of a
drag race, a held speed, the backshift after a load step). On the compiled path the model
hands the summary its kernels (``summary_kernels``, :mod:`cvtlab.solvers.compiled_summary`:
the launch metrics, the column scan, the speed marks' root search, the engagement speed),
which give the reference's values bit for bit (``tests/test_compiled.py``).
"""

from __future__ import annotations

import bisect
import math
from time import perf_counter

import numpy as np

from cvtlab.constants import MPH, RPM
from cvtlab.errors import warn
from cvtlab.metrics import launch_metrics
from cvtlab.numerics import brent
from cvtlab.solvers.simulate_result import SimulationResult, dense_states
from cvtlab.solvers.simulate_state import (
    DISTANCE,
    E_DRIVELINE,
    E_ENGINE,
    E_ROAD,
    E_SHIFT,
    E_SLIP,
    E_TYRE,
    FREE,
    HIGH,
    LOCK,
    LOW,
    SLIP,
    TRAVEL,
    VEHICLE_SPEED,
    W_E,
    W_S,
)

#: Vehicle speeds (m/s) of the ``time_to_X_mps_s`` summary keys (always present; None where
#: not reached) and further ones reported where reached.
SPEED_MARKS = (5.0, 10.0, 15.0)
EXTRA_SPEED_MARKS = (20.0, 25.0, 30.0)
_SPEED_LEVELS = np.array(SPEED_MARKS + EXTRA_SPEED_MARKS)
#: Times (s) of the ``distance_at_T_s_m`` summary keys.
TIME_MARKS = (1.0, 2.0, 5.0, 10.0)
#: A held speed counts as held when the mean error over the step's last quarter is within
#: this share of it.
CRUISE_TOLERANCE = 0.02
#: Below this vehicle speed (m/s) a run has not got going (or has not rolled back).
STANDSTILL = 0.1


def _mode_label(mode):
    held = " held" if mode.held else ""
    sign = "" if mode.belt == LOCK else ("+" if mode.sign > 0 else "-")
    tyre = f", tyre spin{'+' if mode.tyre > 0 else '-'}" if mode.tyre else ""
    return f"belt {mode.belt}{sign}{held}, sheave {mode.sheave}{tyre}"


def aux_columns(model, segments, grid, states, index) -> dict:
    """The auxiliary values on the output grid, segment by segment: vectorised
    (:func:`cvtlab.solvers.simulate_columns.segment_aux`) where it can be, else point by
    point through the model's own right-hand side."""
    from cvtlab.solvers.simulate_columns import NAMES, segment_aux

    cols = {n: np.empty(grid.size) for n in (*NAMES, "locked", "held", "spinning")}
    for k in np.unique(index):
        sel = np.flatnonzero(index == k)
        mode = segments[k].mode
        found = segment_aux(model, grid[sel], states[:, sel], mode)
        if found is None:
            rows = [model.evaluate(t, y, mode)[1] for t, y in
                    zip(grid[sel].tolist(), states[:, sel].T.tolist(), strict=True)]
            found = {n: np.array([getattr(row, n) for row in rows]) for n in NAMES}
        for name in NAMES:
            cols[name][sel] = found[name]
        cols["locked"][sel] = mode.belt != SLIP
        cols["held"][sel] = mode.held
        cols["spinning"][sel] = mode.tyre != 0
    return cols


def tyre_columns(cols, states, v) -> dict:
    """The traction-limited tyre's columns: the tread's slip speed over the ground (wheel
    rolling speed minus vehicle speed), the traction force it passes and the normal load
    on the driven wheels, the spinning flag, its slip loss (power and energy)."""
    slip = cols["tyre_slip"]
    return {"tire_slip_speed_mps": slip,
            "tire_traction_n": cols["F_t"],
            "tire_normal_load_n": cols["N_t"],
            "tire_traction_coefficient": cols["F_t"] / np.where(cols["N_t"] > 0.0, cols["N_t"],
                                                                np.nan),
            "tire_spinning": cols["spinning"].astype(int),
            "wheel_surface_speed_mps": v + slip,
            "tire_slip_loss_kw": cols["F_t"] * slip / 1e3,
            "tire_slip_loss_j": states[E_TYRE]}


def reference_columns(model, segments, grid, tensions=True):
    """``(states, cols, tight, slack)`` on the output ``grid``: the dense states, the
    auxiliary values (:func:`aux_columns`) and the belt's tight and slack tensions (creep
    theory at the secondary clamp, :meth:`CvtModel.belt_state`; None without
    ``tensions``, which no summary reads)."""
    states, index = dense_states(segments, grid)
    cols = aux_columns(model, segments, grid, states, index)
    if not tensions:
        return states, cols, None, None
    belt = model.model.belt_state(np.abs(cols["tau_b"]), cols["we"], cols["s"])
    return states, cols, belt.tight_tension, belt.slack_tension


#: The result's columns in their order (:func:`column_names`): every run's, the
#: traction-limited tyre's (:func:`tyre_columns`), the belt's tensions. The compiled path
#: lays its table out by these (:mod:`cvtlab.solvers.simulate_compiled`).
BASE_COLUMNS = ("time_s", "engine_speed_rpm", "secondary_speed_rpm", "wheel_speed_rpm",
                "vehicle_speed_mps", "vehicle_speed_kmh", "distance_m", "cvt_ratio",
                "sheave_travel_mm", "sheave_speed_mm_s", "slip_speed_mps", "belt_locked",
                "vehicle_held", "throttle", "engine_torque_nm", "belt_torque_nm",
                "primary_capacity_nm", "primary_clamp_n", "primary_required_clamp_n",
                "secondary_clamp_n", "road_load_n", "engine_power_kw", "ground_power_kw",
                "slip_loss_kw", "engine_work_j", "kinetic_energy_j", "road_work_j",
                "slip_loss_j", "driveline_loss_j", "shift_work_j")
TYRE_COLUMNS = ("tire_slip_speed_mps", "tire_traction_n", "tire_normal_load_n",
                "tire_traction_coefficient", "tire_spinning", "wheel_surface_speed_mps",
                "tire_slip_loss_kw", "tire_slip_loss_j")
BELT_COLUMNS = ("belt_pull_n", "belt_tight_tension_n", "belt_slack_tension_n")


def column_names(tyre: bool) -> tuple:
    """The names of a run's columns, in their order (with a traction-limited ``tyre``, its
    columns too)."""
    return BASE_COLUMNS + (TYRE_COLUMNS if tyre else ()) + BELT_COLUMNS


#: The columns of a summary-only run (``SolverOptions(output="summary")``): those its
#: summary reads, and the energies; with a traction-limited tyre also the tyre's flag and
#: slip loss.
SUMMARY_COLUMNS = ("time_s", "engine_speed_rpm", "secondary_speed_rpm", "wheel_speed_rpm",
                   "vehicle_speed_mps", "vehicle_speed_kmh", "distance_m", "cvt_ratio",
                   "sheave_travel_mm", "slip_speed_mps", "belt_locked", "vehicle_held",
                   "throttle", "primary_capacity_nm", "primary_clamp_n", "engine_work_j",
                   "road_work_j", "slip_loss_j", "driveline_loss_j", "shift_work_j",
                   "tire_spinning", "tire_slip_loss_j")


def derive_columns(model, grid, states, cols, tight, slack) -> dict:
    """The result's columns (in the order of :func:`column_names`) from the dense states,
    the auxiliary values and the belt tensions on ``grid``."""
    cvt = model.model
    jfw = cvt.at(cvt.flyweight_inertia, cols["s"])
    r_s = cvt.at(cvt.secondary_radius, cols["s"])
    we, ws, R, v = cols["we"], cols["ws"], cols["R"], cols["v"]
    if model.tyre is None:
        ke = 0.5 * ((model.J0 + jfw) * we**2 + (model.Jv + model.belt_mass * r_s**2) * ws**2)
    else:
        ke = 0.5 * ((model.J0 + jfw) * we**2 + (model.J_rot + model.belt_mass * r_s**2)
                    * ws**2 + model.vehicle_mass * v**2)
    slip_speed = cols["r_p"] * cols["slip"]
    slip_power = cols["tau_b"] * cols["slip"] * (1.0 - cols["locked"])
    eta = model.built.efficiency
    columns = {
        "time_s": grid,
        "engine_speed_rpm": we / RPM,
        "secondary_speed_rpm": ws / RPM,
        "wheel_speed_rpm": ws / model.reduction / RPM,
        "vehicle_speed_mps": v,
        "vehicle_speed_kmh": v * 3.6,
        "distance_m": states[DISTANCE],
        "cvt_ratio": R,
        "sheave_travel_mm": cols["s"] * 1e3,
        "sheave_speed_mm_s": cols["sd"] * 1e3,
        "slip_speed_mps": slip_speed,
        "belt_locked": cols["locked"].astype(int),
        "vehicle_held": cols["held"].astype(int),
        "throttle": cols["throttle"],
        "engine_torque_nm": cols["T_e"],
        "belt_torque_nm": cols["tau_b"],
        "primary_capacity_nm": cols["cap"],
        "primary_clamp_n": np.maximum(cols["F_av"], 0.0),
        "primary_required_clamp_n": cols["F_req"],
        "secondary_clamp_n": cols["F_s"],
        "road_load_n": cols["F_road"],
        "engine_power_kw": cols["T_e"] * we / 1e3,
        "ground_power_kw": R * cols["tau_b"] * ws * eta / 1e3,
        "slip_loss_kw": slip_power / 1e3,
        "engine_work_j": states[E_ENGINE],
        "kinetic_energy_j": ke,
        "road_work_j": states[E_ROAD],
        "slip_loss_j": states[E_SLIP],
        "driveline_loss_j": states[E_DRIVELINE],
        "shift_work_j": states[E_SHIFT],
    }
    if model.tyre is not None:
        columns.update(tyre_columns(cols, states, v))
    # belt tensions: the pull T1 - T2 = tau_b / r_p exactly; their level and split from
    # creep theory at the secondary clamp (physics.cvt.CvtModel.belt_state)
    columns.update(belt_pull_n=cols["tau_b"] / cols["r_p"], belt_tight_tension_n=tight,
                   belt_slack_tension_n=slack)
    return columns


def summary_only(columns: dict) -> dict:
    """The :data:`SUMMARY_COLUMNS` of ``columns`` there are, in that order."""
    return {name: columns[name] for name in SUMMARY_COLUMNS if name in columns}


def reference_table(model, segments, grid, output="full") -> dict:
    """The result's columns on ``grid`` (:func:`reference_columns`,
    :func:`derive_columns`; only :data:`SUMMARY_COLUMNS` for ``output="summary"``)."""
    full = output != "summary"
    columns = derive_columns(model, grid, *reference_columns(model, segments, grid, full))
    return columns if full else summary_only(columns)


def assemble(model, segments, transitions, output_step, last_event, table=None,
             output="full"):
    """The :class:`SimulationResult` of an integrated run: the output grid's columns from
    the dense solution (``table(model, segments, grid, output)``, default
    :func:`reference_table`; the compiled path has its own) and the summary."""

    t_final = segments[-1].t1
    grid = np.arange(0.0, t_final + 1e-12, output_step)
    if t_final - grid[-1] > 1e-9 * max(1.0, t_final):
        grid = np.append(grid, t_final)
    tabled = perf_counter()
    columns = (table or reference_table)(model, segments, grid, output)
    result = SimulationResult(columns)
    summarised = perf_counter()
    result.meta["columns_time_s"] = summarised - tabled
    result.summary.update(_summary(model, segments, transitions, result, last_event))
    result.summary.update(step_summaries(model, result, last_event))
    _report(result, model, last_event)
    result.meta["summary_time_s"] = perf_counter() - summarised
    result.meta["transitions"] = [
        {"time_s": t, "event": e, "mode": _mode_label(m)} for t, e, m in transitions]
    return result


def _first_crossing(segments, times, i, level, component, scale=1.0, starts=None,
                    kernels=None):
    """First time the dense ``component`` (x ``scale``) reaches ``level``, or None (``i``:
    the first grid sample at or above it, -1 none): by Brent's method on the dense output
    between the grid samples that bracket it (with ``kernels``, the compiled path's
    :func:`~cvtlab.solvers.compiled_summary.crossing_root` where the bracket lies in one
    compiled segment and it has an answer; ``starts``: the segments' start times)."""
    if i < 0:
        return None
    if i == 0:
        return float(times[0])
    lo, hi = float(times[i - 1]), float(times[i])
    starts = [seg.t0 for seg in segments] if starts is None else starts
    if kernels is not None:
        k = max(bisect.bisect_right(starts, lo) - 1, 0)
        sol = segments[k].sol
        if (k == max(bisect.bisect_right(starts, hi) - 1, 0)
                and getattr(sol, "Qs", None) is not None):
            found = kernels.crossing_root(sol.ends, sol.t_olds, sol.hs, sol.y_olds, sol.Qs,
                                          component, scale, level, lo, hi, 1e-9)
            if found == found:
                return found

    def f(t):
        k = max(bisect.bisect_right(starts, t) - 1, 0)
        return float(segments[k].sol(t)[component]) * scale - level

    if f(lo) >= 0.0:
        return lo
    if f(hi) < 0.0:
        return hi
    return brent(f, lo, hi, xtol=1e-9)


def column_scan(v, rpm, capacity, slip_speed, locked, levels):
    """The summary's scans of the columns: ``(max v, max rpm, max |slip speed| of the
    slipping belt where it is clamped (0 if never clamped), [the first sample with v >= each
    of the increasing levels, -1 none])`` (NaN propagates to the maxima, as numpy's). The
    compiled path has a kernel of the same values
    (:func:`cvtlab.solvers.compiled_summary.column_scan`)."""
    v_max = float(v.max())
    firsts = []
    for level in levels:
        i = int(np.argmax(v >= level)) if v_max >= level or v_max != v_max else 0
        firsts.append(i if v[i] >= level else -1)
    clamped = capacity > 0
    slip = np.abs(slip_speed) * (locked == 0)
    return (v_max, float(rpm.max()), float(slip[clamped].max()) if clamped.any() else 0.0,
            firsts)


def _summary(model, segments, transitions, result, last_event):
    columns = result.columns
    time = columns["time_s"]
    v = columns["vehicle_speed_mps"]
    rpm = columns["engine_speed_rpm"]
    t_final = float(time[-1])
    summary = {}
    scale = model.rw_over_G
    starts = [seg.t0 for seg in segments]
    # the compiled path's kernels of the same values (None: the reference's numpy)
    kernels = getattr(model, "summary_kernels", None)
    kernels = kernels() if kernels is not None else None
    scan = (column_scan if kernels is None else kernels.column_scan)(
        v, rpm, columns["primary_capacity_nm"], columns["slip_speed_mps"],
        columns["belt_locked"], _SPEED_LEVELS)
    v_max, rpm_max, max_slip = scan[:3]
    firsts = scan[3] if kernels is None else scan[3].tolist()
    for mark, i in zip(SPEED_MARKS + EXTRA_SPEED_MARKS, firsts, strict=True):
        reached = (_first_crossing(segments, time, i, mark, W_S, scale, starts, kernels)
                   if i >= 0 else None)
        if mark in SPEED_MARKS or reached is not None:
            summary[f"time_to_{mark:g}_mps_s"] = reached
    # the distances at the time marks and the final states: the grid's own values where the
    # mark is a grid time (the columns are the dense output there), else a look-up of the
    # dense output (the same interpolation)
    marks = [mark for mark in TIME_MARKS if mark <= t_final + 1e-12]
    index = [min(i, time.size - 1) for i in time.searchsorted(marks).tolist()]
    distance = columns["distance_m"]
    off_grid = [mark for mark, i in zip(marks, index, strict=True) if time[i] != mark]
    found = dense_states(segments, np.array(off_grid))[0] if off_grid else None
    for mark in TIME_MARKS:
        if mark not in marks:
            value = None
        elif mark in off_grid:
            value = float(found[DISTANCE, off_grid.index(mark)])
        else:
            value = float(distance[index[marks.index(mark)]])
        summary[f"distance_at_{mark:g}_s_m"] = value
    finished = model.experiment.until_distance is not None and last_event == "distance"
    summary["elapsed_time_s"] = t_final if finished else None
    summary["trap_speed_mps"] = float(v[-1]) if finished else None
    # held shift: the one definition of cvtlab.metrics (median engine speed while the ratio
    # is inside the band 10 % within its range), so a run and a log compare like for like
    built = model.built
    metrics = launch_metrics(result, reduction=model.reduction, ratio_range=(
        built.low_ratio, built.high_ratio), governed_speed_rpm=built.engine.governed_speed / RPM,
        smoother=getattr(model, "moving_median", None),
        kernel=None if kernels is None else kernels.launch_metrics)

    def finite(key):
        value = metrics[key]
        return value if math.isfinite(value) else None

    summary["held_shift_speed_rpm"] = finite("held_shift_speed_rpm")
    summary["held_shift_spread_rpm"] = finite("held_shift_spread_rpm")
    summary["held_shift_band"] = metrics["held_shift_band"]
    summary["held_shift_on_governor_s"] = metrics["held_shift_on_governor_s"]
    summary["launch_speed_rpm"] = finite("launch_speed_rpm")
    # the vehicle starts with the first segment not held (t = 0 if the clutch drags at idle)
    start = next(((t, m) for t, _, m in transitions if not m.held), None)
    summary["vehicle_start_time_s"] = start[0] if start else None
    if start:
        k = max(bisect.bisect_right(starts, start[0]) - 1, 0)
        sol, mode = segments[k].sol, segments[k].mode
        if kernels is not None and getattr(sol, "Qs", None) is not None:
            we = kernels.engine_speed(sol.ends, sol.t_olds, sol.hs, sol.y_olds, sol.Qs,
                                      float(start[0]), model.mode_vector(mode), model.data)
        else:
            we = model.evaluate(start[0], sol(start[0]).tolist(), mode)[1].we
        summary["engagement_speed_rpm"] = we / RPM
    else:
        summary["engagement_speed_rpm"] = None
    summary["lock_up_time_s"] = next((t for t, _, m in transitions if m.belt != SLIP), None)
    travel = columns["sheave_travel_mm"]
    if model.shift_model == "lag":
        s = travel / 1e3
        margin = 1e-4 * (model.high - model.low)
        off = np.flatnonzero(s > model.low + margin)
        top = np.flatnonzero(s > model.high - margin)
        summary["shift_out_time_s"] = float(time[off[0]]) if off.size else None
        summary["shift_end_time_s"] = float(time[top[0]]) if top.size else None
    else:
        summary["shift_out_time_s"] = next(
            (t for (t, _, m), (_, _, p) in zip(transitions[1:], transitions, strict=False)
             if p.sheave == LOW and m.sheave == FREE), None)
        summary["shift_end_time_s"] = next((t for t, _, m in transitions if m.sheave == HIGH),
                                           None)
    summary["max_slip_speed_mps"] = max_slip
    y0 = segments[0].sol(0.0)
    ke0 = model.kinetic_energy(*_initial_speeds(model, segments, y0), y0[TRAVEL],
                               float(y0[VEHICLE_SPEED]) if model.tyre is not None else None)
    we_f, ws_f = rpm.item(-1) * RPM, columns["secondary_speed_rpm"].item(-1) * RPM
    ke = model.kinetic_energy(we_f, ws_f, travel.item(-1) / 1e3, v.item(-1))
    # the final states: the grid's last column (t_final is its last time; the energy
    # columns are the states on the grid)
    engine = columns["engine_work_j"].item(-1)
    parts = {"slip_energy_j": columns["slip_loss_j"].item(-1),
             "engine_work_j": engine, "kinetic_energy_j": ke - ke0,
             "road_work_j": columns["road_work_j"].item(-1),
             "driveline_loss_j": columns["driveline_loss_j"].item(-1),
             "shift_work_j": columns["shift_work_j"].item(-1)}
    if model.tyre is not None:
        parts["tire_slip_energy_j"] = columns["tire_slip_loss_j"].item(-1)
    summary.update(parts)
    misfit = engine - parts["kinetic_energy_j"] - parts["road_work_j"] - parts[
        "slip_energy_j"] - parts["driveline_loss_j"] - parts["shift_work_j"] - parts.get(
        "tire_slip_energy_j", 0.0)
    summary["energy_balance_residual"] = abs(misfit) / engine if engine > 0 else None
    summary["max_vehicle_speed_mps"] = v_max
    summary["final_vehicle_speed_mps"] = v.item(-1)
    summary["final_distance_m"] = distance.item(-1)
    summary["final_engine_speed_rpm"] = rpm.item(-1)
    summary["final_cvt_ratio"] = columns["cvt_ratio"].item(-1)
    summary["max_engine_speed_rpm"] = rpm_max
    summary["final_time_s"] = t_final
    return summary


def _initial_speeds(model, segments, y0=None):
    """Engine and secondary speed at the start (``y0``: the states at t = 0, if known)."""
    t0 = segments[0].t0
    y = y0 if y0 is not None and t0 == 0.0 else segments[0].sol(t0)
    mode = segments[0].mode
    we = y[W_E] if mode.belt == SLIP else y[W_S] * float(model.model.ratio_at(y[TRAVEL]))
    return float(we), float(y[W_S])



def _at(result, time):
    """Index of the last output sample at or before ``time``."""
    return max(int(np.searchsorted(result["time_s"], time, side="right")) - 1, 0)


def step_summaries(model, result, last_event) -> dict:
    """One record per step (``steps``) and the flat keys of the named experiments: a
    distance (``elapsed_time_s`` ... ``target_reached``), a held speed (``cruise_*``,
    ``target_reached``), a load step after the first step (``ratio_before_step`` ...
    ``backshift``)."""
    t, v = result["time_s"], result["vehicle_speed_mps"]
    ratio, rpm = result["cvt_ratio"], result["engine_speed_rpm"]
    steps, out = model.steps, {}
    records = []
    for k, (start, step) in enumerate(zip(model.schedule, steps, strict=True)):
        end = model.schedule[k + 1] if k + 1 < len(steps) else float(t[-1])
        # the step's samples, start <= t <= end + 1e-12: one run of the increasing grid
        i0 = int(t.searchsorted(start, "left"))
        i1 = int(t.searchsorted(end + 1e-12, "right")) - 1
        if i1 < i0:
            break
        inside = slice(i0, i1 + 1)
        records.append({"label": step.label or f"step {k + 1}", "start_s": float(start),
                        "end_s": t.item(i1), "vehicle_speed_start_mps": v.item(i0),
                        "vehicle_speed_end_mps": v.item(i1),
                        "min_vehicle_speed_mps": float(v[inside].min()),
                        "engine_speed_end_rpm": rpm.item(i1),
                        "cvt_ratio_start": ratio.item(i0), "cvt_ratio_end": ratio.item(i1)})
        if step.hold_speed is not None:
            tail = slice(max(i0, int(t.searchsorted(start + 0.75 * (end - start), "left"))),
                         i1 + 1)
            error = float(np.mean(np.abs(v[tail] - step.hold_speed)))
            out.update(cruise_speed_mps=step.hold_speed, cruise_speed_error_mps=error,
                       target_reached=error <= CRUISE_TOLERANCE * step.hold_speed,
                       cruise_throttle=float(np.mean(result["throttle"][tail])),
                       cruise_engine_speed_rpm=float(np.mean(rpm[tail])),
                       cruise_cvt_ratio=float(np.mean(ratio[tail])))
            records[-1]["speed_error_mps"] = error
    out["steps"] = records
    distance = model.experiment.until_distance
    if distance is not None:
        reached = last_event == "distance"
        out.update(drag_distance_m=distance, target_reached=reached,
                   trap_speed_mph=(float(v[-1]) / MPH if reached else None))
    if len(records) >= 2:
        before, after = _at(result, model.schedule[1] - 1e-9), t >= model.schedule[1]
        out.update(step_time_s=model.schedule[1], ratio_before_step=float(ratio[before]),
                   ratio_after_step=float(ratio[-1]),
                   engine_speed_before_step_rpm=float(rpm[before]),
                   engine_speed_after_step_rpm=float(rpm[-1]),
                   vehicle_speed_before_step_mps=float(v[before]),
                   min_vehicle_speed_after_step_mps=float(v[after].min()),
                   backshift=float(ratio[-1] - ratio[before]))
    return out


def _report(result, model, last_event):
    """``success``, ``message`` and the warnings a user should read."""
    s, notes = result.summary, []
    end = float(result["time_s"][-1])
    distance = model.experiment.until_distance
    if distance is not None and last_event != "distance":
        notes.append(f"the distance {distance:.4g} m was not reached in {end:g} s (the run "
                     f"ended at {s['final_distance_m']:.4g} m); give a longer duration")
    hold = [step for step in model.steps if step.hold_speed is not None]
    if hold and s.get("target_reached") is False and distance is None:
        notes.append(f"the driver did not hold {hold[-1].hold_speed:.3g} m/s within "
                     f"{CRUISE_TOLERANCE:.0%} over the last quarter of its step (mean error "
                     f"{s['cruise_speed_error_mps']:.3g} m/s); give a longer duration")
    notes.extend(_engine_notes(result, model, end))
    result.success = True
    result.message = (f"reached the line at {end:.3f} s" if last_event == "distance"
                      else f"ran {end:g} s")
    result.warnings = notes
    result.meta["warnings"] = notes
    for note in notes:
        warn(note)


def _engine_notes(result, model, end):
    """Warnings of a run whose clutch closes below idle, whose vehicle never gets going or
    rolls back, or whose engine the vehicle drives past what the engine reaches on its own
    power (downhill)."""
    s, built, notes = result.summary, model.built, []
    closing = model.closing_speed
    if closing < model.idle_speed:
        from cvtlab.solvers.shift_curve import engages_below_idle

        notes.append(engages_below_idle(closing / RPM, model.idle_speed / RPM))
    engine, top = built.engine, s["max_engine_speed_rpm"]
    slowest = float(result["vehicle_speed_mps"].min())
    if slowest < -STANDSTILL:
        notes.append(f"the vehicle rolled back, at up to {-slowest:.3g} m/s "
                     f"({-slowest / MPH:.3g} mph): the grade is more than the drive and the "
                     "tyres can hold")
    elif s["max_vehicle_speed_mps"] < STANDSTILL:
        from cvtlab.solvers.shift_curve import never_engages

        why = (never_engages(closing, engine.max_speed, engine.governed_speed)
               if closing >= engine.max_speed and closing / RPM > top else
               f"the engine reached {top:.0f} rpm and the clutch closes at "
               f"{closing / RPM:.0f} rpm, but the drive does not overcome the load (grade or "
               "payload)")
        notes.append(f"the vehicle did not get going in the {end:g} s run (top speed "
                     f"{s['max_vehicle_speed_mps']:.2g} m/s): {why}")
    elif top > 1.01 * engine.max_speed / RPM:
        why = ("the governor's lag lets a fast-rising engine flare past it before the "
               "throttle closes, or the vehicle drives it through the belt (downhill)"
               if engine.governor_time_constant > 0.0 else
               "the vehicle drives it through the belt (downhill)")
        notes.append(f"the engine reached {top:.0f} rpm, above the {engine.max_speed / RPM:.0f}"
                     f" rpm it settles to on its own power: {why}, an over-rev a real engine "
                     "may not survive")
    return notes
