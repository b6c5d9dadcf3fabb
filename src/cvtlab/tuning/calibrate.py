"""Calibration: fit uncertain physical parameters of a setup to logged launches.

Every log is simulated as the ``launch`` scenario (time 0 = throttle opening, engine at idle,
vehicle at rest, as :mod:`cvtlab.io.logs` places time 0 in a log), each with its own tune
(the hardware of that run), all with the same fitted parameters. The misfit is a weighted
least-squares vector per log:

* the traces: engine speed and wheel speed on the log's grid from 0 to its end, divided by
  ``sigma_engine_rpm`` (50 rpm) and ``sigma_wheel_rpm`` (10 rpm) and by ``sqrt(n)``, so each
  trace weighs like one metric however long the log is;
* the metrics of :func:`cvtlab.metrics.run_metrics`, the same function on both sides: launch
  rpm, held shift rpm and time to 300 wheel rpm, divided by ``sigma_launch_rpm`` (50 rpm),
  ``sigma_held_rpm`` (15 rpm) and ``sigma_t300_s`` (0.05 s).

:func:`scipy.optimize.least_squares` (trust-region reflective, bounds) works on parameters
mapped to [0, 1] between their bounds (log-spaced where :class:`Parameter` says so). The
uncertainty is the usual linearised one, ``cov = s^2 (J^T J)^-1`` with ``s^2`` the residual
variance (cost x 2 / (m - n)), reported as standard errors and a correlation matrix; a
parameter on a bound is flagged, its error then means little.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from cvtlab.errors import SetupError, SolverError
from cvtlab.io.overrides import with_values
from cvtlab.results import Result
from cvtlab.tuning.parameters import parameter, value_of

SIGMAS = {"engine_rpm": 50.0, "wheel_rpm": 10.0, "launch_rpm": 50.0, "held_rpm": 15.0,
          "t300_s": 0.05}
#: Finite-difference step of the Jacobian, as a fraction of each parameter's bound range:
#: wide enough to step over the small kinks that mode changes leave in the residuals (a
#: first pass), then finer to polish.
DIFF_STEP = 2e-2
#: The polishing pass that follows, from the coarse optimum.
FINE_DIFF_STEP = 1e-3
#: metric key of run_metrics -> sigma key
METRICS = {"launch_speed_rpm": "launch_rpm", "held_shift_speed_rpm": "held_rpm",
           "time_to_300_wheel_rpm_s": "t300_s"}
#: tunes.csv column -> (setup key, how to get the value)
TUNE_KEYS = {"k_p": "primary.spring_rate", "k_s": "secondary.spring_rate",
             "kappa_s": "secondary.torsion_rate", "theta_helix": "secondary.helix_angle",
             "pretension_twist": "secondary.torsion_preload", "idle": "engine.idle_speed"}


@dataclass
class LoggedRun:
    """A log to calibrate on, with the setup overrides that make its tune."""

    log: object
    label: str
    overrides: list = field(default_factory=list)


def tune_overrides(tune: dict, setup) -> list[str]:
    """``--set`` style overrides for a ``tunes.csv`` row (:func:`cvtlab.io.logs.read_tunes`):
    springs, torsion rate and preload (hole -> twist), helix angle, idle, and the flyweight
    mass per arm (``m_fly`` is the total of all arms)."""
    overrides = [f"{key}={tune[column]}" for column, key in TUNE_KEYS.items()
                 if tune.get(column)]
    if tune.get("m_fly"):
        from cvtlab.units import to_si

        per_arm = to_si(tune["m_fly"], "mass") / setup.primary.flyweight_count
        overrides.append(f"primary.flyweight_mass={per_arm * 1e3:.6g} g")
    return overrides


class CalibrationResult(Result):
    """Fitted parameters with uncertainty, per-log residuals and metrics.

    ``columns``: ``parameter`` index rows — ``initial``, ``fitted``, ``std_error``,
    ``low_bound``, ``high_bound`` (SI) and ``on_bound`` (0/1). ``summary``: the fitted
    values and errors in display units, ``cost``, ``residual_rms``, per-log residuals and
    measured/simulated metrics. ``meta``: ``keys``, ``correlation`` (list of lists),
    ``logs``, settings. :attr:`setup` is the calibrated setup, :attr:`runs` the
    ``(label, log, simulation)`` triples at the fit.
    """

    def plot(self, path=None, **kwargs):
        """Measured vs simulated engine rpm and wheel speed vs time and rpm vs speed, one
        row per log (:func:`cvtlab.plotting.calibration.plot_calibration`)."""
        from cvtlab.plotting.calibration import plot_calibration

        return plot_calibration(self, path, **kwargs)

    @property
    def setup(self):
        return getattr(self, "_setup", None)

    @property
    def runs(self):
        return getattr(self, "_runs", [])


def _simulate(setup, duration):
    """A logged launch is simulated as the ``launch`` scenario over the log's time span."""
    from cvtlab.experiments import Experiment
    from cvtlab.model import build_model
    from cvtlab.solvers.simulate import simulate

    return simulate(build_model(setup), Experiment.launch(duration))


