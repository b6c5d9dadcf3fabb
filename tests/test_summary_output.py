"""``SolverOptions(output="summary")``, the sweeps' launch: the very summary, metrics and
columns of the full run, with only the columns the summary reads.

The summary-only run integrates the same way and computes its columns by the same
operations (the compiled path's grid pass the right-hand side's own, the reference path the
same vectorised arithmetic without the belt tensions), so every value is compared for
equality, not to a tolerance. The sweep-side callers (the tuning tiers' launch and drag
metrics, the calibration's fitting runs, the prediction bands) rely on it.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

import cvtlab
from cvtlab.constants import RPM
from cvtlab.experiments import Experiment
from cvtlab.metrics import run_metrics
from cvtlab.model import build_model
from cvtlab.solvers.simulate import SolverOptions, simulate
from cvtlab.solvers.simulate_output import SUMMARY_COLUMNS, column_names

PATHS = ["reference"] + (["compiled"] if importlib.util.find_spec("numba") else [])
# baja-gx9-ch440 has the traction-limited tyre (its columns) and the lagging governor;
# peer-reference-b runs Radau (a moving-sheave mass)
CASES = [("baja-gx9-ch440", Experiment.launch("6 s")),
         ("peer-reference-b", Experiment.launch("2 s")),
         ("thesis-arctic-cat-2004", Experiment.launch("6 s"))]


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("example, experiment", CASES)
def test_summary_output_is_the_full_runs_summary_and_columns(example, experiment, path):
    setup = cvtlab.example(example)
    model = build_model(setup)
    full = simulate(model, experiment, SolverOptions(compiled=path))
    summary = simulate(model, experiment, SolverOptions(compiled=path, output="summary"))
    assert full.statistics["path"] == summary.statistics["path"] == path
    kept = [name for name in SUMMARY_COLUMNS if name in full.columns]
    assert list(summary.columns) == kept
    assert len(kept) < len(full.columns)  # the tensions, forces and powers are left out
    for name in kept:
        np.testing.assert_array_equal(summary.columns[name], full.columns[name],
                                      err_msg=name)
    assert summary.summary.keys() == full.summary.keys()
    for key, value in full.summary.items():
        if key == "wall_time_s":  # the run's own timing
            continue
        assert _same(summary.summary[key], value), key
    ratio_range = (setup.ratio_range.low_ratio, setup.ratio_range.high_ratio)
    metrics_full = run_metrics(full, reduction=setup.driveline.reduction,
                               ratio_range=ratio_range)
    metrics_summary = run_metrics(summary, reduction=setup.driveline.reduction,
                                  ratio_range=ratio_range)
    for key, value in metrics_full.items():
        assert _same(metrics_summary[key], value), key


def test_the_tuning_tiers_launch_metrics_come_from_a_summary_run(monkeypatch):
    # evaluate.launch_metrics asks for the summary output, and its numbers are the full
    # run's metrics
    from cvtlab import jobs
    from cvtlab.tuning import evaluate

    setup = cvtlab.example("baja-gx9-ch440")
    seen = []
    original = jobs.simulate

    def spy(*args, solver_options=None, **kwargs):
        seen.append(solver_options.output)
        return original(*args, solver_options=solver_options, **kwargs)

    monkeypatch.setattr(jobs, "simulate", spy)
    metrics = evaluate.launch_metrics(setup, duration=6.0)
    assert seen == ["summary"]
    monkeypatch.setattr(jobs, "simulate", original)
    run = original(setup, "launch", duration=6.0)
    expected = run_metrics(run, reduction=setup.driveline.reduction,
                           ratio_range=(setup.ratio_range.low_ratio,
                                        setup.ratio_range.high_ratio),
                           governed_speed_rpm=setup.engine.governed_speed / RPM)
    assert _same(metrics["time_to_300_wheel_rpm_s"], expected["time_to_300_wheel_rpm_s"])
    assert _same(metrics["time_domain_held_shift_speed_rpm"],
                 expected["held_shift_speed_rpm"])
    assert _same(metrics["time_domain_lock_up_time_s"], run.summary.get("lock_up_time_s"))


@pytest.mark.parametrize("example, tyre", [("thesis-arctic-cat-2004", False),
                                           ("baja-gx9-ch440", True)])
def test_a_runs_columns_are_the_listed_ones_in_their_order(example, tyre):
    """The reference path's columns are :func:`column_names`, the list the compiled path lays
    its table out by: a column added to one and not the other fails here (on the compiled
    path ``tests/test_compiled.py`` holds it to the reference's). The snowmobile's track is
    rigid; the Baja car's tyre is traction-limited."""
    run = simulate(build_model(cvtlab.example(example)), Experiment.launch("1 s"),
                   SolverOptions(compiled="reference"))
    assert list(run.columns) == list(column_names(tyre))
    assert ("tire_spinning" in run.columns) == tyre
