"""cvtlab vs cinder-cvt 1.2.0 on the same Baja launch: like against like, in one run.

cinder-cvt (CC BY-NC 4.0; a separate benchmark environment only, never a cvtlab
dependency, none of its code copied) runs its own composed case
``peers/cinder-cvt/reference_b.json`` from the project's shared reference folder; cvtlab
runs the bundled ``peer-reference-b`` example, the same case translated field by field (the
example's header says how). One run of this script measures:

1. solve against solve (warm, in this process): cvtlab's 30 s launch with its full output
   (``simulate(setup, duration=30.0)``: model build from the loaded setup, integration,
   the 10 ms output grid of every column and the summary), imports and example load done
   before and one launch run before; against cinder's ``case.system.run(...)`` +
   ``project_simulation_result`` (its integration and its full 10 ms report table), after
   a first run in the same process so its one-time flyweight-map compilation (in the
   first decode) is excluded; the case is validated and decoded again before each run,
   timed apart. The runs are interleaved (a block of cvtlab runs, then one cinder run) and
   the ratio is taken block by block.
2. whole process against whole process (cold): ``cvtlab simulate peer-reference-b --json``
   against ``python benchmarks/peer_cinder_process.py`` (import, validate, decode with the
   compilation, run, report table, a JSON summary), alternated A B A B; wall and CPU
   (``getrusage(RUSAGE_CHILDREN)``) per process, the ratio pair by pair.
3. cvtlab's cold start in parts, in fresh interpreters run beside each process pair
   (interpreter start, import of ``cvtlab.cli.main``, of the simulate module, example
   load, model build, solve, output; the CLI's ``main()`` as a whole), and
   ``python -X importtime`` of the real CLI process summed by top-level package.

Then the trajectory agreement (engine rpm, speed, ratio, distance at 0.5 ... 30 s), the
primary slip window and the shift-out time. ``--skip-peer`` runs no cinder: the agreement
uses its published 0.25 s summary (``reference_b_summary.csv``) and there are no ratios.

Set up once (a separate environment; cinder's 30 s launch takes ~30-40 s, so the default
repeats are small: 3 warm cinder runs and 3 process pairs, ~5 minutes)::

    python3 -m venv .bench && . .bench/bin/activate
    pip install -e . cinder-cvt==1.2.0
    python benchmarks/bench_peer.py [--json bench_peer.json] [--skip-peer]
"""

from __future__ import annotations

import argparse
import csv
import datetime
import gc
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from peer_cinder_process import DEFAULT_CASE, load_case, run_case, trajectory
from rich.console import Console
from rich.table import Table

HERE = Path(__file__).resolve().parent
EXAMPLE = "peer-reference-b"
TIMES = (0.5, 1, 2, 3, 5, 8, 10, 30)
QUANTITIES = (("engine_speed_rpm", "engine rpm", ".0f"), ("vehicle_speed_mps", "speed m/s", ".2f"),
              ("cvt_ratio", "ratio", ".3f"), ("distance_m", "distance m", ".1f"))
SLIP_THRESHOLD = 0.05  # m/s of belt slip at the primary, with the vehicle moving
SHIFT_DROP = 1e-5  # shift-out: the ratio first falls this fraction below its launch value
TARGETS = {"warm_solve_ms": 20.0, "warm_ratio": 1000.0, "process_s": 0.6, "process_ratio": 60.0}


# --- cvtlab: all this script asks of cvtlab is in these two functions ------------------
# (and in cvtlab_cold_probe.py)

