"""Calibration: fit uncertain physical parameters of a car to logged launches of its tunes.

Every log is simulated as the ``launch`` experiment (time 0 = throttle opening, engine at
idle, vehicle at rest, as :mod:`cvtlab.io.logs` places time 0 in a log), each with its own
tune and idle, all with the *same* fitted parameters: several tunes of one car in one fit is
the normal case, and it is what lets the fit tell physics from tune (a parameter that only
one tune could move would be a per-tune fudge). The misfit is
:func:`cvtlab.tuning.residuals.misfit`: the shape of the shift per tune (engine rpm in
CVT-ratio bins), the held shift, the time to 300 wheel rpm and the launch rpm per run, and
priors.

:func:`scipy.optimize.least_squares` (trust-region reflective, bounds) works on parameters
mapped to [0, 1] between their bounds (log-spaced where :class:`Parameter` says so), first
with a finite-difference step of 2 % of each range (to step over the small kinks that the
hybrid model's mode changes leave in the residuals), then polished with a finer one. The
uncertainty is the linearised one, ``cov = s^2 (J^T J)^-1`` with ``s^2`` the residual
variance (cost x 2 / (m - n)) and ``J`` in SI; a parameter is reported

* **on a bound** when the optimum presses against one (its error means little: widen the
  bound or fix the parameter);
* **not pinned** when its standard error exceeds a quarter of its bound range or half its
  value (the data do not determine it: measure it, or give it a prior);
* **pinned by its prior** when the logs alone would leave it more than twice as uncertain
  (the prior, not the data, sets its value);
* **pinned** otherwise.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from cvtlab.errors import SetupError, SolverError
from cvtlab.io.overrides import with_values
from cvtlab.results import Result
from cvtlab.tuning.parameters import parameter, value_of
from cvtlab.tuning.residuals import (
    DEFAULT_RESIDUALS,
    SIGMAS,
    LoggedRun,
    check_residuals,
    metrics_of,
    misfit,
    trace_rms,
    tune_groups,
    tune_means,
)

DIFF_STEP = 2e-2
FINE_DIFF_STEP = 1e-3
#: a parameter whose standard error exceeds this share of its bound range is "not pinned"
UNPINNED_SHARE = 0.25
#: ... or half its value
UNPINNED_RELATIVE = 0.5
#: tunes.csv column -> setup key
TUNE_KEYS = {"k_p": "primary.spring_rate", "k_s": "secondary.spring_rate",
             "kappa_s": "secondary.torsion_rate", "theta_helix": "secondary.helix_angle",
             "idle": "engine.idle_speed"}


def tune_overrides(tune: dict, setup) -> list[str]:
    """``--set`` style overrides for a ``tunes.csv`` row (:func:`cvtlab.io.logs.read_tunes`):
    springs, torsion rate, helix angle, idle, the flyweight mass per arm (``m_fly`` is the
    total of all arms) and the torsion pretension: the hole itself when the setup knows its
    hole pitch (``secondary.torsion_hole_pitch``, which a calibration may then fit), else the
    nominal twist of ``tunes.csv``'s hole comment."""
    overrides = [f"{key}={tune[column]}" for column, key in TUNE_KEYS.items()
                 if tune.get(column)]
    if isinstance(tune.get("pretension"), int) and \
            setup.secondary.torsion_hole_pitch is not None:
        overrides.append(f"secondary.torsion_preload_hole={tune['pretension']}")
    elif tune.get("pretension_twist"):
        overrides.append(f"secondary.torsion_preload={tune['pretension_twist']}")
    if tune.get("m_fly"):
        from cvtlab.units import to_si

        per_arm = to_si(tune["m_fly"], "mass") / setup.primary.flyweight_count
        overrides.append(f"primary.flyweight_mass={per_arm * 1e3:.6g} g")
    return overrides


def tune_label(tune: dict) -> str | None:
    """A tuner's name for a ``tunes.csv`` row's tune: ``"38 deg / hole 6"``."""
    helix, hole = tune.get("theta_helix"), tune.get("pretension")
    if helix is None:
        return None
    return f"{helix} / hole {hole}" if hole is not None else str(helix)


