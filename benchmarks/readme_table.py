"""Print the "last measured" Markdown of benchmarks/README.md from ``bench_peer.py --json``.

    python benchmarks/bench_peer.py --json bench_peer.json
    python benchmarks/readme_table.py bench_peer.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def ms(seconds: float) -> str:
    return f"{seconds * 1e3:.0f} ms" if seconds >= 0.01 else f"{seconds * 1e3:.1f} ms"


def spread(s: dict, unit: str = "s") -> str:
    if unit == "ms":
        return f"{ms(s['median'])} ({ms(s['min'])}-{ms(s['max'])}, n={s['n']})"
    return f"{s['median']:.2f} s ({s['min']:.2f}-{s['max']:.2f}, n={s['n']})"


def markdown(report: dict) -> str:
    solve, process, cold = (report["solve_vs_solve"], report["process_vs_process"],
                            report["cold_start"])
    targets = report["targets"]
    ours, peer = solve["cvtlab"], solve.get("cinder")
    lines = [f"Last measured {report['date']} on a shared 2-core machine (Python "
             f"{report['machine']['python']}; medians (min-max, n); every ratio from runs in "
             f"the same script run):", "",
             "| comparison | cvtlab | cinder-cvt 1.2.0 | ratio | target |",
             "|---|---|---|---|---|"]
    path = ours.get("path", "reference")
    lines.append(
        f"| solve against solve (warm, {path} path) | {spread(ours['wall_s'], 'ms')} | "
        + (f"{spread(peer['run_and_project_s'])} | {solve['ratio_median']:.0f}x (blocks: "
           + ", ".join(f"{r:.0f}" for r in solve["ratio_by_block"]) + ")"
           if peer else "not run | —")
        + f" | <= {targets['warm_solve_ms']:.0f} ms, >= {targets['warm_ratio']:.0f}x |")
    ref = solve.get("cvtlab_reference")
    if ref is not None:
        lines.append(
            f"| solve against solve (warm, reference path) | {spread(ref['wall_s'], 'ms')} | "
            + (f"same runs | {solve['reference_ratio_median']:.0f}x (blocks: "
               + ", ".join(f"{r:.0f}" for r in solve["reference_ratio_by_block"]) + ")"
               if "reference_ratio_median" in solve else "not run | —")
            + f" | <= {targets['warm_solve_ms']:.0f} ms, >= {targets['warm_ratio']:.0f}x |")
    wall, cpu = process["cvtlab_wall_s"], process["cvtlab_cpu_s"]
    peer_process = process.get("cinder_wall_s")
    lines.append(
        f"| whole process against whole process (cold) | {spread(wall)} wall, "
        f"{cpu['median']:.2f} s CPU | "
        + (f"{spread(peer_process)} wall, {process['cinder_cpu_s']['median']:.1f} s CPU | "
           f"{process['wall_ratio_median']:.0f}x wall, {process['cpu_ratio_median']:.0f}x CPU "
           "(pairs: " + ", ".join(f"{p['wall_ratio']:.0f}" for p in process["pairs"]) + ")"
           if peer_process else "not run | —")
        + f" | <= {targets['process_s']} s, >= {targets['process_ratio']:.0f}x |")
    lines += ["", f"cvtlab's warm launch ({path} path): model build "
              f"{ms(ours['model_build_s']['median'])}, integration "
              f"{ms(ours['solve_s']['median'])} ({ours['rhs_evaluations']} right-hand-side "
              f"calls), output grid {ms(ours['output_s']['median'])}"
              + (f"; on the reference path integration {ms(ref['solve_s']['median'])} "
                 f"({ref['rhs_evaluations']} calls), output grid "
                 f"{ms(ref['output_s']['median'])}." if ref is not None else ".")]
    if peer:
        lines.append(f"cinder in the same process: first validate + decode "
                     f"{peer['first_validate_decode_s']:.1f} s (its flyweight-map compile), "
                     f"first run + report {peer['first_run_and_project_s']:.1f} s; later "
                     f"decodes {ms(peer['validate_decode_s']['median'])}.")
    parts = [("interpreter start", "interpreter_start_s"),
             ("import `cvtlab.cli.main`", "import_cli_main_s"),
             ("import the simulate module (numpy)", "import_simulate_s"),
             ("example load (includes building the pint unit registry)", "example_load_s"),
             ("model build", "model_build_s"), ("solve", "solve_s"),
             ("output grid", "output_s")]
    lines += ["", f"cvtlab cold start, fresh interpreters beside the process pairs (median of "
              f"{cold['cli_main_s']['n']}): "
              + ", ".join(f"{label} {ms(cold[key]['median'])}" for label, key in parts)
              + f"; the CLI's `main()` as a whole {ms(cold['cli_main_s']['median'])} of the "
              f"{ms(wall['median'])} process."]
    top = cold["importtime"]["top_packages_self_s"]
    lines.append("`python -X importtime` of the CLI process, self time by package (inflated "
                 "by the tracing): " + ", ".join(f"{k} {ms(v)}" for k, v in
                                                 list(top.items())[:5])
                 + f", all imports {ms(cold['importtime']['total_s'])}.")
    agree = report["agreement"]
    worst = {}
    for row in agree["table"]:
        for key, cell in row.items():
            if isinstance(cell, dict) and cell["relative_difference"] is not None:
                worst[key] = max(worst.get(key, 0.0), abs(cell["relative_difference"]))
    slip, shift = agree["slip_window_s"], agree["shift_out_time_s"]
    labels = {"engine_speed_rpm": "engine speed", "vehicle_speed_mps": "vehicle speed",
              "cvt_ratio": "ratio", "distance_m": "distance"}
    text = ", ".join(f"{labels.get(k, k)} {v:.1%}" for k, v in worst.items())
    lines += ["", f"Trajectory agreement with {agree['cinder_source']}: the largest relative "
              f"difference at 0.5, 1, 2, 3, 5, 8, 10 and 30 s is {text}."]
    if slip["cinder"] and shift["cinder"]:
        lines.append(f"Primary slip window {slip['cvtlab'][0]:.2f}-{slip['cvtlab'][1]:.2f} s "
                     f"(cinder {slip['cinder'][0]:.2f}-{slip['cinder'][1]:.2f} s); shift-out "
                     f"{shift['cvtlab']['time_s']:.3f} s (cinder "
                     f"{shift['cinder']['time_s']:.3f} s).")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("json", type=Path)
    print(markdown(json.loads(parser.parse_args().json.read_text())))


if __name__ == "__main__":
    main()
