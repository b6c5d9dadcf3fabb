"""Sensitivity table: how much each metric moves per unit a tuner uses.

For each knob (:data:`cvtlab.tuning.knobs.KNOBS`: a gram on each arm, 2 deg of helix, a
preload hole, a step of spring, 0.06 in of shims) the setup is run in full with the knob
one unit up and one unit down (:func:`cvtlab.tuning.knobs.tuned_setup`), and the change per
unit is the central difference ``(m(+u) - m(-u)) / 2``: the quasi-static metrics
(engagement, held shift, shift-out, top speed), a time-domain launch (time to 300 wheel
rpm) and a drag run (elapsed time over the distance). A spring step is the next spring of
the catalogue family when one is given (``parts``: the median rate step of the family).

On a setup that gives its pretension hole (``secondary.torsion_preload_hole``: the twist is
derived from it), the preload row varies the hole itself, one whole hole either side
(:func:`cvtlab.tuning.knobs.knob_key`); the twist per hole is the setup's own pitch.

``engine.altitude``, per 1,000 ft, is in the table when the setup has that field (it
arrives with the SAE J1349 correction); until then it is left out and the result says so.

With a calibration covariance in the setup, each entry gets its band: the table itself is
recomputed with each calibrated parameter one standard error either side
(:func:`cvtlab.tuning.bands.prediction_bands` on the table).
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.constants import FOOT
from cvtlab.errors import CvtError
from cvtlab.results import Result
from cvtlab.tuning.evaluate import DRAG_DISTANCE, full_metrics
from cvtlab.tuning.knobs import (
    HOLE_KEY,
    KNOBS,
    TWIST_KEY,
    Knob,
    batch_keys,
    knob_key,
    tuned_setup,
    value_of,
)

#: metrics of the table, in order
TABLE_METRICS = ("engagement_speed_rpm", "held_shift_speed_rpm", "shift_out_speed_rpm",
                 "shift_rise_rpm", "top_vehicle_speed_mps", "time_to_300_wheel_rpm_s",
                 "drag_time_s")
#: knobs of the table by default (one per thing a tuner changes)
TABLE_KNOBS = ("primary.flyweight_mass", "secondary.helix_angle", "secondary.torsion_preload",
               "primary.spring_rate", "primary.spring_installed_length")
ALTITUDE = Knob("engine.altitude", "length", "ft", 1000 * FOOT, "per 1,000 ft of altitude",
                1000 * FOOT, "site altitude (SAE J1349 air correction)")


class SensitivityResult(Result):
    """One row per knob: ``knob``, ``unit`` (what the change is per), ``step_si``, and per
    metric the change per unit (``d_held_shift_speed_rpm``, ...) and its band
    (``..._band``, NaN without a covariance). ``summary``: the base metrics, what was left
    out and why."""

    def per_unit(self, knob: str, metric: str) -> float:
        """Change of ``metric`` per tuner unit of ``knob`` (``secondary.torsion_preload``
        names the preload row also where it varies the hole)."""
        names = list(self["knob"])
        if knob == TWIST_KEY and knob not in names:
            knob = HOLE_KEY
        index = names.index(knob)
        return float(self[f"d_{metric}"][index])


def _knobs(setup, parts):
    knobs = []
    for key in TABLE_KNOBS:
        key = knob_key(key, setup)
        knob = KNOBS[key]
        if value_of(setup, key) is None:
            continue
        if key == "primary.spring_rate" and parts is not None:
            step = _catalogue_step(parts, setup)
            if step:
                knob = Knob(key, knob.dimension, knob.unit, step[0],
                            f"per spring step of {step[1]} ({step[2]})", knob.grid_step,
                            knob.meaning)
        knobs.append(knob)
    from cvtlab.parts.spec import part_fields

    if "altitude" in {f.name for f in part_fields(type(setup.engine))}:
        knobs.append(ALTITUDE)
    return knobs


def _catalogue_step(parts, setup):
    """The median rate step of the family's primary springs: (SI, label, family)."""
    from cvtlab.tuning.snap import catalogue_parts

    catalogue, family = catalogue_parts(parts)
    try:
        springs = catalogue.steps("primary_spring", family)
    except CvtError:
        return None
    rates = sorted(p.values["spring_rate"] for p in springs if "spring_rate" in p.values)
    if len(rates) < 2:
        return None
    step = float(np.median(np.diff(rates)))
    from cvtlab.units import format_quantity

    return step, format_quantity(step, "stiffness", "lbf/in", 3), f"catalogue {family}"