def cvtlab_launcher(example: str = EXAMPLE, compiled: str = "auto"):
    """Import cvtlab and load ``example``; return ``launch()``: one 30 s full-throttle launch
    with its full output, as a dict of the trajectory columns, summary and timing parts.
    ``compiled``: the Python API's default ``"auto"`` (the compiled path where numba is
    installed) or ``"reference"`` (the Python path, as the command line runs it)."""
    import cvtlab

    setup = cvtlab.example(example)
    options = cvtlab.SolverOptions(compiled=compiled)

    def launch() -> dict:
        start = time.perf_counter()
        result = cvtlab.simulate(setup, "launch", duration=30.0, solver_options=options)
        wall = time.perf_counter() - start
        columns, summary, meta = result.columns, result.summary, result.meta
        keep = ("time_s", "engine_speed_rpm", "vehicle_speed_mps", "cvt_ratio", "distance_m",
                "slip_speed_mps", "belt_locked")
        return {
            "wall_s": wall,
            "solve_s": meta["integration_time_s"],
            "output_s": meta["output_time_s"],
            "build_s": wall - meta["integration_time_s"] - meta["output_time_s"],
            "rhs_evaluations": meta["rhs_evaluations"],
            "path": result.statistics["path"],
            "columns": {k: np.asarray(columns[k], dtype=float) for k in keep},
            "summary": {k: summary.get(k) for k in ("shift_out_time_s", "lock_up_time_s",
                                                     "vehicle_start_time_s",
                                                     "held_shift_speed_rpm")},
        }

    return launch


def cvtlab_commands() -> dict:
    """The whole-process command, its ``-X importtime`` variant and the cold-start probes
    (``cvtlab_cold_probe.py parts|cli``, each in a fresh interpreter)."""
    script = Path(sys.executable).with_name("cvtlab")
    cli = [str(script)] if script.exists() else [shutil.which("cvtlab") or "cvtlab"]
    probe = [sys.executable, str(HERE / "cvtlab_cold_probe.py")]
    return {"cli": [*cli, "simulate", EXAMPLE, "--json"],
            "importtime": [sys.executable, "-X", "importtime", cli[0], "simulate", EXAMPLE,
                           "--json"],
            "probe_parts": [*probe, "parts"], "probe_cli": [*probe, "cli"]}


# --- measurement helpers ------------------------------------------------------------------

def stats(values) -> dict:
    values = [float(v) for v in values]
    return {"n": len(values), "min": min(values), "median": statistics.median(values),
            "max": max(values), "values": values}


