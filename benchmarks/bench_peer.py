"""cvtlab vs cinder-cvt 1.2.0 on the same Baja launch, in one run.

cinder-cvt (CC BY-NC 4.0; benchmark environment only, never a project dependency) runs
its own composed case ``shared/peers/cinder-cvt/reference_b.json``; cvtlab runs the
bundled ``peer-reference-b`` example, the same case translated field by field (the
example's header says how). Reports the wall-time ratio and the trajectory agreement at
0.5, 1, 2, 3, 5, 8, 10 and 30 s, the primary slip window and the shift-out time.

Set up once (a separate environment)::

    python3 -m venv .bench && . .bench/bin/activate
    pip install -e . cinder-cvt==1.2.0
    python benchmarks/bench_peer.py [--shift-model force] [--skip-peer]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

TIMES = (0.5, 1, 2, 3, 5, 8, 10, 30)
TIMINGS: dict = {}
RPM = 30 / math.pi
PEER_CASE = Path(__file__).resolve().parents[2] / "shared" / "peers" / "cinder-cvt" / \
    "reference_b.json"


def run_peer(case_path: Path) -> tuple[dict, float]:
    """cinder-cvt's documented API (shared/peers/cinder-cvt/README.md)."""
    start = time.perf_counter()
    from cinder.contracts import (
        decode_simulation_case_document,
        project_simulation_result,
        validate_simulation_case_document,
    )

    doc = json.loads(case_path.read_text())
    assert validate_simulation_case_document(doc).is_valid
    case = decode_simulation_case_document(doc)
    result = case.system.run(time_span=case.time_span, initial_state=case.initial_state,
                             initial_mode=case.initial_mode, settings=case.integrator_settings,
                             reporting_settings=case.reporting_settings)
    table = project_simulation_result(result)["report_table"]
    wall = time.perf_counter() - start
    columns = {c["key"]: np.asarray(c["values"], dtype=float) for c in table["columns"]}
    time_s = columns["time_s"]
    out = {
        "time_s": time_s,
        "engine_speed_rpm": columns["state.primary_angular_speed"] * RPM,
        "vehicle_speed_mps": columns["vehicle.speed"],
        "cvt_ratio": columns["geometry.effective_ratio_secondary_over_primary"],
        "distance_m": columns["vehicle.distance"],
        "slip_speed_mps": np.abs(columns["contact.primary_relative_speed"]),
        "shift_mm": columns["state.shift_position"] * 1e3,
    }
    return out, wall


def run_cvtlab(shift_model: str) -> tuple[dict, float]:
    start = time.perf_counter()
    import cvtlab
    from cvtlab.solvers.scenarios import run_scenario

    imported = time.perf_counter()
    setup = cvtlab.example("peer-reference-b")
    loaded = time.perf_counter()
    result = run_scenario(setup, "launch", duration=30.0, shift_model=shift_model)
    wall = time.perf_counter() - start
    run_scenario(setup, "launch", duration=30.0, shift_model=shift_model)  # warm
    warm = time.perf_counter() - start - wall
    TIMINGS.update(import_s=imported - start, load_s=loaded - imported,
                   first_run_s=start + wall - loaded, warm_run_s=warm, total_s=wall)
    out = {name: result[name] for name in ("time_s", "engine_speed_rpm", "vehicle_speed_mps",
                                           "cvt_ratio", "distance_m", "slip_speed_mps",
                                           "sheave_travel_mm")}
    # slip counts once the sheave clamps the belt (cinder reports contact slip only)
    out["slip_speed_mps"] = np.where(result["primary_capacity_nm"] > 0,
                                     np.abs(out["slip_speed_mps"]), 0.0)
    out["shift_mm"] = out.pop("sheave_travel_mm")
    return out, wall


def slip_window(run, threshold=0.05):
    slipping = run["slip_speed_mps"] > threshold
    moving = run["time_s"][slipping]
    return (float(moving[0]), float(moving[-1])) if moving.size else (None, None)


def shift_out_time(run, deadzone_mm=2.4892, margin_mm=0.1):
    index = np.flatnonzero(run["shift_mm"] > deadzone_mm + margin_mm)
    return float(run["time_s"][index[0]]) if index.size else None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shift-model", default="force")
    parser.add_argument("--skip-peer", action="store_true",
                        help="use the peer's published 0.25 s summary instead of running it")
    args = parser.parse_args()
    ours, our_wall = run_cvtlab(args.shift_model)
    if args.skip_peer:
        import csv

        summary = PEER_CASE.parent / "reference_b_summary.csv"
        rows = list(csv.DictReader(summary.open()))
        peer = {"time_s": np.array([float(r["t_s"]) for r in rows]),
                "engine_speed_rpm": np.array([float(r["engine_rpm"]) for r in rows]),
                "vehicle_speed_mps": np.array([float(r["vehicle_kmh"]) / 3.6 for r in rows]),
                "cvt_ratio": np.array([float(r["ratio_sec_over_prim"]) for r in rows]),
                "distance_m": np.array([float(r["distance_m"]) for r in rows]),
                "shift_mm": np.array([float(r["shift_mm"]) for r in rows])}
        peer_wall = float("nan")
    else:
        peer, peer_wall = run_peer(PEER_CASE)
    console = Console()
    table = Table(title="cvtlab (peer-reference-b) vs cinder-cvt 1.2.0 (reference_b.json)")
    table.add_column("t (s)")
    for name in ("engine rpm", "speed m/s", "ratio", "distance m"):
        table.add_column(f"{name} cvtlab / cinder")
    for t in TIMES:
        cells = []
        for key, fmt in (("engine_speed_rpm", ".0f"), ("vehicle_speed_mps", ".2f"),
                         ("cvt_ratio", ".3f"), ("distance_m", ".1f")):
            a = np.interp(t, ours["time_s"], ours[key])
            b = np.interp(t, peer["time_s"], peer[key])
            cells.append(f"{a:{fmt}} / {b:{fmt}}")
        table.add_row(f"{t:g}", *cells)
    console.print(table)
    if "slip_speed_mps" in peer:
        console.print(f"primary slip window: cvtlab {slip_window(ours)}, cinder "
                      f"{slip_window(peer)} s")
    console.print(f"shift-out time: cvtlab {shift_out_time(ours)}, cinder "
                  f"{shift_out_time(peer)} s")
    ratio = peer_wall / our_wall if math.isfinite(peer_wall) else float("nan")
    t = TIMINGS
    console.print(f"cvtlab wall: import {t['import_s']:.3f} s + load {t['load_s']:.3f} s + "
                  f"first 30 s launch {t['first_run_s']:.3f} s (a second one "
                  f"{t['warm_run_s']:.3f} s)")
    console.print(f"wall time, 30 s launch (import + load + solve): cvtlab {our_wall:.3f} s, "
                  f"cinder {peer_wall:.1f} s -> {ratio:.0f}x (solve only: "
                  f"{peer_wall / t['first_run_s']:.0f}x)")


if __name__ == "__main__":
    main()
