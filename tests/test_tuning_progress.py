"""The ``progress`` callable of tune, sweep and sensitivity: called with ``done`` increasing
to a fixed ``total``; what it raises stops the work and propagates. And the time-domain
tiers run the compiled path where numba is installed, equal to the reference path."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cvtlab


class StopError(Exception):
    pass


def recorder(stop_at=None):
    calls = []

    def progress(done, total, description):
        calls.append((done, total, description))
        if stop_at is not None and done >= stop_at:
            raise StopError(done)

    return calls, progress


def check_counts(calls):
    done = [c[0] for c in calls]
    assert done[0] == 0 and done[-1] == calls[0][1]
    assert all(b > a for a, b in zip(done, done[1:], strict=False))
    assert len({c[1] for c in calls}) == 1  # total fixed
    assert all(isinstance(c[2], str) and c[2] for c in calls)


def test_sensitivity_progress_counts_full_runs_and_a_raise_stops_it(monkeypatch):
    from cvtlab.tuning import sensitivity as module

    calls, progress = recorder()
    table = cvtlab.sensitivity("thesis-arctic-cat-2004", time_domain=False, bands=False,
                               progress=progress)
    check_counts(calls)
    assert calls[0][1] == 1 + 2 * len(table["knob"])
    runs = []
    original = module.full_metrics
    monkeypatch.setattr(module, "full_metrics", lambda *a, **k: (runs.append(1),
                                                                 original(*a, **k))[1])
    calls, progress = recorder(stop_at=3)
    with pytest.raises(StopError):
        cvtlab.sensitivity("thesis-arctic-cat-2004", time_domain=False, bands=False,
                           progress=progress)
    assert len(runs) == 3 and calls[-1][0] == 3  # nothing ran after the raise


def test_tune_progress_solve_snap_and_each_verified_tune(monkeypatch):
    from cvtlab.tuning import tune as module

    targets = ["held_shift=3050 rpm +- 20 rpm"]
    calls, progress = recorder()
    cvtlab.tune("baja-gx9-ch440", targets, verify=2, progress=progress)
    check_counts(calls)
    assert calls[0][1] == 2 + 2
    verified = []
    monkeypatch.setattr(module, "_verify", lambda *a: verified.append(1))
    calls, progress = recorder(stop_at=1)
    with pytest.raises(StopError):
        cvtlab.tune("baja-gx9-ch440", targets, verify=2, progress=progress)
    assert verified == [] and calls[-1][0] == 1  # stopped after the continuous solve


def test_sweep_progress_counts_rows_and_a_raise_keeps_the_finished_chunks(tmp_path):
    from cvtlab.tuning.sweep import sidecar_path

    axes = ["secondary.helix_angle=30..42 deg step 6",
            "primary.flyweight_mass=125..145 g step 10"]
    calls, progress = recorder()
    cvtlab.sweep("baja-gx9-ch440", axes, chunk_rows=2, progress=progress)
    check_counts(calls)
    assert [c[0] for c in calls] == [0, 2, 4, 6, 8, 9] and calls[0][1] == 9
    output = tmp_path / "sweep.csv"
    calls, progress = recorder(stop_at=4)
    with pytest.raises(StopError):
        cvtlab.sweep("baja-gx9-ch440", axes, chunk_rows=2, output=output, progress=progress)
    assert not output.exists()
    assert len(sidecar_path(output).read_text().splitlines()) == 4
    resumed = cvtlab.sweep("baja-gx9-ch440", axes, chunk_rows=2, output=output)
    assert resumed.summary["resumed_rows"] == 4


def test_progress_must_be_a_flag_or_a_callable():
    with pytest.raises(cvtlab.SetupError, match="callable"):
        cvtlab.sensitivity("thesis-arctic-cat-2004", time_domain=False, progress="yes")


def test_time_domain_sweep_runs_the_compiled_path_equal_to_the_reference(monkeypatch):
    pytest.importorskip("numba")
    import cvtlab.jobs as jobs
    from cvtlab import SolverOptions

    setup = cvtlab.example("baja-gx9-ch440")
    axes = ["secondary.helix_angle=34..38 deg step 4"]
    original, paths = jobs.simulate, []

    def recording(*args, **kwargs):
        run = original(*args, **kwargs)
        paths.append(run.statistics["path"])
        return run

    monkeypatch.setattr(jobs, "simulate", recording)
    compiled = cvtlab.sweep(setup, axes, time_domain=True)
    assert paths == ["compiled", "compiled"]
    def on_reference(*args, solver_options=None, **kwargs):
        # the tier's own options (its summary output) with the reference path
        options = dataclasses.replace(solver_options or SolverOptions(), compiled="reference")
        return original(*args, solver_options=options, **kwargs)

    monkeypatch.setattr(jobs, "simulate", on_reference)
    reference = cvtlab.sweep(setup, axes, time_domain=True)
    for name in ("time_to_300_wheel_rpm_s", "time_domain_held_shift_speed_rpm",
                 "time_domain_max_engine_speed_rpm"):
        np.testing.assert_allclose(compiled[name], reference[name], rtol=1e-6, atol=0)
