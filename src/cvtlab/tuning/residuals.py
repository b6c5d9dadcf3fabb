"""The misfit of a calibration: model against logs, per run and per tune, as one vector.

Every logged run is simulated with its own tune and idle; the same function,
:func:`cvtlab.metrics.run_metrics`, measures the log and the simulation. The residuals,
each divided by its scale (:data:`SIGMAS`):

* ``bins`` — per tune, the mean over that tune's runs of the engine rpm in each CVT-ratio
  bin (:data:`cvtlab.metrics.RATIO_BIN_EDGES`), model minus logs: the *shape* of the shift,
  which the held median alone does not see (30 rpm);
* ``held`` — per run, the held shift over ratio 1 to 3 (25 rpm);
* ``t300`` — per run, the time to 300 wheel rpm from the wheels' first movement (0.05 s);
* ``launch`` — per run, the engine rpm when the wheels start to turn (60 rpm);
* ``traces`` — per run, engine and wheel rpm on the log's grid (50 and 10 rpm, divided by
  the square root of the sample count so that a trace weighs like one metric);
* priors — ``(value - mean) / sigma`` for each parameter given a prior (a value known
  roughly from elsewhere, e.g. a manufacturer's comment), so that the fit and its errors
  include that knowledge.

A metric the log has and the run does not reach becomes a large finite miss (10 scales),
never a NaN; a metric the log lacks is left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cvtlab.errors import SetupError
from cvtlab.metrics import ratio_bin_keys, run_metrics

SIGMAS = {"bin_rpm": 30.0, "held_rpm": 25.0, "t300_s": 0.05, "launch_rpm": 60.0,
          "engine_rpm": 50.0, "wheel_rpm": 10.0}
RESIDUALS = ("bins", "held", "t300", "launch", "traces")
DEFAULT_RESIDUALS = ("bins", "held", "t300", "launch")
#: residual name -> (run_metrics key, sigma key)
RUN_METRICS = {"held": ("held_shift_1_3_speed_rpm", "held_rpm"),
               "t300": ("time_to_300_wheel_rpm_from_move_s", "t300_s"),
               "launch": ("launch_speed_rpm", "launch_rpm")}
MISSED = 10.0


@dataclass
class LoggedRun:
    """A log to calibrate on, with the overrides that make its tune.

    ``tune`` groups runs of the same hardware for the per-tune shape residuals; by default
    runs whose overrides agree apart from the idle speed share a tune.
    """

    log: object
    label: str
    overrides: list = field(default_factory=list)
    tune: str | None = None


def tune_groups(runs) -> dict[str, list[int]]:
    """Tune label -> indices of its runs (labels given, or ``tune 1``, ``tune 2``...)."""
    groups: dict[str, list[int]] = {}
    keys: dict[tuple, str] = {}
    for index, run in enumerate(runs):
        label = run.tune
        if label is None:
            hardware = tuple(sorted(str(o) for o in run.overrides
                                    if not str(o).startswith("engine.idle_speed")))
            label = keys.setdefault(hardware, f"tune {len(keys) + 1}")
        groups.setdefault(label, []).append(index)
    return groups


def check_residuals(names) -> tuple[str, ...]:
    names = tuple(dict.fromkeys(names))
    unknown = [n for n in names if n not in RESIDUALS]
    if unknown or not names:
        raise SetupError(f"expected some of {', '.join(RESIDUALS)}", key="residuals",
                         value=unknown or names)
    return names


def metrics_of(run, setup) -> dict:
    """The calibration's metrics of a log or a simulation of ``setup``'s car."""
    return run_metrics(run, reduction=setup.driveline.reduction, ratio_range=(
        setup.ratio_range.low_ratio, setup.ratio_range.high_ratio))


def _scaled(simulated, measured, sigma) -> float | None:
    if measured is None or not math.isfinite(measured):
        return None
    if simulated is None or not math.isfinite(simulated):
        return MISSED
    return (simulated - measured) / sigma


def _trace(sim, log, column, sigma) -> np.ndarray:
    t = np.asarray(log["time_s"], float)
    measured = np.asarray(log[column], float)
    keep = (t >= 0.0) & np.isfinite(measured) & (t <= sim["time_s"][-1])
    simulated = np.interp(t[keep], sim["time_s"], sim[column])
    return (simulated - measured[keep]) / (sigma * math.sqrt(max(int(keep.sum()), 1)))


def tune_means(metrics: list[dict], groups: dict[str, list[int]]) -> dict[str, dict]:
    """Per tune, the mean over its runs of each metric (NaN-aware; None where no run has
    it)."""
    out = {}
    for label, indices in groups.items():
        means = {}
        for key in (*ratio_bin_keys(), *(k for k, _ in RUN_METRICS.values())):
            values = [metrics[i].get(key) for i in indices]
            values = [v for v in values if v is not None and math.isfinite(v)]
            means[key] = float(np.mean(values)) if values else None
        out[label] = means
    return out


def misfit(sims, runs, measured, groups, names, sigmas, setup) -> tuple[np.ndarray, list]:
    """The residual vector (module docstring) and the simulations' metrics."""
    simulated = [metrics_of(sim, setup) for sim in sims]
    out: list[float] = []
    if "bins" in names:
        model, logs = tune_means(simulated, groups), tune_means(measured, groups)
        for label in groups:
            for key in ratio_bin_keys():
                value = _scaled(model[label][key], logs[label][key], sigmas["bin_rpm"])
                if value is not None:
                    out.append(value)
    for sim, run, sim_m, log_m in zip(sims, runs, simulated, measured, strict=True):
        for name, (key, sigma) in RUN_METRICS.items():
            if name in names:
                value = _scaled(sim_m.get(key), log_m.get(key), sigmas[sigma])
                if value is not None:
                    out.append(value)
        if "traces" in names:
            out.extend(_trace(sim, run.log, "engine_speed_rpm", sigmas["engine_rpm"]))
            out.extend(_trace(sim, run.log, "wheel_speed_rpm", sigmas["wheel_rpm"]))
    return np.asarray(out, float), simulated


def trace_rms(sim, log, column) -> float:
    """RMS of simulated minus logged ``column`` over the log's samples from time 0."""
    t = np.asarray(log["time_s"], float)
    measured = np.asarray(log[column], float)
    keep = (t >= 0.0) & np.isfinite(measured) & (t <= sim["time_s"][-1])
    return float(np.sqrt(np.mean((np.interp(t[keep], sim["time_s"], sim[column])
                                  - measured[keep]) ** 2)))