def run_process(command) -> dict:
    """Wall (perf_counter) and CPU (user + system, ``RUSAGE_CHILDREN``) of one process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(command, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode:
        raise SystemExit(f"{' '.join(command)} failed ({proc.returncode}):\n{proc.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "stdout": proc.stdout, "stderr": proc.stderr}


def importtime_summary(stderr: str, top: int = 8) -> dict:
    """``-X importtime`` lines -> self time summed by top-level package, the cumulative time
    of ``cvtlab.cli.main`` and what the command imported after it."""
    by_root: dict[str, float] = {}
    total = after_cli = 0.0
    cli_cumulative = None
    for line in stderr.splitlines():
        if not line.startswith("import time:") or "imported package" in line:
            continue
        self_us, cumulative_us, name = line[len("import time:"):].split("|", 2)
        seconds = int(self_us) / 1e6
        total += seconds
        if cli_cumulative is not None:
            after_cli += seconds
        module = name.strip()
        root = module.split(".")[0]
        by_root[root] = by_root.get(root, 0.0) + seconds
        if module == "cvtlab.cli.main" and cli_cumulative is None:
            cli_cumulative = int(cumulative_us) / 1e6
    ranked = sorted(by_root.items(), key=lambda kv: -kv[1])
    return {"total_s": total, "cli_main_cumulative_s": cli_cumulative,
            "after_cli_main_s": after_cli,
            "top_packages_self_s": dict(ranked[:top]),
            "other_packages_self_s": sum(v for _, v in ranked[top:])}


def slip_window(run) -> tuple:
    """First and last output time with the belt slipping at the primary (> 0.05 m/s) while
    the vehicle moves (the same rule on both tools' 10 ms grids)."""
    slip = np.nan_to_num(run["slip_speed_mps"])
    moving = (slip > SLIP_THRESHOLD) & (run["vehicle_speed_mps"] > 0)
    times = run["time_s"][moving]
    return (float(times[0]), float(times[-1])) if times.size else (None, None)


def shift_out_time(run) -> dict | None:
    """First time the ratio falls SHIFT_DROP below its launch value (linear between output
    points; the same rule on both tools), with the output interval it falls in."""
    t, ratio = run["time_s"], run["cvt_ratio"]
    level = ratio[0] * (1 - SHIFT_DROP)
    below = np.flatnonzero(ratio < level)
    if not below.size or below[0] == 0:
        return None
    i = below[0]
    when = t[i - 1] + (level - ratio[i - 1]) * (t[i] - t[i - 1]) / (ratio[i] - ratio[i - 1])
    return {"time_s": float(when), "between_s": (float(t[i - 1]), float(t[i]))}


def peer_from_summary(case: Path) -> dict:
    rows = list(csv.DictReader((case.parent / "reference_b_summary.csv").open()))
    column = {"time_s": "t_s", "engine_speed_rpm": "engine_rpm", "cvt_ratio": "ratio_sec_over_prim",
              "distance_m": "distance_m"}
    out = {k: np.array([float(r[c]) for r in rows]) for k, c in column.items()}
    out["vehicle_speed_mps"] = np.array([float(r["vehicle_kmh"]) / 3.6 for r in rows])
    return out


def agreement(ours: dict, peer: dict) -> list[dict]:
    rows = []
    for t in TIMES:
        row = {"time_s": t}
        for key, _, _ in QUANTITIES:
            a = float(np.interp(t, ours["time_s"], ours[key]))
            b = float(np.interp(t, peer["time_s"], peer[key]))
            row[key] = {"cvtlab": a, "cinder": b, "relative_difference": (a - b) / b if b else None}
        rows.append(row)
    return rows


# --- the comparisons ---------------------------------------------------------------------

def measure(args, console) -> dict:
    commands = cvtlab_commands()
    report = {"date": datetime.date.today().isoformat(),
              "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                          "python": platform.python_version(),
                          "note": "shared 2-core machine; medians and same-run ratios"},
              "case": {"cvtlab": EXAMPLE, "cinder": "peers/cinder-cvt/reference_b.json"},
              "repeats": {"cvtlab_warm": args.repeat, "cinder_warm": 0 if args.skip_peer
                          else args.peer_repeat, "process_pairs": args.pairs},
              "targets": TARGETS}

    console.print("[bold]solve against solve[/] (warm, this process)")
    launch = cvtlab_launcher()
    first = launch()
    launch()
    # where the default ran the compiled path, the reference (Python) path too, in the
    # same blocks: the command line runs it
    reference = None if first["path"] == "reference" else cvtlab_launcher(compiled="reference")
    reference_runs, reference_ratios = [], []
    if reference is not None:
        reference()
        reference()
    blocks = np.array_split(np.arange(args.repeat), 1 if args.skip_peer else args.peer_repeat)
    ours_runs, peer_runs, pair_ratios, peer = [], [], [], None
    if not args.skip_peer:
        start = time.perf_counter()
        import cinder.contracts  # noqa: F401

        peer_import = time.perf_counter() - start
        start = time.perf_counter()
        case = load_case(args.peer_case)
        peer_decode_first = time.perf_counter() - start
        start = time.perf_counter()
        projected = run_case(case)
        peer_first = time.perf_counter() - start
        peer = trajectory(projected)
        del projected, case  # the report table is not kept alive
    for block in blocks:
        gc.collect()  # each side starts with the other's garbage gone
        block_runs = [launch() for _ in block]
        ours_runs += block_runs
        block_reference = [reference() for _ in block] if reference is not None else []
        reference_runs += block_reference
        if args.skip_peer:
            continue
        gc.collect()
        start = time.perf_counter()
        case = load_case(args.peer_case)
        decode = time.perf_counter() - start
        start = time.perf_counter()
        projected = run_case(case)
        wall = time.perf_counter() - start
        peer = trajectory(projected)
        del projected, case
        peer_runs.append({"decode_s": decode, "run_and_project_s": wall})
        pair_ratios.append(wall / statistics.median(r["wall_s"] for r in block_runs))
        if block_reference:
            reference_ratios.append(wall / statistics.median(r["wall_s"]
                                                             for r in block_reference))
        console.print(f"  cinder warm run {len(peer_runs)}: {wall:.1f} s")
    solve = {"cvtlab": {"first_launch_in_process_s": first["wall_s"],
                        "wall_s": stats(r["wall_s"] for r in ours_runs),
                        "model_build_s": stats(r["build_s"] for r in ours_runs),
                        "solve_s": stats(r["solve_s"] for r in ours_runs),
                        "output_s": stats(r["output_s"] for r in ours_runs),
                        "rhs_evaluations": ours_runs[-1]["rhs_evaluations"],
                        "path": first["path"]},
             "included": {
                 "cvtlab": "simulate(setup, duration=30.0) on the loaded example: model build, "
                           "integration, the 10 ms output grid of every column, the summary "
                           "(imports, example load and one launch done before)",
                 "cinder": "case.system.run(...) + project_simulation_result (integration and "
                           "its 10 ms report table), after a first run in the same process "
                           "(its flyweight-map compile excluded); validate + decode timed "
                           "apart"}}
    if reference_runs:
        solve["cvtlab_reference"] = {
            "wall_s": stats(r["wall_s"] for r in reference_runs),
            "solve_s": stats(r["solve_s"] for r in reference_runs),
            "output_s": stats(r["output_s"] for r in reference_runs),
            "rhs_evaluations": reference_runs[-1]["rhs_evaluations"], "path": "reference"}
        if reference_ratios:
            solve["reference_ratio_by_block"] = reference_ratios
            solve["reference_ratio_median"] = statistics.median(reference_ratios)
    if peer_runs:
        solve["cinder"] = {"import_s": peer_import,
                           "first_validate_decode_s": peer_decode_first,
                           "first_run_and_project_s": peer_first,
                           "validate_decode_s": stats(r["decode_s"] for r in peer_runs),
                           "run_and_project_s": stats(r["run_and_project_s"] for r in peer_runs)}
        solve["ratio_by_block"] = pair_ratios
        solve["ratio_median"] = statistics.median(pair_ratios)
    report["solve_vs_solve"] = solve

    console.print("[bold]whole process against whole process[/] (cold, A B A B; cvtlab's "
                  "cold-start parts measured beside each A)")
    peer_command = [sys.executable, str(HERE / "peer_cinder_process.py"), "--case",
                    str(args.peer_case)]
    pairs, startup, probes, mains = [], [], [], []
    for k in range(args.pairs):
        a = run_process(commands["cli"])
        startup.append(run_process([sys.executable, "-c", "pass"])["wall_s"])
        probes.append(json.loads(run_process(commands["probe_parts"])["stdout"]))
        mains.append(json.loads(run_process(commands["probe_cli"])["stdout"])["cli_main_s"])
        document = json.loads(a["stdout"])
        pair = {"cvtlab_wall_s": a["wall_s"], "cvtlab_cpu_s": a["cpu_s"],
                "cvtlab_final_time_s": document["summary"].get("final_time_s")}
        if pair["cvtlab_final_time_s"] not in (None, 30.0):
            console.print(f"[red]the CLI ran {pair['cvtlab_final_time_s']} s, not 30 s[/]")
        if not args.skip_peer:
            b = run_process(peer_command)
            inner = json.loads(b["stdout"])["timings_s"]
            pair.update(cinder_wall_s=b["wall_s"], cinder_cpu_s=b["cpu_s"],
                        cinder_parts_s=inner, wall_ratio=b["wall_s"] / a["wall_s"],
                        cpu_ratio=b["cpu_s"] / a["cpu_s"])
            console.print(f"  pair {k + 1}: cvtlab {a['wall_s']:.2f} s, cinder "
                          f"{b['wall_s']:.1f} s")
        pairs.append(pair)
    process = {"commands": {"cvtlab": "cvtlab simulate peer-reference-b --json",
                            "cinder": "python benchmarks/peer_cinder_process.py"},
               "included": {
                   "cvtlab": "interpreter start, imports, example load (TOML, validation), "
                             "model build, 30 s launch, 10 ms output grid, summary as JSON",
                   "cinder": "interpreter start, imports, validate + decode (its flyweight-map "
                             "compile), run, report table, metrics/summary as JSON"},
               "pairs": pairs,
               "cvtlab_wall_s": stats(p["cvtlab_wall_s"] for p in pairs),
               "cvtlab_cpu_s": stats(p["cvtlab_cpu_s"] for p in pairs)}
    if not args.skip_peer:
        process.update(cinder_wall_s=stats(p["cinder_wall_s"] for p in pairs),
                       cinder_cpu_s=stats(p["cinder_cpu_s"] for p in pairs),
                       wall_ratio_median=statistics.median(p["wall_ratio"] for p in pairs),
                       cpu_ratio_median=statistics.median(p["cpu_ratio"] for p in pairs))
    report["process_vs_process"] = process
    cold = {key: stats([p[key] for p in probes]) for key in probes[0]}
    cold.update(cli_main_s=stats(mains), interpreter_start_s=stats(startup))
    cold["importtime"] = importtime_summary(run_process(commands["importtime"])["stderr"])
    report["cold_start"] = cold

    ours = ours_runs[-1]["columns"]
    if peer is None:
        peer = peer_from_summary(args.peer_case)
        source = "cinder's published 0.25 s summary (reference_b_summary.csv)"
    else:
        source = "cinder's 10 ms report table from this run"
    summary = ours_runs[-1]["summary"]
    report["agreement"] = {
        "cinder_source": source,
        "table": agreement(ours, peer),
        "slip_window_s": {"rule": f"slip > {SLIP_THRESHOLD} m/s with the vehicle moving",
                          "cvtlab": slip_window(ours),
                          "cinder": slip_window(peer) if "slip_speed_mps" in peer else None,
                          "cvtlab_events": (summary["vehicle_start_time_s"],
                                            summary["lock_up_time_s"])},
        "shift_out_time_s": {"rule": f"ratio first {SHIFT_DROP:g} below its launch value",
                             "cvtlab": shift_out_time(ours), "cinder": shift_out_time(peer),
                             "cvtlab_event": summary["shift_out_time_s"]},
    }
    return report


