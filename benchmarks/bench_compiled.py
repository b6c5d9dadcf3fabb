"""Time-domain launch speed: the compiled path against the reference (Python) path.

Both sides are the same call with the same full output: ``simulate(model, launch 30 s)`` on
a model built once (the integration, the 10 ms grid of every column, the summary), with
``SolverOptions(compiled="compiled")`` against ``SolverOptions(compiled="reference")``. The
first compiled call of the process is timed apart: it pays numba's import and the kernels'
compilation or their load from the on-disk cache (``--cold`` runs it in a fresh interpreter
as well). Then each side runs once untimed and the two alternate A B A B for ``--repeat``
pairs in one process; the ratio is taken pair by pair and the medians (min-max) are quoted,
for the whole call and for its parts (``statistics``: model build, integration, output and,
within the output, the columns on the grid and the summary).
The two results are compared column by column (max |difference| / max |column|; absolute
for a column below 1e-6 throughout), with the RHS counts and the mode sequence. Not a test.

    python benchmarks/bench_compiled.py [--example baja-gx9-ch440 ...] [--repeat 20] [--cold]

Besides, in the same loop, the compiled path with ``SolverOptions(output="summary")`` (a
sweep's launch: the summary and the columns it reads), checked to give the very summary and
columns of the full compiled run; and then each output on the compiled path in a block of
launches one after the other, as a sweep runs them (the alternated pairs run each compiled
launch after a reference one, whose ~30 ms of Python leave the caches cold): the full
output on the default threads of its grid pass and on one (``SolverOptions(threads=1)``),
and the summary's, alternated launch by launch for the wall times, then each in a block of
its own for its CPU time a launch (the grid pass's idle thread spins before it sleeps, so
a threaded launch's CPU time exceeds its wall time).

Each example runs its default method on both sides: RK45 (DOPRI5) for baja-gx9-ch440 and
thesis-arctic-cat-2004, Radau for peer-reference-b (a moving-sheave mass); on both methods
the two paths do the same arithmetic and take the same steps.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np
from rich.console import Console
from rich.table import Table

EXAMPLES = ("baja-gx9-ch440", "thesis-arctic-cat-2004", "peer-reference-b")
PARTS = ("build_time_s", "integration_time_s", "output_time_s", "columns_time_s",
         "summary_time_s")
#: the blocks of launches one after the other: (name, output, threads)
BLOCKS = (("full", "full", None), ("full, one thread", "full", 1),
          ("summary", "summary", None))
COLD = """
import time
start = time.perf_counter()
import cvtlab
from cvtlab.experiments import Experiment
from cvtlab.model import build_model
from cvtlab.solvers.simulate import SolverOptions, simulate
built = build_model(cvtlab.example({example!r}))
ready = time.perf_counter()
simulate(built, Experiment.launch("30 s"), SolverOptions(compiled={path!r}, method={method!r}))
print(ready - start, time.perf_counter() - ready)
"""


def launcher(example: str):
    """``launch(path)``: one 30 s launch with its full output on ``path``."""
    import cvtlab
    from cvtlab.experiments import Experiment
    from cvtlab.model import build_model
    from cvtlab.solvers.simulate import SolverOptions, simulate

    built = build_model(cvtlab.example(example))
    experiment = Experiment.launch("30 s")
    method = None

    def launch(path: str, output: str = "full", threads=None):
        start = time.perf_counter()
        result = simulate(built, experiment, SolverOptions(compiled=path, method=method,
                                                           output=output, threads=threads))
        return time.perf_counter() - start, result

    return launch, method


def agreement(a, b) -> tuple[float, str]:
    """The worst column: max |a - b| / max |a| over every output column (absolute for a
    column that stays below 1e-6, rounding noise about 0)."""
    worst, which = 0.0, ""
    for name, column in a.columns.items():
        x, y = np.asarray(column, float), np.asarray(b.columns[name], float)
        finite = np.isfinite(x)
        scale = float(np.max(np.abs(x[finite]), initial=0.0))
        scale = scale if scale >= 1e-6 else 1.0
        value = float(np.max(np.abs(x[finite] - y[finite]), initial=0.0)) / scale
        if value >= worst:
            worst, which = value, name
    return worst, which


def cold(example: str, path: str, method) -> tuple[float, float]:
    """A fresh interpreter: (import + model build, the first simulate), s."""
    out = subprocess.run([sys.executable, "-c", COLD.format(example=example, path=path,
                                                            method=method)],
                         check=True, capture_output=True, text=True, env=os.environ)
    ready, first = (float(v) for v in out.stdout.split()[-2:])
    return ready, first


def compare(example: str, repeat: int, with_cold: bool) -> dict:
    launch, method = launcher(example)
    first, _ = launch("compiled")  # this process's first compiled call: import + cache/JIT
    launch("reference")
    launch("compiled")
    launch("compiled", "summary")
    pairs, summaries = [], []
    for _ in range(repeat):
        pairs.append((launch("compiled"), launch("reference")))
        summaries.append(launch("compiled", "summary"))
    # a sweep's condition: compiled launches one after the other, nothing in between. The
    # wall times with the blocks' launches alternated (A B C A B C: the machine's state
    # changes over seconds), then each block's CPU time a launch, in a block of its own
    # (the grid pass's idle thread spins on after a threaded launch)
    walls = {key: [] for key, _, _ in BLOCKS}
    columns = {key: [] for key, _, _ in BLOCKS}
    for _ in range(repeat):
        for key, output, threads in BLOCKS:
            wall, result = launch("compiled", output, threads)
            walls[key].append(wall)
            columns[key].append(result.statistics["columns_time_s"])
    blocks = {}
    for key, output, threads in BLOCKS:
        cpu = time.process_time()
        for _ in range(repeat):
            launch("compiled", output, threads)
        blocks[key] = (walls[key], (time.process_time() - cpu) / repeat,
                       launch("compiled", output, threads)[1].statistics["grid_threads"],
                       columns[key])
    (_, c), (_, r) = pairs[-1]
    s = summaries[-1][1]
    same = ([(t["event"], t["mode"]) for t in c.meta["transitions"]]
            == [(t["event"], t["mode"]) for t in r.meta["transitions"]])
    out = {"first_s": first, "compiled_s": [p[0][0] for p in pairs],
           "reference_s": [p[1][0] for p in pairs],
           "ratios": [p[1][0] / p[0][0] for p in pairs],
           "rhs": (c.statistics["rhs_evaluations"], r.statistics["rhs_evaluations"]),
           "same_modes": same, "agreement": agreement(r, c),
           "summary_s": [t for t, _ in summaries], "blocks": blocks,
           "summary_same": all(value == c.summary[key] or value != value
                               for key, value in s.summary.items() if key != "wall_time_s")
           and all(np.array_equal(column, c.columns[name], equal_nan=True)
                   for name, column in s.columns.items())}
    for part in PARTS:
        out[part] = ([p[0][1].statistics[part] for p in pairs],
                     [p[1][1].statistics[part] for p in pairs])
    if with_cold:
        out["cold"] = {path: cold(example, path, method) for path in ("reference", "compiled")}
    return out


def spread(values, scale=1e3, digits=2):
    return (f"{statistics.median(values) * scale:.{digits}f} ({min(values) * scale:.{digits}f}"
            f"-{max(values) * scale:.{digits}f})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--example", action="append",
                        help=f"bundled example (repeatable; default: {', '.join(EXAMPLES)})")
    parser.add_argument("--repeat", type=int, default=20, help="A B pairs per example")
    parser.add_argument("--cold", action="store_true",
                        help="also the first call in a fresh interpreter, each path")
    args = parser.parse_args()
    console = Console() if sys.stdout.isatty() else Console(width=240)
    console.print(f"load average: {os.getloadavg()[0]:.2f} (1 min) on {os.cpu_count()} cores")
    table = Table(title=f"30 s launch, full output: compiled vs reference (one process, "
                        f"{args.repeat} alternated pairs; ms, median (min-max))")
    for column in ("example", "compiled", "compiled, output='summary'", "reference",
                   "ratio ref/compiled",
                   "integration c / r", "output c / r", "of which columns c / r",
                   "and summary c / r", "build c / r",
                   "first compiled call",
                   "RHS c / r", "agreement"):
        table.add_column(column)
    colds, results = {}, {}
    for example in args.example or EXAMPLES:
        r = results[example] = compare(example, args.repeat, args.cold)
        parts = [f"{spread(r[p][0])} / {spread(r[p][1])}" for p in PARTS]
        worst, which = r["agreement"]
        table.add_row(example, spread(r["compiled_s"]),
                      f"{spread(r['summary_s'])}; "
                      f"{'same' if r['summary_same'] else 'DIFFERENT'} summary and columns",
                      spread(r["reference_s"]),
                      f"{statistics.median(r['ratios']):.1f}x ({min(r['ratios']):.1f}-"
                      f"{max(r['ratios']):.1f})", parts[1], parts[2], parts[3], parts[4],
                      parts[0],
                      f"{r['first_s']:.2f} s", f"{r['rhs'][0]} / {r['rhs'][1]}",
                      f"{worst:.1e} ({which}); modes {'same' if r['same_modes'] else 'DIFFER'}")
        if args.cold:
            colds[example] = r["cold"]
    console.print(table)
    block = Table(title=f"the compiled path's launches one after the other, as in a sweep "
                        f"({args.repeat} of each, alternated; wall ms, median (min-max); of "
                        f"which the columns (the grid pass); CPU ms a launch, in a block of "
                        f"{args.repeat}; the grid pass's threads)")
    block.add_column("example")
    for key, _, _ in BLOCKS:
        block.add_column(key)
    for example, r in results.items():
        block.add_row(example, *(f"{spread(walls)}; columns {statistics.median(cols) * 1e3:.2f}"
                                 f"; CPU {cpu * 1e3:.2f}; {threads} thread"
                                 f"{'s' if threads > 1 else ''}"
                                 for walls, cpu, threads, cols in r["blocks"].values()))
    console.print(block)
    for example, found in colds.items():
        console.print(f"{example}, fresh interpreter (import + build / first simulate, s): " +
                      ", ".join(f"{path} {a:.2f} / {b:.2f}" for path, (a, b) in found.items()))
    console.print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