def _table(setup, knobs, distance, tiers, step=None):
    """{knob key: {metric: change per unit}} and the base metrics; ``step()`` after each
    full run (1 + 2 per knob)."""
    step = step or (lambda: None)
    base = full_metrics(setup, tiers, distance=distance)
    step()
    table = {}
    for knob in knobs:
        value = value_of(setup, knob.key)
        if value is None:
            if knob is not ALTITUDE:
                continue
            # no altitude set (no correction): the change from sea level to the first step
            values = (knob.tuner_step, 0.0)
        else:
            values = (value + knob.tuner_step, value - knob.tuner_step)
        sides = []
        for trial in values:
            try:
                sides.append(full_metrics(tuned_setup(setup, {knob.key: trial}), tiers,
                                          distance=distance))
            except CvtError:
                sides.append({})
            step()
        span = (values[0] - values[1]) / knob.tuner_step
        table[knob.key] = {m: (sides[0].get(m, math.nan) - sides[1].get(m, math.nan)) / span
                           for m in TABLE_METRICS}
    return table, base


def sensitivity(setup, *, parts=None, distance=DRAG_DISTANCE, time_domain: bool = True,
                bands: bool = True, progress: bool = False) -> SensitivityResult:
    """The sensitivity table of ``setup`` (module docstring).

    Parameters
    ----------
    setup : Setup or str
    parts : str, optional
        Catalogue family or file for the spring step.
    distance : str or float
        Drag distance (default 500 ft).
    time_domain : bool
        False: the quasi-static metrics only (no t300, no drag time).
    bands : bool
        Bands from the setup's calibration covariance, when it has one.
    progress : bool or callable
        A rich progress bar, or ``progress(done, total, description)`` called after every
        full run (``total = (1 + 2 x knobs) x (2 + 2 x calibrated parameters)`` with
        bands, ``1 + 2 x knobs`` without;
        :mod:`cvtlab.tuning.progress`: what it raises stops the table and propagates).

    Returns
    -------
    SensitivityResult

    Examples
    --------
    >>> import cvtlab
    >>> table = cvtlab.sensitivity("baja-gx9-ch440", time_domain=False)
    >>> table.per_unit("primary.flyweight_mass", "held_shift_speed_rpm") < 0  # heavier: lower
    True
    """
    from cvtlab.tuning.bands import calibration_covariance, prediction_bands
    from cvtlab.tuning.progress import Progress

    if isinstance(setup, str):
        from cvtlab.examples import example

        setup = example(setup)
    knobs = _knobs(setup, parts)
    tiers = ("batch", "curve", "launch", "drag") if time_domain else ("batch", "curve")
    carried = calibration_covariance(setup)
    covariance = carried if bands else None
    runs = 1 + 2 * len(knobs)
    # the table, then (bands) prediction_bands' centre and two per calibrated parameter
    total = runs * (1 + (1 + 2 * len(covariance.keys) if covariance is not None else 0))
    with Progress(progress, total, "sensitivity table") as bar:
        table, base = _table(setup, knobs, distance, tiers, bar.advance)
        found = {}
        if covariance is not None:
            def flat(trial):
                entries, _ = _table(trial, knobs, distance, tiers, bar.advance)
                return {f"{k}|{m}": v for k, row in entries.items() for m, v in row.items()}

            found = prediction_bands(setup, flat, covariance=covariance)
        bar.finish()
    columns = {"knob": np.array([k.key for k in knobs], dtype=object),
               "unit": np.array([k.tuner_label for k in knobs], dtype=object),
               "step_si": np.array([k.tuner_step for k in knobs], float)}
    for metric in TABLE_METRICS:
        columns[f"d_{metric}"] = np.array([table[k.key][metric] for k in knobs], float)
        columns[f"d_{metric}_band"] = np.array(
            [found[f"{k.key}|{metric}"].standard_error if f"{k.key}|{metric}" in found
             else math.nan for k in knobs], float)
    left_out = []
    if ALTITUDE not in knobs:
        left_out.append("engine.altitude (per 1,000 ft): this setup schema has no "
                        "engine.altitude field yet (SAE J1349 correction)")
    if not time_domain:
        left_out.append("time to 300 wheel rpm and drag time: time_domain=False")
    summary = {"setup": setup.name, "base": {m: base.get(m) for m in TABLE_METRICS},
               "drag_distance": str(distance), "left_out": left_out,
               "bands": ("from the calibration covariance" if covariance is not None else
                         "not asked (bands=False)" if carried is not None else
                         "none (the setup carries no calibration covariance)"),
               "batch_keys": sorted(batch_keys(setup) & {k.key for k in knobs}),
               "method": "central differences of full runs, one tuner unit either side"}
    return SensitivityResult(columns=columns, summary=summary,
                             meta={"solver": "sensitivity", "setup": setup.name})