# --- output -------------------------------------------------------------------------------

def ms(value):
    return f"{value * 1e3:.1f} ms"


def spread(s, scale=1.0, fmt=".1f", unit=""):
    return (f"{s['median'] * scale:{fmt}}{unit} ({s['min'] * scale:{fmt}}-"
            f"{s['max'] * scale:{fmt}}, n={s['n']})")


def print_report(report, console):
    solve, process, cold = (report["solve_vs_solve"], report["process_vs_process"],
                            report["cold_start"])
    ours = solve["cvtlab"]
    table = Table(title="solve against solve (warm, same process; median (min-max, n))")
    for column in ("", "cvtlab", "cinder-cvt", "ratio"):
        table.add_column(column)
    peer = solve.get("cinder")
    table.add_row("30 s launch, full output", spread(ours["wall_s"], 1e3, unit=" ms"),
                  spread(peer["run_and_project_s"], unit=" s") if peer else "—",
                  f"{solve['ratio_median']:.0f}x (by block: "
                  f"{', '.join(f'{r:.0f}' for r in solve['ratio_by_block'])})" if peer else "—")
    ref = solve.get("cvtlab_reference")
    if ref is not None:
        table.add_row(f"  that on the {ours['path']} path; the reference path",
                      spread(ref["wall_s"], 1e3, unit=" ms"), "",
                      f"{solve['reference_ratio_median']:.0f}x"
                      if "reference_ratio_median" in solve else "—")
    table.add_row("  of which", f"build {ms(ours['model_build_s']['median'])}, solve "
                  f"{ms(ours['solve_s']['median'])}, output {ms(ours['output_s']['median'])}",
                  "run + report table", "")
    table.add_row("validate + decode (apart)", "—",
                  spread(peer["validate_decode_s"], 1e3, unit=" ms") if peer else "—", "")
    table.add_row("first in process", ms(ours["first_launch_in_process_s"]),
                  f"decode {peer['first_validate_decode_s']:.1f} s (compile) + run "
                  f"{peer['first_run_and_project_s']:.1f} s" if peer else "—", "")
    target = TARGETS
    table.add_row("target", f"<= {target['warm_solve_ms']:.0f} ms", "",
                  f">= {target['warm_ratio']:.0f}x")
    console.print(table)
    for side in ("cvtlab", "cinder"):
        console.print(f"  [dim]{side}: {solve['included'][side]}[/]")

    table = Table(title="whole process against whole process (cold, alternated A B)")
    for column in ("pair", "cvtlab wall / CPU", "cinder wall / CPU", "ratio wall / CPU"):
        table.add_column(column)
    for k, p in enumerate(process["pairs"], 1):
        if "cinder_wall_s" in p:
            table.add_row(str(k), f"{p['cvtlab_wall_s']:.3f} / {p['cvtlab_cpu_s']:.3f} s",
                          f"{p['cinder_wall_s']:.1f} / {p['cinder_cpu_s']:.1f} s",
                          f"{p['wall_ratio']:.0f}x / {p['cpu_ratio']:.0f}x")
        else:
            table.add_row(str(k), f"{p['cvtlab_wall_s']:.3f} / {p['cvtlab_cpu_s']:.3f} s",
                          "—", "—")
    median = ("median", f"{process['cvtlab_wall_s']['median']:.3f} / "
              f"{process['cvtlab_cpu_s']['median']:.3f} s")
    if "cinder_wall_s" in process:
        table.add_row(*median, f"{process['cinder_wall_s']['median']:.1f} / "
                      f"{process['cinder_cpu_s']['median']:.1f} s",
                      f"{process['wall_ratio_median']:.0f}x / {process['cpu_ratio_median']:.0f}x")
    else:
        table.add_row(*median, "—", "—")
    table.add_row("target", f"<= {target['process_s']} s", "", f">= {target['process_ratio']:.0f}x")
    console.print(table)
    for side in ("cvtlab", "cinder"):
        console.print(f"  [dim]{process['commands'][side]}: {process['included'][side]}[/]")
    inner = [p["cinder_parts_s"] for p in process["pairs"] if "cinder_parts_s" in p]
    if inner:
        console.print("  [dim]cinder process, its own timings (median): " + ", ".join(
            f"{key.replace('_', ' ')} {statistics.median(i[key] for i in inner):.2f} s"
            for key in inner[0]) + "[/]")

    table = Table(title=f"cvtlab cold start in parts (fresh interpreters beside each process "
                        f"pair, median of {cold['cli_main_s']['n']})")
    table.add_column("part")
    table.add_column("time", justify="right")
    parts = (("interpreter start (python -c pass)", "interpreter_start_s"),
             ("import cvtlab.cli.main", "import_cli_main_s"),
             ("import cvtlab.solvers.simulate (numpy...)", "import_simulate_s"),
             ("example load (peer-reference-b)", "example_load_s"),
             ("model build (first launch)", "model_build_s"),
             ("solve (first launch)", "solve_s"), ("output grid (first launch)", "output_s"),
             ("summary to JSON", "summary_json_s"))
    total = 0.0
    for label, key in parts:
        total += cold[key]["median"]
        table.add_row(label, ms(cold[key]["median"]))
    table.add_row("sum of the parts", ms(total))
    table.add_row("CLI main(...) in a fresh interpreter (imports, load, launch, JSON)",
                  ms(cold["cli_main_s"]["median"]))
    whole = process["cvtlab_wall_s"]["median"]
    table.add_row("whole CLI process (median above)", ms(whole))
    table.add_row("  of which interpreter start + exit (whole - main)",
                  ms(whole - cold["cli_main_s"]["median"]))
    console.print(table)
    imports = cold["importtime"]
    table = Table(title="python -X importtime of the CLI process: self time by top-level "
                        "package (inflated by the tracing)")
    table.add_column("package")
    table.add_column("self", justify="right")
    for name, seconds in imports["top_packages_self_s"].items():
        table.add_row(name, ms(seconds))
    table.add_row("others", ms(imports["other_packages_self_s"]))
    table.add_row("all imports", ms(imports["total_s"]))
    table.add_row("cvtlab.cli.main (cumulative)", ms(imports["cli_main_cumulative_s"] or 0.0))
    table.add_row("imported after cvtlab.cli.main (the command)", ms(imports["after_cli_main_s"]))
    console.print(table)

    agree = report["agreement"]
    table = Table(title=f"cvtlab ({EXAMPLE}) / cinder-cvt 1.2.0 (reference_b.json): "
                        f"{agree['cinder_source']}")
    table.add_column("t (s)")
    for _, label, _ in QUANTITIES:
        table.add_column(label)
    for row in agree["table"]:
        cells = []
        for key, _, fmt in QUANTITIES:
            cell = row[key]
            diff = cell["relative_difference"]
            cells.append(f"{cell['cvtlab']:{fmt}} / {cell['cinder']:{fmt}}"
                         + (f" ({diff:+.1%})" if diff is not None else ""))
        table.add_row(f"{row['time_s']:g}", *cells)
    console.print(table)
    slip, shift = agree["slip_window_s"], agree["shift_out_time_s"]

    def window(w, digits=2):
        return "—" if w is None or w[0] is None else f"{w[0]:.{digits}f}-{w[1]:.{digits}f} s"

    console.print(f"primary slip window ({slip['rule']}): cvtlab {window(slip['cvtlab'])} "
                  f"(events: vehicle start to lock-up {window(slip['cvtlab_events'], 3)}), "
                  f"cinder {window(slip['cinder'])}")

    def when(t):
        if t is None:
            return "—"
        if isinstance(t, dict):
            low, high = t["between_s"]
            return f"{t['time_s']:.3f} s" if high - low < 0.05 else \
                f"between {low:.2f} and {high:.2f} s"
        return f"{t:.3f} s"

    console.print(f"shift-out time ({shift['rule']}): cvtlab {when(shift['cvtlab'])} (event "
                  f"{when(shift['cvtlab_event'])}), cinder {when(shift['cinder'])}")


