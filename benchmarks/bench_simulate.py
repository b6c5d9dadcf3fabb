"""Time-domain launch speed: the fast scalar path against the modular reference path.

Both integrate the same hybrid model (cvtlab.solvers.simulate) of a 30 s full-throttle
launch; the baseline evaluates the right-hand side with the vectorised CvtModel / Drive
methods (``pieces="model"``), the default with the tabulated scalar pieces
(``pieces="fast"``). Best of ``--repeat`` runs each, in one process; not a test.

    python benchmarks/bench_simulate.py [--example baja-gx9-ch440] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time


def best_of(repeat, function):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--example", default="baja-gx9-ch440")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    import cvtlab
    from cvtlab.solvers.scenarios import run_scenario

    setup = cvtlab.example(args.example)
    fast, run = best_of(args.repeat, lambda: run_scenario(setup, "launch", duration=30.0))
    model, ref = best_of(max(args.repeat // 2, 1),
                         lambda: run_scenario(setup, "launch", duration=30.0, pieces="model"))
    drift = abs(run.summary["final_distance_m"] - ref.summary["final_distance_m"])
    print(f"{args.example}: 30 s launch, fast pieces {fast * 1e3:.1f} ms, modular pieces "
          f"{model * 1e3:.1f} ms -> {model / fast:.1f}x (final distance differs by "
          f"{drift:.2e} m; {run.meta['rhs_evaluations']} RHS calls)")


if __name__ == "__main__":
    main()
