"""Metrics of many tunes of one setup, through the facade: the engine of tune, sweep,
sensitivity and advise.

:func:`quasi_static` evaluates rows of setup values (SI arrays keyed ``section.field``) on the
quasi-static batch: the keys the batch varies directly (:func:`cvtlab.tuning.knobs.
batch_keys`) go in as arrays; every other key (``engine.altitude``, a flyweight c.g.) gets
a model of its own per distinct value (:func:`cvtlab.io.overrides.with_values`). No force
law is written here: the batch and the solvers hold the physics.

:func:`full_metrics` runs one setup on the dearer tiers (:mod:`cvtlab.tuning.targets`): a
quasi-static shift curve, a time-domain launch and a drag run.

>>> import cvtlab, numpy as np
>>> setup = cvtlab.example("baja-gx9-ch440")
>>> rows = {"secondary.helix_angle": np.radians([34.0, 38.0, 42.0])}
>>> held = quasi_static(setup, rows)["held_shift_speed_rpm"]
>>> bool(held[0] > held[1] > held[2])  # a steeper helix clamps less: lower shift rpm
True
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

from cvtlab.constants import RPM
from cvtlab.errors import CvtError, SetupError
from cvtlab.tuning.knobs import batch_arguments, batch_keys, tuned_setup

BATCH_METRICS = ("engagement_speed_rpm", "shift_out_speed_rpm", "held_shift_speed_rpm",
                 "held_shift_spread_rpm", "shift_end_speed_rpm", "shift_rise_rpm",
                 "shift_out_vehicle_speed_mps", "shift_end_vehicle_speed_mps")
#: Time-domain launch length for the launch tier (long enough for 300 wheel rpm and the
#: shift on every bundled example).
LAUNCH_DURATION_S = 10.0
#: Default drag distance (a snowmobile drag strip; a Baja acceleration event is 150 ft).
DRAG_DISTANCE = "500 ft"


def _rows(values: dict) -> int:
    sizes = {np.size(v) for v in values.values()}
    if len(sizes - {1}) > 1:
        raise SetupError("value arrays differ in length", key="values",
                         value={k: np.size(v) for k, v in values.items()})
    return max(sizes | {1})


def quasi_static(setup, values: dict, *, grade=None, extra_mass=0.0, snow_condition=None,
                 model_options=None) -> dict[str, np.ndarray]:
    """Batch metrics (:data:`BATCH_METRICS`) for rows of SI ``values``.

    Parameters
    ----------
    setup : Setup
    values : dict of str to array
        ``{"secondary.helix_angle": [...], ...}``, all the same length (or scalars).
    grade, extra_mass, snow_condition, model_options
        As :func:`cvtlab.api.shift_metrics`.

    Returns
    -------
    dict of numpy.ndarray
        One entry per metric, plus ``valid`` (False where the values make no valid setup:
        those rows are NaN).
    """
    from cvtlab.jobs import shift_metrics

    count = _rows(values)
    arrays = {k: np.broadcast_to(np.asarray(v, float), (count,)) for k, v in values.items()}
    direct = batch_keys(setup)
    rebuilt = sorted(k for k in arrays if k not in direct)
    out = {name: np.full(count, np.nan) for name in BATCH_METRICS}
    out["valid"] = np.zeros(count, bool)
    if rebuilt:
        matrix = np.column_stack([arrays[k] for k in rebuilt])
        combos, inverse = np.unique(matrix, axis=0, return_inverse=True)
        groups = [(dict(zip(rebuilt, combo, strict=True)), np.flatnonzero(inverse.ravel() == i))
                  for i, combo in enumerate(combos)]
    else:
        groups = [({}, np.arange(count))]
    for fixed, rows in groups:
        try:
            base = tuned_setup(setup, fixed) if fixed else setup
            tunes = batch_arguments(base, {k: arrays[k][rows] for k in arrays
                                           if k not in fixed})
            if not tunes:
                tunes = {"flyweight_mass_scale": np.ones(rows.size)}
            found = shift_metrics(base, grade=grade, extra_mass=extra_mass,
                                  snow_condition=snow_condition, model_options=model_options,
                                  **tunes)
        except CvtError:
            continue
        for name in BATCH_METRICS[:-3]:
            if name in found:
                out[name][rows] = found[name]
        out["shift_rise_rpm"][rows] = (found["shift_end_speed_rpm"]
                                       - found["shift_out_speed_rpm"])
        out["shift_out_vehicle_speed_mps"][rows] = found["shift_out_vehicle_speed_mps"]
        out["shift_end_vehicle_speed_mps"][rows] = found["shift_end_vehicle_speed_mps"]
        out["valid"][rows] = True
    return out


@contextlib.contextmanager
def _quiet():
    """The model's warnings left out: a tune, a sweep or a table would repeat the same
    setup's warnings (a belt that slips on the secondary, ...) once per run; ``shift-curve``
    and ``simulate`` of the setup show them."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def curve_metrics(setup, *, grade=None, extra_mass=0.0, snow_condition=None) -> dict:
    """Top speed, over-rev, power-band share, lock-up speed and launch rpm of the full
    quasi-static shift curve (:func:`cvtlab.api.shift_curve`)."""
    from cvtlab.jobs import shift_curve

    with _quiet():
        summary = shift_curve(setup, grade=grade, extra_mass=extra_mass,
                              snow_condition=snow_condition).summary
    keys = ("top_vehicle_speed_mps", "top_speed_engine_rpm", "overrev_at_top_speed_rpm",
            "power_band_share", "lock_up_vehicle_speed_mps", "launch_speed_rpm",
            "power_peak_speed_rpm", "power_band_low_rpm", "power_band_high_rpm")
    return {k: _number(summary.get(k)) for k in keys}