def _trace_residuals(sim, log, column, sigma):
    t = np.asarray(log["time_s"], float)
    measured = np.asarray(log[column], float)
    keep = (t >= 0.0) & np.isfinite(measured) & (t <= sim["time_s"][-1])
    simulated = np.interp(t[keep], sim["time_s"], sim[column])
    n = max(int(keep.sum()), 1)
    return (simulated - measured[keep]) / (sigma * math.sqrt(n))


def _metric_residuals(sim_metrics, log_metrics, sigmas):
    out = []
    for key, sigma_key in METRICS.items():
        a, b = sim_metrics.get(key), log_metrics.get(key)
        if b is None or not np.isfinite(b):
            continue
        if a is None or not np.isfinite(a):
            a = b + 10.0 * sigmas[sigma_key]  # not reached in the run: a large, finite miss
        out.append((a - b) / sigmas[sigma_key])
    return out


def calibrate(setup, runs, fit, *, bounds=None, sigmas=None, max_evaluations=200,
              progress=False) -> CalibrationResult:
    """Fit the setup values ``fit`` to logged launches.

    Parameters
    ----------
    setup : Setup
        The base setup (its values are the starting point).
    runs : sequence of LoggedRun, or of (LogRun, overrides)
        The logs, each with the overrides that make its tune (:func:`tune_overrides`).
    fit : sequence of str
        Keys of :data:`cvtlab.tuning.parameters.PARAMETERS`, e.g. ``["belt.friction",
        "primary.deadzone"]``.
    bounds : dict, optional
        ``{key: (low, high)}`` in SI, replacing the default bounds.
    sigmas : dict, optional
        Replacements for :data:`SIGMAS` (the residual scales; module docstring).
    max_evaluations : int
        Limit on model evaluations (each simulates every log once).
    progress : bool
        Show a rich progress line.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    SetupError
        Unknown parameter, bad bounds, a start value outside them, no usable log.
    SolverError
        A simulation failed during the fit (with the parameter values).

    Examples
    --------
    A simulated "log" of the Baja car with 0.04 rolling resistance, fitted from 0.02:

    >>> import cvtlab
    >>> truth = cvtlab.example("baja-gx9-ch440", ["vehicle.rolling_resistance=0.04"])
    >>> log = cvtlab.simulate(truth, "launch", duration=4.0)
    >>> start = cvtlab.example("baja-gx9-ch440", ["vehicle.rolling_resistance=0.02"])
    >>> fit = calibrate(start, [(log, [])], ["vehicle.rolling_resistance"])
    >>> round(float(fit["fitted"][0]), 4)
    0.04
    """
    from scipy.optimize import least_squares

    from cvtlab.metrics import run_metrics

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
    runs = [r if isinstance(r, LoggedRun) else LoggedRun(r[0], f"log {i + 1}", list(r[1]))
            for i, r in enumerate(runs)]
    if not runs:
        raise SetupError("calibration needs at least one log", key="logs")
    bases = [_with_overrides(setup, run.overrides) for run in runs]
    start = []
    for p in params:
        value = value_of(setup, p.key)
        if not p.low <= value <= p.high:
            raise SetupError(f"the start value lies outside the bounds {p.low:g}..{p.high:g} "
                             "(SI); give bounds that include it", key=p.key, value=value)
        start.append(value)
    ratio = (setup.ratio_range.low_ratio, setup.ratio_range.high_ratio)
    reduction = setup.driveline.reduction
    measured = [run_metrics(run.log, reduction=reduction, ratio_range=ratio) for run in runs]
    # each run lasts as long as its log: the held-shift median and the other metrics then
    # cover the same time span on both sides
    durations = [float(np.nanmax(np.asarray(run.log["time_s"], float))) for run in runs]
    for run, duration in zip(runs, durations, strict=True):
        if not duration > 0:
            raise SetupError("the log has no samples after time 0 (the throttle opening)",
                             key="logs", value=run.label)

    def to_x(values):
        return np.array([_unit(p, v) for p, v in zip(params, values, strict=True)])

    def to_values(x):
        return [_from_unit(p, u) for p, u in zip(params, x, strict=True)]

    state = {"evaluations": 0}
    tracker = _Progress(progress, max_evaluations)

    def simulate_all(values):
        sims = []
        for base, run, duration in zip(bases, runs, durations, strict=True):
            trial = with_values(base, dict(zip(keys, values, strict=True)))
            try:
                sims.append(_simulate(trial, duration))
            except SolverError as exc:
                shown = ", ".join(f"{k}={v:.6g}" for k, v in zip(keys, values, strict=True))
                raise SolverError(f"calibration: the run for {run.label} failed at {shown}: "
                                  f"{exc}") from exc
        return sims

    def residuals(x):
        values = to_values(x)
        sims = simulate_all(values)
        out = []
        for sim, run, logm in zip(sims, runs, measured, strict=True):
            out.extend(_trace_residuals(sim, run.log, "engine_speed_rpm", sigmas["engine_rpm"]))
            out.extend(_trace_residuals(sim, run.log, "wheel_speed_rpm", sigmas["wheel_rpm"]))
            simm = run_metrics(sim, reduction=reduction, ratio_range=ratio)
            out.extend(_metric_residuals(simm, logm, sigmas))
        state["evaluations"] += 1
        tracker.advance(float(np.sum(np.square(out))) / 2)
        return np.asarray(out, float)

    x0 = np.clip(to_x(start), 0.0, 1.0)
    initial_cost = float(np.sum(residuals(x0) ** 2) / 2)
    try:
        solution = least_squares(residuals, x0, bounds=(0.0, 1.0), diff_step=DIFF_STEP,
                                 x_scale=1.0, max_nfev=max_evaluations, method="trf")
        left = max_evaluations - solution.nfev
        if left > 2 * len(params):  # polish with a finer Jacobian from the coarse optimum
            fine = least_squares(residuals, solution.x, bounds=(0.0, 1.0),
                                 diff_step=FINE_DIFF_STEP, x_scale=1.0, max_nfev=left,
                                 method="trf")
            if fine.cost <= solution.cost:
                solution = fine
    finally:
        tracker.close()
    fitted = to_values(solution.x)
    m, n = solution.fun.size, len(params)
    jac = np.asarray(solution.jac, float) * np.array(
        [_slope(p, u) for p, u in zip(params, solution.x, strict=True)])[None, :]
    variance = 2.0 * solution.cost / max(m - n, 1)
    try:
        cov = variance * np.linalg.inv(jac.T @ jac)
        std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(std, std)
    except np.linalg.LinAlgError:
        std = np.full(n, np.nan)
        corr = np.full((n, n), np.nan)
    on_bound = (solution.x <= 1e-3) | (solution.x >= 1 - 1e-3)
    calibrated = with_values(setup, dict(zip(keys, fitted, strict=True)))
    sims = simulate_all(fitted)
    per_log = []
    for sim, run, logm in zip(sims, runs, measured, strict=True):
        simm = run_metrics(sim, reduction=reduction, ratio_range=ratio)
        rms_e = _rms(sim, run.log, "engine_speed_rpm")
        rms_w = _rms(sim, run.log, "wheel_speed_rpm")
        per_log.append({"log": run.label, "engine_rms_rpm": rms_e, "wheel_rms_rpm": rms_w,
                        **{f"measured_{k}": logm.get(k) for k in METRICS},
                        **{f"simulated_{k}": simm.get(k) for k in METRICS}})
    summary = {}
    for p, value, error, flag in zip(params, fitted, std, on_bound, strict=True):
        unit = f"_{p.unit}" if p.unit else ""
        summary[f"{p.key}{unit}"] = p.display(value)
        summary[f"{p.key}_std_error{unit}"] = p.display(value + error) - p.display(value) \
            if np.isfinite(error) else None
        if flag:
            summary[f"{p.key}_on_bound"] = True
    summary.update(initial_cost=initial_cost, cost=float(solution.cost),
                   residual_rms=float(np.sqrt(np.mean(solution.fun ** 2))),
                   evaluations=state["evaluations"], optimizer_status=int(solution.status),
                   optimizer_message=str(solution.message), per_log=per_log)
    columns = {"initial": np.array(start), "fitted": np.array(fitted), "std_error": std,
               "low_bound": np.array([p.low for p in params]),
               "high_bound": np.array([p.high for p in params]),
               "on_bound": on_bound.astype(float)}
    result = CalibrationResult(columns=columns, summary=summary, meta={
        "keys": keys, "units": [p.unit for p in params], "correlation": corr.tolist(),
        "logs": [r.label for r in runs], "overrides": [r.overrides for r in runs],
        "sigmas": sigmas, "metrics": list(METRICS)})
    result._setup = calibrated
    result._runs = [(r.label, r.log, s) for r, s in zip(runs, sims, strict=True)]
    return result


