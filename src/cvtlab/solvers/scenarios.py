"""Named time-domain scenarios built on :func:`cvtlab.solvers.simulate.simulate`.

Every scenario starts at t = 0 with the engine at idle, the vehicle at rest and the primary
sheave on its low stop; the throttle opens at t = 0 (except ``throttle``, which follows its
table). Quantities may be SI floats or strings with units (``"500 ft"``, ``"30 mph"``,
``"5 deg"``; grades also as ``"10 %"``).

========== ====================================================================================
launch     full throttle from rest for ``duration`` (default 30 s)
drag       launch over a distance (default 500 ft): ``elapsed_time_s``, ``trap_speed_mps``
hill       launch on a grade (default 15 %)
load_step  full throttle (or cruise at ``speed``), then at ``step_time`` an extra grade
           (``step_grade``, default 20 %), force (``step_force``) and/or snow
           (``step_snow="powder"``): the backshift
throttle   a throttle-vs-time table ``[(t, throttle), ...]`` (piecewise linear)
cruise     hold ``speed`` with a PI throttle controller
========== ====================================================================================

>>> import cvtlab
>>> from cvtlab.solvers.scenarios import run_scenario
>>> run = run_scenario(cvtlab.example("baja-gx9-ch440"), "drag", distance="100 ft")
>>> 3.0 < run.summary["elapsed_time_s"] < 6.0
True
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.conditions import optional_condition
from cvtlab.constants import MPH
from cvtlab.errors import SetupError
from cvtlab.solvers.simulate import SimulationResult, simulate

DEFAULT_DRAG_DISTANCE = 500 * 0.3048  # m (500 ft)
DEFAULT_HILL_GRADE = math.atan(0.15)  # rad (15 %)
DEFAULT_STEP_GRADE = math.atan(0.20)  # rad (20 %)
#: A cruise run holds its speed when the mean error over its last quarter is within this.
CRUISE_TOLERANCE = 0.02


def _si(value, key):
    """A run condition (SI float or string with units) -> checked SI float, or None."""
    return optional_condition(key, value)


def launch(setup, *, duration=30.0, **options) -> SimulationResult:
    """Full throttle from idle at rest (time 0 = throttle opens)."""
    result = simulate(setup, duration=_si(duration, "duration"), name="launch",
                      **options)
    result.meta["scenario"] = "launch"
    return result


def _top_speed(setup, options) -> float:
    """Full-throttle top speed (m/s) of the quasi-static curve under the run's load."""
    from cvtlab.api import shift_curve

    return float(shift_curve(setup, grade=options.get("grade"),
                             extra_mass=options.get("extra_mass", 0.0),
                             snow_condition=options.get("snow_condition"))
                 .summary["top_vehicle_speed_mps"])


def drag(setup, *, distance=DEFAULT_DRAG_DISTANCE, duration=None, **options):
    """Launch over ``distance`` (m or e.g. ``"660 ft"``); stops there by an event.

    The default duration leaves room for the distance at the quasi-static top speed (at least
    120 s, at most :data:`~cvtlab.conditions.MAX_DURATION`); a distance that even that cannot
    cover is refused up front. If the run ends before the line, ``summary['elapsed_time_s']``
    and ``['trap_speed_mps']`` are None, ``summary['target_reached']`` is False and a warning
    says how far it got.
    """
    from cvtlab.conditions import MAX_DURATION
    from cvtlab.errors import warn

    distance = _si(distance, "distance")
    if duration is None:
        top = _top_speed(setup, options)
        needed = distance / max(top, 1e-9)
        if needed > MAX_DURATION:
            raise SetupError(
                f"at its top speed of {top:.3g} m/s ({top / MPH:.3g} mph) the vehicle "
                f"needs {needed / 3600:.3g} h for {distance / 1000:.4g} km, beyond the longest "
                f"run ({MAX_DURATION / 3600:g} h)", key="distance", value=distance)
        duration = min(MAX_DURATION, max(120.0, 2.0 * needed + 30.0))
    result = simulate(setup, duration=_si(duration, "duration"), stop_distance=distance,
                      name="drag", **options)
    result.meta.update(scenario="drag", distance_m=distance)
    summary = result.summary
    summary["drag_distance_m"] = distance
    summary["target_reached"] = summary["elapsed_time_s"] is not None
    summary["trap_speed_mph"] = (None if summary["trap_speed_mps"] is None
                                 else summary["trap_speed_mps"] / MPH)
    if not summary["target_reached"]:
        warn(f"the drag distance {distance:.4g} m was not reached in {summary['final_time_s']:g} "
             f"s (the run ended at {summary['final_distance_m']:.4g} m); give a longer "
             "--duration")
    return result