def launch_metrics(setup, *, duration: float = LAUNCH_DURATION_S) -> dict:
    """A time-domain full-throttle launch measured as a log is (:func:`cvtlab.metrics.
    run_metrics`): time to 300 wheel rpm, and the run's held shift, launch rpm and slip."""
    from cvtlab.jobs import simulate
    from cvtlab.metrics import run_metrics
    from cvtlab.solvers.simulate import SolverOptions

    with _quiet():  # only the summary's columns: run_metrics reads speeds and time
        run = simulate(setup, "launch", duration=duration,
                       solver_options=SolverOptions(output="summary"))
    measured = run_metrics(run, reduction=setup.driveline.reduction,
                           ratio_range=(setup.ratio_range.low_ratio,
                                        setup.ratio_range.high_ratio),
                           governed_speed_rpm=setup.engine.governed_speed / RPM)
    return {"time_to_300_wheel_rpm_s": _number(measured["time_to_300_wheel_rpm_s"]),
            "time_domain_held_shift_speed_rpm": _number(measured["held_shift_speed_rpm"]),
            "time_domain_launch_speed_rpm": _number(measured["launch_speed_rpm"]),
            "time_domain_lock_up_time_s": _number(run.summary.get("lock_up_time_s")),
            "time_domain_max_engine_speed_rpm": _number(measured["max_engine_speed_rpm"])}


def drag_metrics(setup, *, distance=DRAG_DISTANCE) -> dict:
    """Elapsed time and trap speed over a drag distance (time domain)."""
    from cvtlab.jobs import simulate
    from cvtlab.solvers.simulate import SolverOptions

    with _quiet():
        run = simulate(setup, "drag", distance=distance,
                       solver_options=SolverOptions(output="summary"))
    return {"drag_time_s": _number(run.summary.get("elapsed_time_s")),
            "drag_trap_speed_mps": _number(run.summary.get("trap_speed_mps"))}


def full_metrics(setup, tiers=("batch", "curve", "launch", "drag"), *,
                 distance=DRAG_DISTANCE, grade=None) -> dict:
    """Every metric of the named tiers for one setup (NaN where a tier fails: a setup that
    cannot launch has no launch metrics, and the failure is in ``error``)."""
    out: dict = {}
    errors = []
    runs = {"curve": lambda: curve_metrics(setup, grade=grade),
            "launch": lambda: launch_metrics(setup),
            "drag": lambda: drag_metrics(setup, distance=distance)}
    for tier in tiers:
        try:
            if tier == "batch":
                found = quasi_static(setup, {}, grade=grade)
                out.update({k: float(v[0]) for k, v in found.items() if k != "valid"})
            else:
                out.update(runs[tier]())
        except CvtError as exc:
            errors.append(f"{tier}: {exc}")
    if errors:
        out["error"] = "; ".join(errors)
    return out


def _number(value) -> float:
    if value is None:
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan
