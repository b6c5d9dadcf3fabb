"""cvtlab's cold start in parts, in a fresh interpreter (run by ``bench_peer.py``).

Only the standard library is imported before the timed imports, so numpy, scipy, pint and
rich are counted where cvtlab first needs them. Prints one JSON object.

    python benchmarks/cvtlab_cold_probe.py parts   # import cvtlab.cli.main, then the
        # simulate module; example load; first 30 s launch on the reference path, as the
        # CLI runs it (build, solve, output); JSON
    python benchmarks/cvtlab_cold_probe.py cli     # the CLI's main(["simulate", ...,
        # "--json"]) as a whole, stdout discarded: the process minus interpreter start/exit
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import time

EXAMPLE = "peer-reference-b"


def probe(kind: str) -> dict:
    """Everything this probe asks of cvtlab."""
    start = time.perf_counter()
    if kind == "cli":
        from cvtlab.cli.main import main

        with contextlib.redirect_stdout(io.StringIO()):
            code = main(["simulate", EXAMPLE, "--json"])
        return {"cli_main_s": time.perf_counter() - start, "exit_code": code}
    import cvtlab.cli.main  # noqa: F401

    cli = time.perf_counter()
    import cvtlab
    from cvtlab.solvers import simulate  # noqa: F401  (the solver's modules)

    imported = time.perf_counter()
    setup = cvtlab.example(EXAMPLE)
    loaded = time.perf_counter()
    # the reference path, as the CLI runs it (the compiled path's numba import is not part
    # of the CLI's cold start)
    result = cvtlab.simulate(setup, "launch", duration=30.0,
                             solver_options=cvtlab.SolverOptions(compiled="reference"))
    ran = time.perf_counter()
    json.dumps({k: v for k, v in result.summary.items() if isinstance(v, float | int | None)})
    meta = result.meta
    solve, output = meta["integration_time_s"], meta["output_time_s"]
    return {"import_cli_main_s": cli - start, "import_simulate_s": imported - cli,
            "example_load_s": loaded - imported, "model_build_s": ran - loaded - solve - output,
            "solve_s": solve, "output_s": output, "summary_json_s": time.perf_counter() - ran}


if __name__ == "__main__":
    print(json.dumps(probe(sys.argv[1] if len(sys.argv) > 1 else "parts")))