def _with_overrides(setup, overrides):
    """The setup with a run's tune (in memory, as ``--set`` does)."""
    from cvtlab.io.overrides import override_setup

    return override_setup(setup, overrides, option="tunes.csv") if overrides else setup


def _rms(sim, log, column):
    t = np.asarray(log["time_s"], float)
    measured = np.asarray(log[column], float)
    keep = (t >= 0.0) & np.isfinite(measured) & (t <= sim["time_s"][-1])
    return float(np.sqrt(np.mean((np.interp(t[keep], sim["time_s"], sim[column])
                                  - measured[keep]) ** 2)))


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
    ``[calibration]`` record lists what was fitted, to which logs, and the residuals."""
    import datetime

    from cvtlab.tuning.parameters import PARAMETERS

    setup = result.setup
    date = date or datetime.date.today().isoformat()
    logs = result.meta["logs"]
    annotations = dict(setup.annotations)
    fitted = []
    for key, value, error, on_bound in zip(result.meta["keys"], result["fitted"],
                                           result["std_error"], result["on_bound"],
                                           strict=True):
        p = PARAMETERS[key]
        error_text = f" +- {p.text(error, 2)}" if np.isfinite(error) and not on_bound else ""
        bound_text = " (on its bound)" if on_bound else ""
        text = f"{p.text(value)}{error_text}{bound_text}"
        fitted.append(f"{key} = {text}")
        annotations[key] = {"source": f"calibrated by cvtlab calibrate on {date} to "
                                      f"{len(logs)} logged runs ({', '.join(logs)}): {text}"}
    residuals = []
    for row in result.summary["per_log"]:
        parts = [f"engine {row['engine_rms_rpm']:.0f} rpm rms", f"wheel "
                 f"{row['wheel_rms_rpm']:.1f} rpm rms"]
        for key, label, unit, digits in (("launch_speed_rpm", "launch", "rpm", 0),
                                         ("held_shift_speed_rpm", "held", "rpm", 0),
                                         ("time_to_300_wheel_rpm_s", "300 wheel rpm at", "s",
                                          2)):
            sim, meas = row[f"simulated_{key}"], row[f"measured_{key}"]
            if sim is not None and meas is not None:
                parts.append(f"{label} {sim:.{digits}f} vs {meas:.{digits}f} {unit} measured")
        residuals.append(f"{row['log']}: " + ", ".join(parts))
    scales = ", ".join(f"{k} {v:g}" for k, v in result.meta["sigmas"].items())
    calibration = {
        "method": "cvtlab calibrate: least squares (scipy trust-region reflective) on engine "
                  "and wheel rpm traces and the launch, held-shift and 300-wheel-rpm metrics "
                  "of cvtlab.metrics, launch scenario from idle",
        "date": date, "fitted": fitted, "logs": list(logs), "residuals": residuals,
        "metrics": [f"residual rms {result.summary['residual_rms']:.4g} (dimensionless; "
                    f"residuals scaled by {scales})"],
    }
    calibration.update(_covariance_entries(result))
    return dataclasses.replace(setup, annotations=annotations, calibration=calibration)


def _covariance_entries(result) -> dict:
    """The covariance of the parameters the data pinned (finite error, off their bounds):
    what :mod:`cvtlab.tuning.bands` carries to predictions."""
    from cvtlab.tuning.bands import covariance_record

    keys = result.meta["keys"]
    pinned = [i for i, (error, on_bound) in enumerate(zip(result["std_error"],
                                                          result["on_bound"], strict=True))
              if np.isfinite(error) and not on_bound]
    if not pinned:
        return {}
    correlation = np.asarray(result.meta["correlation"], dtype=float)[np.ix_(pinned, pinned)]
    return covariance_record([keys[i] for i in pinned],
                             [float(result["std_error"][i]) for i in pinned], correlation)