class CalibrationResult(Result):
    """Fitted parameters with uncertainty, per-run and per-tune residuals.

    ``columns``: one row per parameter — ``initial``, ``fitted``, ``std_error``,
    ``low_bound``, ``high_bound`` (SI), ``on_bound`` and ``pinned`` (0/1). ``summary``: the
    fitted values and errors in display units, ``status`` per parameter, ``cost``,
    ``residual_rms``, ``per_log`` (measured and simulated metrics of each run, with the
    ratio bins) and ``per_tune`` (the means the shape residuals compare). ``meta``:
    ``keys``, ``correlation`` (list of lists), ``logs``, ``tunes``, ``priors``, settings.
    :attr:`setup` is the calibrated setup, :attr:`runs` the ``(label, log, simulation)``
    triples at the fit.
    """

    def plot(self, path=None, **kwargs):
        """Measured vs simulated runs: rpm against time and rpm against CVT ratio
        (:func:`cvtlab.plotting.calibration.plot_calibration`)."""
        from cvtlab.plotting.calibration import plot_calibration

        return plot_calibration(self, path, **kwargs)

    @property
    def setup(self):
        return getattr(self, "_setup", None)

    @property
    def runs(self):
        return getattr(self, "_runs", [])


def _simulate(setup, duration, output="full"):
    """A logged launch is simulated as the ``launch`` experiment over the log's time span
    (``output="summary"`` while fitting: the misfit reads speeds and time only)."""
    from cvtlab.experiments import Experiment
    from cvtlab.model import build_model
    from cvtlab.solvers.simulate import SolverOptions, simulate

    return simulate(build_model(setup), Experiment.launch(duration),
                    SolverOptions(output=output))


def _priors(priors, params) -> dict:
    """``{key: (mean, sigma)}`` SI, checked against the fitted keys."""
    out = {}
    keys = [p.key for p in params]
    for key, (mean, sigma) in (priors or {}).items():
        if key not in keys:
            raise SetupError("a prior is for a fitted parameter; fitted: " + ", ".join(keys),
                             key="priors", value=key)
        mean, sigma = float(mean), float(sigma)
        if not (math.isfinite(mean) and math.isfinite(sigma) and sigma > 0):
            raise SetupError("expected a finite mean and a standard deviation > 0",
                             key=f"priors {key}", value=(mean, sigma))
        out[key] = (mean, sigma)
    return out


def _runs(runs) -> list[LoggedRun]:
    runs = [r if isinstance(r, LoggedRun) else LoggedRun(r[0], f"log {i + 1}", list(r[1]))
            for i, r in enumerate(runs)]
    if not runs:
        raise SetupError("calibration needs at least one log", key="logs")
    for run in runs:
        duration = float(np.nanmax(np.asarray(run.log["time_s"], float)))
        if not duration > 0:
            raise SetupError("the log has no samples after time 0 (the throttle opening)",
                             key="logs", value=run.label)
    return runs


