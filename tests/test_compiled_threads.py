"""The compiled path's output grid pass on threads: the same values on any number of them.

The grid's points are cut into chunks that depend on the grid alone
(:func:`cvtlab.solvers.simulate_compiled.grid_chunks`); a chunk starts the belt tensions'
warm start afresh. So a run on one thread and on two must give the very same bits, and both
must agree with the reference path (``tests/test_compiled.py`` holds the default, threaded,
run to it on every example). Skipped without numba (the optional ``fast`` extra), except
the option's own checks.
"""

from __future__ import annotations

import importlib.util
import multiprocessing

import numpy as np
import pytest

import cvtlab
from cvtlab.errors import SetupError
from cvtlab.experiments import Experiment
from cvtlab.model import build_model
from cvtlab.solvers import simulate_compiled
from cvtlab.solvers.simulate import SolverOptions, simulate

needs_numba = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                 reason="numba is not installed (the optional 'fast' extra)")
EXAMPLES = ("baja-gx9-ch440", "thesis-arctic-cat-2004", "peer-reference-b")


def _run(example, duration="30 s", **options):
    built = build_model(cvtlab.example(example))
    return simulate(built, Experiment.launch(duration),
                    SolverOptions(compiled="compiled", **options))


@pytest.mark.parametrize("threads", [0, -1, 1.5, True, "2"])
def test_the_threads_option_is_checked(threads):
    with pytest.raises(SetupError, match="threads"):
        SolverOptions(threads=threads)


def test_the_chunks_cover_the_grid_in_order_and_depend_on_its_size_alone():
    # 3001 points (a 30 s run on the 10 ms grid): GRID_CHUNKS chunks of 750 or 751 points
    chunks = simulate_compiled.grid_chunks(3001)
    assert chunks[0] == 0 and chunks[-1] == 3001
    assert chunks.size - 1 == simulate_compiled.GRID_CHUNKS
    assert set(np.diff(chunks).tolist()) <= {750, 751}
    # a short grid: chunks of at least GRID_CHUNK_POINTS points, one for fewer than two
    assert simulate_compiled.grid_chunks(301).tolist() == [0, 301]
    points = 3 * simulate_compiled.GRID_CHUNK_POINTS
    assert simulate_compiled.grid_chunks(points).size - 1 == 3


@needs_numba
@pytest.mark.parametrize("example", EXAMPLES)
def test_one_thread_and_two_give_the_same_bits(example):
    one, two = _run(example, threads=1), _run(example, threads=2)
    assert one.statistics["grid_threads"] == 1
    # two where the machine has two cores and a thread-safe threading layer, else one
    assert two.statistics["grid_threads"] == simulate_compiled.grid_threads(
        2, True, len(two["time_s"]))
    assert list(one.columns) == list(two.columns)
    for name in one.columns:
        np.testing.assert_array_equal(one[name], two[name], err_msg=name)
    timing = {"wall_time_s"}
    assert ({k: v for k, v in one.summary.items() if k not in timing}
            == {k: v for k, v in two.summary.items() if k not in timing})


@needs_numba
def test_a_summary_run_and_a_short_run_take_one_thread_by_default():
    assert _run("baja-gx9-ch440", output="summary").statistics["grid_threads"] == 1
    # 3 s: 301 grid points, one chunk
    assert _run("baja-gx9-ch440", duration="3 s").statistics["grid_threads"] == 1


def _child(example, pipe):
    """A forked child's run: numba stops a child that uses GNU OpenMP's threads after its
    parent did, so the grid pass must run on the child's own thread."""
    run = _run(example, threads=2)
    pipe.send((run.statistics["grid_threads"], run["belt_tight_tension_n"].tolist()))


@needs_numba
def test_a_forked_child_runs_the_grid_pass_on_its_own_thread():
    parent = _run("baja-gx9-ch440", threads=2)  # the parent's threads are up
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)
    child = context.Process(target=_child, args=("baja-gx9-ch440", send))
    child.start()
    assert receive.poll(120), "the forked child sent nothing"
    threads, tight = receive.recv()
    child.join(30)
    assert child.exitcode == 0
    assert threads == 1
    np.testing.assert_array_equal(tight, parent["belt_tight_tension_n"])


@needs_numba
def test_the_workqueue_layer_keeps_the_grid_pass_on_one_thread(monkeypatch):
    # numba's fallback layer is not thread-safe (the app runs simulations on two threads)
    import numba

    monkeypatch.setattr(numba.config, "THREADING_LAYER", "workqueue")
    monkeypatch.delitem(simulate_compiled._KERNELS, "threads", raising=False)
    assert not simulate_compiled.threads_available()
    run = _run("thesis-arctic-cat-2004", threads=2)
    assert run.statistics["grid_threads"] == 1
    monkeypatch.delitem(simulate_compiled._KERNELS, "threads")  # looked up afresh after


@needs_numba
def test_numbas_own_thread_count_caps_the_grid_pass():
    import numba

    if not simulate_compiled.threads_available():
        pytest.skip("no thread-safe threading layer: the grid pass runs on one thread")
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        run = _run("baja-gx9-ch440", threads=2)
    finally:
        numba.set_num_threads(before)
    assert run.statistics["grid_threads"] == 1


@needs_numba
def test_a_workqueue_layer_found_at_the_first_threaded_call_stops_the_threads(monkeypatch):
    import numba

    if not simulate_compiled.threads_available():
        pytest.skip("no thread-safe threading layer: the grid pass runs on one thread")
    # as if numba had fallen back to workqueue when it launched its threads
    monkeypatch.setattr(numba, "threading_layer", lambda: "workqueue")
    monkeypatch.delitem(simulate_compiled._KERNELS, "layer", raising=False)
    monkeypatch.setitem(simulate_compiled._KERNELS, "threads", True)
    first = _run("baja-gx9-ch440", threads=2)
    assert first.statistics["grid_threads"] == 2  # the call that found it out
    assert not simulate_compiled.threads_available()
    assert _run("baja-gx9-ch440", threads=2).statistics["grid_threads"] == 1


@needs_numba
def test_runs_on_two_python_threads_at_once_give_the_same_bits():
    # the app runs a simulation on a request thread while a job runs one on its own
    import threading

    expected = _run("peer-reference-b", threads=2)["belt_tight_tension_n"]
    found, failures = [], []

    def work():
        try:
            for _ in range(3):
                found.append(_run("peer-reference-b", threads=2)["belt_tight_tension_n"])
        except Exception as exc:  # reported below, with the thread's error
            failures.append(exc)

    workers = [threading.Thread(target=work) for _ in range(2)]
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join(120)
    assert not failures
    assert len(found) == 6
    for tension in found:
        np.testing.assert_array_equal(tension, expected)


@pytest.mark.parametrize("path", ["reference", "compiled"])
def test_the_output_time_splits_into_the_columns_and_the_summary(path):
    if path == "compiled" and importlib.util.find_spec("numba") is None:
        pytest.skip("numba is not installed (the optional 'fast' extra)")
    built = build_model(cvtlab.example("baja-gx9-ch440"))
    stats = simulate(built, Experiment.launch("3 s"),
                     SolverOptions(compiled=path)).statistics
    assert stats["columns_time_s"] > 0.0 and stats["summary_time_s"] > 0.0
    assert stats["columns_time_s"] + stats["summary_time_s"] <= stats["output_time_s"]