def hill(setup, *, grade=DEFAULT_HILL_GRADE, duration=30.0, **options):
    """Launch on a grade (rad, ``"8 deg"`` or ``"15 %"``); the vehicle is held until the
    drive torque beats the grade."""
    grade = _si(grade, "grade")
    result = simulate(setup, duration=_si(duration, "duration"), grade=grade,
                      name="hill", **options)
    result.meta["scenario"] = "hill"
    result.summary["grade_rad"] = grade
    return result


def load_step(setup, *, step_time=10.0, step_grade=None, step_force=None, step_snow=None,
              duration=None, speed=None, **options):
    """A resistance step at ``step_time``: extra grade, extra force (N) and/or a change of
    snow (``step_snow="powder"``: the sled runs from its snow into powder; the difference of
    the two resistance coefficients x weight x cos(grade) is added); full throttle, or
    cruise control at ``speed``. Summary: the state just before the step and at the end,
    ``backshift`` (ratio change) and the lowest speed after the step."""
    from cvtlab.parts.driveline import SNOW_RESISTANCE

    step_time = _si(step_time, "step_time")
    if step_grade is None and step_force is None and step_snow is None:
        step_grade = DEFAULT_STEP_GRADE
    grade = _si(step_grade, "step_grade") or 0.0
    force = _si(step_force, "step_force") or 0.0
    if step_snow is not None:
        if step_snow not in SNOW_RESISTANCE:
            raise SetupError(f"expected one of {', '.join(SNOW_RESISTANCE)}", key="step_snow",
                             value=step_snow)
        force += setup.vehicle.snow_change_force(
            step_snow, options.get("snow_condition"), grade=options.get("grade"),
            extra_mass=options.get("extra_mass", 0.0))
    duration = step_time + 20.0 if duration is None else _si(duration, "duration")
    if not 0.0 < step_time < duration:
        raise SetupError("the step must fall inside the run (0 < step_time < duration)",
                         key="step_time", value=step_time)
    speed = _si(speed, "speed")
    result = simulate(setup, duration=duration, load_steps=[(step_time, grade, force)],
                      cruise_speed=speed, name="load_step", **options)
    result.meta.update(scenario="load_step", step_time_s=step_time, step_grade_rad=grade,
                       step_force_n=force, step_snow=step_snow)
    t = result["time_s"]
    before = max(int(np.searchsorted(t, step_time)) - 1, 0)
    after = t >= step_time
    s = result.summary
    s.update(step_time_s=step_time,
             ratio_before_step=float(result["cvt_ratio"][before]),
             ratio_after_step=float(result["cvt_ratio"][-1]),
             engine_speed_before_step_rpm=float(result["engine_speed_rpm"][before]),
             engine_speed_after_step_rpm=float(result["engine_speed_rpm"][-1]),
             vehicle_speed_before_step_mps=float(result["vehicle_speed_mps"][before]),
             min_vehicle_speed_after_step_mps=float(result["vehicle_speed_mps"][after].min()),
             backshift=float(result["cvt_ratio"][-1] - result["cvt_ratio"][before]))
    return result


def throttle(setup, *, throttle_table=None, duration=None, **options):
    """Follow a throttle table ``[(time s, throttle 0..1), ...]`` (linear between points,
    held after the last); default duration: the last time + 5 s."""
    if not throttle_table:
        raise SetupError("the throttle scenario needs throttle_table=[(time, throttle), ...]",
                         key="throttle_table", value=throttle_table)
    table = [(_si(t, "time_point"), _si(u, "throttle_point")) for t, u in throttle_table]
    duration = table[-1][0] + 5.0 if duration is None else _si(duration, "duration")
    result = simulate(setup, duration=duration, throttle=table, name="throttle", **options)
    result.meta["scenario"] = "throttle"
    return result