def _plain(value):
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"not JSON: {type(value)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--peer-case", type=Path, default=DEFAULT_CASE,
                        help="cinder's reference_b.json (default: "
                             "<repo>/../shared/peers/cinder-cvt/reference_b.json)")
    parser.add_argument("--repeat", type=int, default=15,
                        help="warm cvtlab launches, in blocks between the cinder runs")
    parser.add_argument("--peer-repeat", type=int, default=3,
                        help="warm cinder runs (~30-40 s each)")
    parser.add_argument("--pairs", type=int, default=3,
                        help="whole-process pairs, cvtlab then cinder")
    parser.add_argument("--skip-peer", action="store_true",
                        help="run no cinder: compare with its published 0.25 s summary")
    parser.add_argument("--json", type=Path, help="write every figure to this JSON file")
    args = parser.parse_args()
    if args.repeat < max(args.peer_repeat, 1) or args.peer_repeat < 1 or args.pairs < 1:
        parser.error("need --pairs >= 1, --peer-repeat >= 1 and --repeat >= --peer-repeat")
    console = Console() if sys.stdout.isatty() else Console(width=120)
    report = measure(args, console)
    print_report(report, console)
    if args.json:
        args.json.write_text(json.dumps(report, indent=1, default=_plain))
        console.print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
