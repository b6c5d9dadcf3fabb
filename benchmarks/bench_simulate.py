"""Time-domain launch speed: the fast scalar path against the modular reference path.

Both sides are the same call with the same full output: ``simulate(setup, duration=30.0)``
of a 30 s full-throttle launch (model build, integration, the 10 ms output grid of every
column, the summary), on a setup loaded once. The baseline evaluates the right-hand side
with the vectorised CvtModel / Drive methods (``pieces="model"``), the default with the
tabulated scalar pieces (``pieces="fast"``), both on the reference (Python) path
(``compiled="reference"``: the compiled path has its own benchmark, ``bench_compiled.py``,
and runs the fast pieces only). Each side runs once untimed (tables built,
caches warm), then the two alternate A B A B for ``--repeat`` pairs in one process; the
ratio is taken pair by pair and the medians (min-max) are quoted. The two trajectories
are compared on the output grid (same model and tolerances: they agree to the integration
tolerance; the step sequences may differ). Not a test.

    python benchmarks/bench_simulate.py [--example baja-gx9-ch440 ...] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np
from rich.console import Console
from rich.table import Table

EXAMPLES = ("baja-gx9-ch440", "peer-reference-b")


def cvtlab_launcher(example: str):
    """Everything this script asks of cvtlab: load ``example``; return ``launch(pieces)``,
    one 30 s launch with its full output (``pieces`` selects the right-hand side)."""
    import cvtlab

    setup = cvtlab.example(example)

    def launch(pieces: str) -> dict:
        start = time.perf_counter()
        result = cvtlab.simulate(setup, "launch", duration=30.0,
                                 solver_options=cvtlab.SolverOptions(pieces=pieces,
                                                                     compiled="reference"))
        wall = time.perf_counter() - start
        columns = result.columns
        return {"wall_s": wall, "rhs_evaluations": result.meta["rhs_evaluations"],
                "time_s": np.asarray(columns["time_s"]),
                "distance_m": np.asarray(columns["distance_m"]),
                "engine_speed_rpm": np.asarray(columns["engine_speed_rpm"])}

    return launch


def compare(example: str, repeat: int) -> dict:
    launch = cvtlab_launcher(example)
    launch("fast")
    launch("model")
    fast, model = [], []
    for _ in range(repeat):
        fast.append(launch("fast"))
        model.append(launch("model"))
    a, b = fast[-1], model[-1]
    same_grid = a["time_s"].shape == b["time_s"].shape and np.allclose(a["time_s"], b["time_s"])
    return {
        "fast_s": [r["wall_s"] for r in fast], "model_s": [r["wall_s"] for r in model],
        "ratios": [m["wall_s"] / f["wall_s"] for f, m in zip(fast, model, strict=True)],
        "rhs": (a["rhs_evaluations"], b["rhs_evaluations"]),
        "final_distance_diff_m": abs(a["distance_m"][-1] - b["distance_m"][-1]),
        "max_rpm_diff": float(np.max(np.abs(a["engine_speed_rpm"] - b["engine_speed_rpm"])))
        if same_grid else float("nan"),
    }


def spread(values, scale=1e3):
    return (f"{statistics.median(values) * scale:.1f} ({min(values) * scale:.1f}-"
            f"{max(values) * scale:.1f})")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--example", action="append",
                        help=f"bundled example (repeatable; default: {', '.join(EXAMPLES)})")
    parser.add_argument("--repeat", type=int, default=5, help="A B pairs per example")
    args = parser.parse_args()
    table = Table(title=f"30 s launch, full output: fast pieces vs modular pieces (one "
                        f"process, {args.repeat} alternated pairs; median (min-max))")
    for column in ("example", "fast ms", "modular ms", "ratio (median of pairs)",
                   "RHS calls fast / modular", "agreement"):
        table.add_column(column)
    for example in args.example or EXAMPLES:
        r = compare(example, args.repeat)
        table.add_row(example, spread(r["fast_s"]), spread(r["model_s"]),
                      f"{statistics.median(r['ratios']):.1f}x ({min(r['ratios']):.1f}-"
                      f"{max(r['ratios']):.1f})", f"{r['rhs'][0]} / {r['rhs'][1]}",
                      f"final distance {r['final_distance_diff_m']:.1e} m, engine "
                      f"{r['max_rpm_diff']:.1e} rpm max")
    (Console() if sys.stdout.isatty() else Console(width=140)).print(table)


if __name__ == "__main__":
    main()