def calibrate(setup, runs, fit, *, bounds=None, sigmas=None, priors=None,
              residuals=DEFAULT_RESIDUALS, max_evaluations=200,
              progress=False) -> CalibrationResult:
    """Fit the setup values ``fit`` to logged launches of one or more tunes.

    Parameters
    ----------
    setup : Setup
        The base setup (its values are the starting point).
    runs : sequence of LoggedRun, or of (LogRun, overrides)
        The logs, each with the overrides that make its tune (:func:`tune_overrides`).
    fit : sequence of str
        Keys of :data:`cvtlab.tuning.parameters.PARAMETERS` (or ramp entries such as
        ``primary.ramp[2].angle``).
    bounds : dict, optional
        ``{key: (low, high)}`` in SI, replacing the default bounds.
    sigmas : dict, optional
        Replacements for :data:`cvtlab.tuning.residuals.SIGMAS`.
    priors : dict, optional
        ``{key: (mean, sigma)}`` in SI for fitted parameters known roughly from elsewhere.
    residuals : sequence of str
        Which misfit terms (:mod:`cvtlab.tuning.residuals`): ``bins``, ``held``, ``t300``,
        ``launch``, ``traces``.
    max_evaluations : int
        Limit on model evaluations (each simulates every log once).
    progress : bool
        Show a rich progress bar.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    SetupError
        Unknown parameter, bad bounds or prior, a start value outside the bounds, no log.
    SolverError
        A simulation failed during the fit (with the parameter values).

    Examples
    --------
    A simulated "log" of the Baja car with 0.09 rolling resistance, fitted from 0.06:

    >>> import cvtlab
    >>> truth = cvtlab.example("baja-gx9-ch440", ["vehicle.rolling_resistance=0.09"])
    >>> log = cvtlab.simulate(truth, "launch", duration=4.0)
    >>> start = cvtlab.example("baja-gx9-ch440", ["vehicle.rolling_resistance=0.06"])
    >>> fit = calibrate(start, [(log, [])], ["vehicle.rolling_resistance"])
    >>> round(float(fit["fitted"][0]), 3)
    0.09
    """
    from scipy.optimize import least_squares

    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int) or \
            max_evaluations < 1:
        raise SetupError("expected a whole number >= 1", key="max_evaluations",
                         value=max_evaluations)
    keys = list(dict.fromkeys(fit))
    if not keys:
        raise SetupError("name at least one parameter to fit", key="--fit")
    bounds = bounds or {}
    params = [parameter(k, bounds.get(k)) for k in keys]
    sigmas = {**SIGMAS, **(sigmas or {})}
    names = check_residuals(residuals)
    priors = _priors(priors, params)
    runs = _runs(runs)
    groups = tune_groups(runs)
    bases = [_with_overrides(setup, run.overrides) for run in runs]
    start = []
    for p in params:
        value = value_of(setup, p.key)
        if not p.low <= value <= p.high:
            raise SetupError(f"the start value lies outside the bounds {p.low:g}..{p.high:g} "
                             "(SI); give bounds that include it", key=p.key, value=value)
        start.append(value)
    measured = [metrics_of(run.log, setup) for run in runs]
    durations = [float(np.nanmax(np.asarray(run.log["time_s"], float))) for run in runs]

    def to_values(x):
        return [_from_unit(p, u) for p, u in zip(params, x, strict=True)]

    state = {"evaluations": 0}
    tracker = _Progress(progress, max_evaluations)

    def simulate_all(values, output="summary"):
        sims = []
        for base, run, duration in zip(bases, runs, durations, strict=True):
            trial = with_values(base, dict(zip(keys, values, strict=True)))
            try:
                sims.append(_simulate(trial, duration, output))
            except SolverError as exc:
                shown = ", ".join(f"{k}={v:.6g}" for k, v in zip(keys, values, strict=True))
                raise SolverError(f"calibration: the run for {run.label} failed at {shown}: "
                                  f"{exc}") from exc
        return sims

    def prior_terms(values):
        return [(value - priors[k][0]) / priors[k][1]
                for k, value in zip(keys, values, strict=True) if k in priors]

    def vector(x):
        values = to_values(x)
        out, _ = misfit(simulate_all(values), runs, measured, groups, names, sigmas, setup)
        out = np.concatenate([out, prior_terms(values)])
        state["evaluations"] += 1
        tracker.advance(float(np.sum(np.square(out))) / 2)
        return out

    x0 = np.clip([_unit(p, v) for p, v in zip(params, start, strict=True)], 0.0, 1.0)
    try:
        initial_cost = float(np.sum(vector(x0) ** 2) / 2)
        solution = least_squares(vector, x0, bounds=(0.0, 1.0), diff_step=DIFF_STEP,
                                 x_scale=1.0, max_nfev=max_evaluations, method="trf")
        left = max_evaluations - solution.nfev
        if left > 2 * len(params):
            fine = least_squares(vector, solution.x, bounds=(0.0, 1.0),
                                 diff_step=FINE_DIFF_STEP, x_scale=1.0, max_nfev=left,
                                 method="trf")
            if fine.cost <= solution.cost:
                solution = fine
    finally:
        tracker.close()
    fitted = to_values(solution.x)
    std, corr = _uncertainty(solution, params)
    data_std, _ = _uncertainty(solution, params, drop_last=len(priors))
    on_bound = (solution.x <= 1e-3) | (solution.x >= 1 - 1e-3)
    pinned = ~on_bound & np.isfinite(std) & (
        std <= UNPINNED_SHARE * np.array([p.high - p.low for p in params])) & (
        std <= UNPINNED_RELATIVE * np.abs(fitted))
    by_prior = np.array([k in priors for k in keys]) & pinned & ~(data_std <= 2 * std)
    sims = simulate_all(fitted, "full")  # kept with the result, plotted
    _, simulated = misfit(sims, runs, measured, groups, names, sigmas, setup)
    summary = _summary(params, fitted, std, on_bound, pinned, by_prior)
    summary.update(
        initial_cost=initial_cost, cost=float(solution.cost),
        residual_rms=float(np.sqrt(np.mean(solution.fun ** 2))),
        evaluations=state["evaluations"], optimizer_status=int(solution.status),
        optimizer_message=str(solution.message),
        per_log=_per_log(runs, sims, measured, simulated),
        per_tune=_per_tune(groups, measured, simulated))
    columns = {"initial": np.array(start), "fitted": np.array(fitted), "std_error": std,
               "low_bound": np.array([p.low for p in params]),
               "high_bound": np.array([p.high for p in params]),
               "on_bound": on_bound.astype(float), "pinned": pinned.astype(float),
               "pinned_by_prior": by_prior.astype(float)}
    result = CalibrationResult(columns=columns, summary=summary, meta={
        "keys": keys, "units": [p.unit for p in params], "correlation": corr.tolist(),
        "logs": [r.label for r in runs], "tunes": {k: [runs[i].label for i in v]
                                                   for k, v in groups.items()},
        "overrides": [r.overrides for r in runs], "priors": priors, "sigmas": sigmas,
        "reduction": setup.driveline.reduction,
        "residuals": list(names)})
    result._setup = with_values(setup, dict(zip(keys, fitted, strict=True)))
    result._runs = [(r.label, r.log, s) for r, s in zip(runs, sims, strict=True)]
    return result


