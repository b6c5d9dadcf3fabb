"""The facade: one call per job, from a setup (or an already built model) to a result.

The jobs (:mod:`cvtlab.jobs`: simulate, shift curve, batch metrics, force map, fixed ratio,
gearbox comparison), prediction bands on any of them, and the tuning commands built on them
(tune, sweep, sensitivity, advise, procedure). Quantities may be SI floats or strings with
units (``"500 ft"``, ``"10 %"``). These are the names ``cvtlab`` exports at its top level.

>>> import cvtlab
>>> setup = cvtlab.example("baja-gx9-ch440")
>>> run = cvtlab.simulate(setup, "drag", distance="100 ft")
>>> run.success and 3.0 < run.summary["elapsed_time_s"] < 6.0
True
>>> curve = cvtlab.shift_curve(setup)
>>> 2500 < curve.summary["held_shift_speed_rpm"] < 3500
True
"""

from __future__ import annotations

from cvtlab.errors import SetupError
from cvtlab.jobs import (
    build_model,
    fixed_ratio,
    force_map,
    gearbox_comparison,
    model_of,
    shift_curve,
    shift_metrics,
    simulate,
)


def _numbers(mapping) -> dict:
    import math

    return {k: float(v) for k, v in mapping.items()
            if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)}


def prediction_bands(setup, job="shift_curve", *, evaluate=None, **arguments):
    """Predicted metrics with their one-standard-error bands from the calibration.

    The covariance of a calibrated setup's ``[calibration]`` record is carried to each
    metric by first-order propagation (:func:`cvtlab.tuning.bands.prediction_bands`):
    ``2 n + 1`` runs of the job for ``n`` fitted parameters.

    Parameters
    ----------
    setup : Setup
        A setup calibrated by ``cvtlab calibrate`` (or a tune made from one).
    job : str or Experiment
        ``"shift_curve"`` (the curve's summary), or an experiment for :func:`simulate`
        (``"launch"``, ``"drag"``, ...): the run's summary and its launch and shift-shape
        metrics (:func:`cvtlab.metrics.run_metrics`).
    evaluate : callable, optional
        Instead of a job: ``evaluate(setup) -> {metric: float}``.
    **arguments
        For the job (``distance="500 ft"``, ``throttle=0.8``, ...).

    Returns
    -------
    dict of str to Band
        ``band.value``, ``band.standard_error`` in the metric's unit (its name's suffix).

    Examples
    --------
    >>> import cvtlab
    >>> bands = cvtlab.prediction_bands(cvtlab.example("baja-gx9-ch440"))
    >>> band = bands["held_shift_speed_rpm"]
    >>> 2800 < band.value < 3400 and 0 < band.standard_error < 200
    True
    """
    from cvtlab.tuning.bands import prediction_bands as bands

    if evaluate is None:
        if job == "shift_curve":
            def evaluate(trial):
                return _numbers(shift_curve(trial, **arguments).summary)
        else:
            from cvtlab.metrics import run_metrics
            from cvtlab.solvers.simulate import SolverOptions

            # the metrics read the summary's columns only, unless other options are given
            arguments.setdefault("solver_options", SolverOptions(output="summary"))

            def evaluate(trial):
                run = simulate(trial, job, **arguments)
                shape = run_metrics(run, reduction=trial.driveline.reduction, ratio_range=(
                    trial.ratio_range.low_ratio, trial.ratio_range.high_ratio))
                return {**_numbers(shape), **_numbers(run.summary)}
    elif arguments or job != "shift_curve":
        raise SetupError("give a job with its arguments, or evaluate, not both",
                         key="evaluate")
    return bands(setup, evaluate)



def tune(setup, targets, **options):
    """Tunes that meet ``targets`` on real parts, verified in the time domain and ranked
    (:func:`cvtlab.tuning.tune.tune`: ``vary``, ``parts``, ``verify``, ...).

    Examples
    --------
    >>> import cvtlab
    >>> best = cvtlab.tune("baja-gx9-ch440", ["held_shift=3050 rpm"], verify=1)
    >>> bool(abs(best["held_shift_speed_rpm"][0] - 3050) < 30)
    True
    """
    from cvtlab.tuning.tune import tune as run

    return run(setup, targets, **options)


def sweep(setup, vary, **options):
    """Metrics over a grid or Latin hypercube of setup values, resumable, here or on Dask
    (:func:`cvtlab.tuning.sweep.sweep`)."""
    from cvtlab.tuning.sweep import sweep as run

    return run(setup, vary, **options)


def sensitivity(setup, **options):
    """Change of each metric per tuner unit (a gram, 2 deg of helix, a hole, a spring step)
    by central differences of full runs (:func:`cvtlab.tuning.sensitivity.sensitivity`)."""
    from cvtlab.tuning.sensitivity import sensitivity as run

    return run(setup, **options)


def advise(setup, **options):
    """What is wrong with a logged or simulated launch and what to change, quantified
    (:func:`cvtlab.tuning.advise.advise`)."""
    from cvtlab.tuning.advise import advise as run

    return run(setup, **options)


def procedure(setup, **options):
    """The thesis's ten-step tuning procedure run on a setup
    (:func:`cvtlab.tuning.procedure.procedure`)."""
    from cvtlab.tuning.procedure import procedure as run

    return run(setup, **options)


__all__ = ["advise", "build_model", "fixed_ratio", "force_map", "gearbox_comparison",
           "model_of", "prediction_bands", "procedure", "sensitivity", "shift_curve",
           "shift_metrics", "simulate", "sweep", "tune"]