def cruise(setup, *, speed=None, duration=30.0, **options):
    """Hold ``speed`` (m/s or ``"20 mph"``) with a PI throttle controller from rest;
    summary: the speed error over the last quarter of the run."""
    from cvtlab.errors import warn

    speed = _si(speed, "speed")
    if speed is None:
        raise SetupError("the cruise scenario needs a speed > 0", key="speed", value=speed)
    top = _top_speed(setup, options)
    if speed > top:
        raise SetupError(f"the vehicle's full-throttle top speed is {top:.3g} m/s "
                         f"({top / MPH:.3g} mph) under this load; it cannot hold "
                         f"{speed:.3g} m/s ({speed / MPH:.3g} mph)", key="speed",
                         value=speed)
    result = simulate(setup, duration=_si(duration, "duration"), cruise_speed=speed,
                      name="cruise", **options)
    result.meta.update(scenario="cruise", cruise_speed_mps=speed)
    t, v = result["time_s"], result["vehicle_speed_mps"]
    tail = t >= 0.75 * t[-1]
    error = float(np.mean(np.abs(v[tail] - speed)))
    result.summary.update(
        cruise_speed_mps=speed, cruise_speed_error_mps=error,
        target_reached=error <= CRUISE_TOLERANCE * speed,
        cruise_throttle=float(np.mean(result["throttle"][tail])),
        cruise_engine_speed_rpm=float(np.mean(result["engine_speed_rpm"][tail])),
        cruise_cvt_ratio=float(np.mean(result["cvt_ratio"][tail])))
    if not result.summary["target_reached"]:
        warn(f"the cruise controller did not hold {speed:.3g} m/s within "
             f"{CRUISE_TOLERANCE:.0%} over the last quarter of the run (mean error "
             f"{error:.3g} m/s): give a longer --duration")
    return result


SCENARIOS = {"launch": launch, "drag": drag, "hill": hill, "load_step": load_step,
             "throttle": throttle, "cruise": cruise}


def run_scenario(setup, name, *, duration=None, distance=None, grade=None, throttle_table=None,
                 step_time=None, step_grade=None, speed=None, shift_model="force",
                 **options) -> SimulationResult:
    """Run the scenario ``name`` (module docstring) on ``setup``.

    Parameters
    ----------
    setup : Setup
    name : {"launch", "drag", "hill", "load_step", "throttle", "cruise"}
    duration : float or str, optional
        Run length (s); each scenario has a default.
    distance : float or str, optional
        ``drag``: the distance (m or ``"660 ft"``).
    grade : float or str, optional
        ``hill``: its grade; other scenarios: the base road grade.
    throttle_table : sequence of (time, throttle), optional
        ``throttle``.
    step_time, step_grade : optional
        ``load_step`` (``step_force=`` may be passed too).
    speed : float or str, optional
        ``cruise`` (and ``load_step`` under cruise control).
    shift_model : str
        ``force`` (default), ``quasi_static``, ``lag`` or ``fixed``.
    **options
        Further :func:`~cvtlab.solvers.simulate.simulate` options (``sheave_damping``,
        ``shift_time_constant``, ``sheave_mass``, ``extra_mass``, ``rtol``, ...).

    Raises
    ------
    SetupError
        Unknown scenario (the message lists the known ones) or bad options.
    """
    if name not in SCENARIOS:
        raise SetupError(f"unknown scenario; known: {', '.join(SCENARIOS)}", key="scenario",
                         value=name)
    kwargs = dict(options, shift_model=shift_model)
    if duration is not None:
        kwargs["duration"] = duration
    given = {"distance": distance, "throttle_table": throttle_table, "step_time": step_time,
             "step_grade": step_grade, "speed": speed}
    accepted = {"drag": ("distance",), "throttle": ("throttle_table",),
                "load_step": ("step_time", "step_grade", "speed"), "cruise": ("speed",)}
    for key, value in given.items():
        if value is None:
            continue
        if key not in accepted.get(name, ()):
            raise SetupError(f"the {name} scenario takes no {key}", key=key, value=value)
        kwargs[key] = value
    if grade is not None:
        kwargs["grade"] = _si(grade, "grade")
    return SCENARIOS[name](setup, **kwargs)