def _uncertainty(solution, params, drop_last: int = 0):
    """Standard errors (SI) and correlations from the Jacobian at the optimum (without its
    last ``drop_last`` rows, the priors, for what the data alone say)."""
    n = len(params)
    rows = solution.fun.size - drop_last
    jac = np.asarray(solution.jac, float)[:rows] * np.array(
        [_slope(p, u) for p, u in zip(params, solution.x, strict=True)])[None, :]
    variance = 2.0 * solution.cost / max(solution.fun.size - n, 1)
    try:
        cov = variance * np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return np.full(n, np.inf), np.eye(n)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    return std, corr


def _status(on_bound, pinned, by_prior=False) -> str:
    if on_bound:
        return "on bound"
    if not pinned:
        return "not pinned"
    return "pinned by its prior" if by_prior else "pinned"


def _summary(params, fitted, std, on_bound, pinned, by_prior) -> dict:
    summary = {}
    for p, value, error, bound, pin, prior in zip(params, fitted, std, on_bound, pinned,
                                                  by_prior, strict=True):
        unit = f"_{p.unit}" if p.unit else ""
        summary[f"{p.key}{unit}"] = p.display(value)
        summary[f"{p.key}_std_error{unit}"] = (p.display(value + error) - p.display(value)
                                               if np.isfinite(error) else None)
        summary[f"{p.key}_status"] = _status(bound, pin, prior)
    return summary


def _per_log(runs, sims, measured, simulated) -> list[dict]:
    from cvtlab.metrics import ratio_bin_keys
    from cvtlab.tuning.residuals import RUN_METRICS

    keys = [key for key, _ in RUN_METRICS.values()] + ratio_bin_keys()
    rows = []
    for run, sim, log_m, sim_m in zip(runs, sims, measured, simulated, strict=True):
        rows.append({"log": run.label, "engine_rms_rpm": trace_rms(sim, run.log,
                                                                   "engine_speed_rpm"),
                     "wheel_rms_rpm": trace_rms(sim, run.log, "wheel_speed_rpm"),
                     **{f"measured_{k}": _finite(log_m.get(k)) for k in keys},
                     **{f"simulated_{k}": _finite(sim_m.get(k)) for k in keys}})
    return rows


def _per_tune(groups, measured, simulated) -> list[dict]:
    logs, model = tune_means(measured, groups), tune_means(simulated, groups)
    return [{"tune": label, "runs": len(groups[label]),
             **{f"measured_{k}": v for k, v in logs[label].items()},
             **{f"simulated_{k}": v for k, v in model[label].items()}} for label in groups]


def _finite(value):
    return float(value) if value is not None and math.isfinite(value) else None


def _with_overrides(setup, overrides):
    """The setup with a run's tune (in memory, as ``--set`` does)."""
    from cvtlab.io.overrides import override_setup

    return override_setup(setup, overrides, option="tunes.csv") if overrides else setup


def _unit(p, value):
    if p.log_scale:
        return (math.log(value) - math.log(p.low)) / (math.log(p.high) - math.log(p.low))
    return (value - p.low) / (p.high - p.low)


def _from_unit(p, u):
    u = min(max(float(u), 0.0), 1.0)
    if p.log_scale:
        return math.exp(math.log(p.low) + u * (math.log(p.high) - math.log(p.low)))
    return p.low + u * (p.high - p.low)


def _slope(p, u):
    """d unit / d value at ``u`` (to express the Jacobian in SI)."""
    if p.log_scale:
        return 1.0 / (_from_unit(p, u) * (math.log(p.high) - math.log(p.low)))
    return 1.0 / (p.high - p.low)


class _Progress:
    def __init__(self, enabled, total):
        self.bar = None
        if enabled:
            from rich.progress import Progress

            self.bar = Progress(transient=True)
            self.bar.start()
            self.task = self.bar.add_task("calibrating", total=total)

    def advance(self, cost):
        if self.bar is not None:
            self.bar.update(self.task, advance=1, description=f"calibrating (cost {cost:.4g})")

    def close(self):
        if self.bar is not None:
            self.bar.stop()


def calibrated_setup(result, *, date=None):
    """The calibrated setup with its provenance: each fitted field's ``source`` says it was
    fitted (value, standard error, the logs), ``estimated`` is dropped, and the
    ``[calibration]`` record lists what was fitted, to which logs, the residuals per run and
    per tune, and the covariance of the pinned parameters (for prediction bands)."""
    import datetime

    from cvtlab.tuning.parameters import parameter as parameter_of

    setup = with_values(result.setup, _rounded(result))
    date = date or datetime.date.today().isoformat()
    logs = result.meta["logs"]
    annotations = dict(setup.annotations)
    fitted = []
    for k, key in enumerate(result.meta["keys"]):
        p = parameter_of(key)
        value, error = result["fitted"][k], result["std_error"][k]
        status = _status(bool(result["on_bound"][k]), bool(result["pinned"][k]),
                         bool(result["pinned_by_prior"][k]))
        error_text = f" +- {p.text(error, 2)}" if np.isfinite(error) and status != \
            "on bound" else ""
        text = f"{p.text(value)}{error_text} ({status})"
        fitted.append(f"{key} = {text}")
        annotations[key] = {"source": f"calibrated by cvtlab calibrate on {date} to "
                                      f"{len(logs)} logged runs ({', '.join(logs)}): {text}"}
    calibration = {
        "method": "cvtlab calibrate: least squares (scipy trust-region reflective) on "
                  f"{', '.join(result.meta['residuals'])} of cvtlab.metrics (one parameter set "
                  "for every tune; each run simulated as a launch at its own tune and idle)",
        "date": date, "fitted": fitted, "logs": list(logs),
        "residuals": residual_lines(result),
        "metrics": [f"residual rms {result.summary['residual_rms']:.4g} (dimensionless; "
                    "residuals scaled by " + ", ".join(
                        f"{k} {v:g}" for k, v in result.meta["sigmas"].items()) + ")"],
    }
    priors = result.meta.get("priors") or {}
    if priors:
        calibration["note"] = "priors: " + "; ".join(
            f"{k} {parameter_of(k).text(m)} +- {parameter_of(k).text(s, 2)}"
            for k, (m, s) in priors.items())
    calibration.update(_covariance_entries(result))
    return dataclasses.replace(setup, annotations=annotations, calibration=calibration)


def _rounded(result) -> dict:
    """The fitted values rounded to a hundredth of their standard error or to five significant
    digits, whichever is finer (in display units): a setup file a person can read, with a
    shift far inside the error."""
    from cvtlab.tuning.parameters import parameter as parameter_of
    from cvtlab.units import to_si

    out = {}
    for k, key in enumerate(result.meta["keys"]):
        p = parameter_of(key)
        value, error = float(result["fitted"][k]), float(result["std_error"][k])
        shown = p.display(value)
        # at least five significant digits: a model can be sharper in one parameter than its
        # error suggests (the GX9 ramp's corner sits on a ratio-bin edge)
        digits = max(0, 4 - math.floor(math.log10(abs(shown)))) if shown else 6
        if np.isfinite(error) and error > 0:
            step = abs(p.display(value + error) - shown) / 100
            if step > 0:
                digits = max(digits, -math.floor(math.log10(step)))
        rounded = round(shown, digits)
        out[key] = to_si(f"{rounded!r} {p.unit}", p.dimension) if p.unit else rounded
    return out


def residual_lines(result) -> list[str]:
    """One line per tune (bins, held, t300, launch: model vs logs) and per run."""
    from cvtlab.metrics import ratio_bin_keys

    def pair(row, key, digits, unit):
        sim, meas = row.get(f"simulated_{key}"), row.get(f"measured_{key}")
        if sim is None or meas is None:
            return None
        return f"{sim:.{digits}f} vs {meas:.{digits}f} {unit}"

    lines = []
    for row in result.summary["per_tune"]:
        bins = []
        for key in ratio_bin_keys():
            sim, meas = row.get(f"simulated_{key}"), row.get(f"measured_{key}")
            bins.append("-" if sim is None or meas is None else f"{sim - meas:+.0f}")
        parts = [f"bins 3.0->0.9 model - logs {' '.join(bins)} rpm"]
        for key, label, digits, unit in _METRIC_TEXT:
            text = pair(row, key, digits, unit)
            if text:
                parts.append(f"{label} {text}")
        lines.append(f"{row['tune']} ({row['runs']} runs, means): " + ", ".join(parts))
    for row in result.summary["per_log"]:
        bins = []
        for key in ratio_bin_keys():
            sim, meas = row.get(f"simulated_{key}"), row.get(f"measured_{key}")
            bins.append("-" if sim is None or meas is None else f"{sim - meas:+.0f}")
        parts = [f"bins {' '.join(bins)} rpm", f"engine {row['engine_rms_rpm']:.0f} rpm rms"]
        for key, label, digits, unit in _METRIC_TEXT:
            text = pair(row, key, digits, unit)
            if text:
                parts.append(f"{label} {text}")
        lines.append(f"{row['log']}: " + ", ".join(parts))
    return lines


_METRIC_TEXT = (("held_shift_1_3_speed_rpm", "held (ratio 1-3)", 0, "rpm"),
                ("time_to_300_wheel_rpm_from_move_s", "t300 from move", 2, "s"),
                ("launch_speed_rpm", "launch", 0, "rpm"))


def _covariance_entries(result) -> dict:
    """The covariance of the parameters off their bounds (a parameter the data did not pin
    keeps its large error, so that it widens the bands): what :mod:`cvtlab.tuning.bands`
    carries to predictions."""
    from cvtlab.tuning.bands import covariance_record

    keys = result.meta["keys"]
    pinned = [i for i in range(len(keys))
              if not result["on_bound"][i] and np.isfinite(result["std_error"][i])]
    if not pinned:
        return {}
    correlation = np.asarray(result.meta["correlation"], dtype=float)[np.ix_(pinned, pinned)]
    return covariance_record([keys[i] for i in pinned],
                             [float(result["std_error"][i]) for i in pinned], correlation)


__all__ = ["CalibrationResult", "LoggedRun", "calibrate", "calibrated_setup", "tune_label",
           "tune_overrides"]
