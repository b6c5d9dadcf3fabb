"""Tuning benchmarks: inverse-solve accuracy, a 10,000-tune quasi-static sweep, time-domain
launches serial and on a local Dask cluster. Ratios against a baseline in the same process
(the machine is shared: the load average is printed beside every figure). Not a test.

    python benchmarks/bench_tuning.py [--launches 1000] [--workers 2] [--json]
    python benchmarks/bench_tuning.py --shared-builds   # the time-domain sweep's model builds
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np

import cvtlab
from cvtlab.io.overrides import override_setup
from cvtlab.tuning.knobs import batch_arguments, overrides, parse_axis
from cvtlab.tuning.sweep import points

EXAMPLES = ("baja-gx9-ch440", "peer-reference-b", "thesis-arctic-cat-2004")
SWEEP_AXES = ("secondary.helix_angle=24..42 deg", "primary.flyweight_mass=100..160 g",
              "primary.spring_rate=40..80 lbf/in", "secondary.torsion_preload=36..108 deg")


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def inverse_accuracy() -> list[dict]:
    """Targets from a perturbed tune (+6 % flyweight, -2 deg helix), solved back from the
    setup with the driving clutch plus the helix varied."""
    rows = []
    for name in EXAMPLES:
        setup = cvtlab.example(name)
        mass, helix = setup.primary.flyweight_mass, math.degrees(setup.secondary.helix_angle)
        truth = override_setup(setup, [*overrides(setup, {"primary.flyweight_mass":
                                                          mass * 1.06}, []),
                                       f"secondary.helix_angle={helix - 2} deg"])
        found = cvtlab.shift_metrics(truth)
        engage, held = (float(found[k][0]) for k in ("engagement_speed_rpm",
                                                     "held_shift_speed_rpm"))
        start = time.perf_counter()
        result = cvtlab.tune(setup, [f"engagement={engage:.3f} rpm",
                                     f"held_shift={held:.3f} rpm"],
                             vary=["primary.flyweight_mass", "primary.spring_installed_length",
                                   "secondary.helix_angle"], verify=1)
        seconds = time.perf_counter() - start
        best = result.summary["continuous_best"]
        trial = override_setup(setup, [f"{k}={v}" for k, v in best.items()
                                       if k != "primary.flyweight_mass"]
                               + overrides(setup, {"primary.flyweight_mass": cvtlab.Q_(
                                   best["primary.flyweight_mass"]).to("kg").magnitude}, []))
        again = cvtlab.shift_metrics(trial)
        rows.append({"example": name, "target_engagement_rpm": engage,
                     "target_held_rpm": held,
                     "continuous_engagement_miss_rpm": float(again["engagement_speed_rpm"][0])
                     - engage,
                     "continuous_held_miss_rpm": float(again["held_shift_speed_rpm"][0]) - held,
                     "snapped_rank1_worst_miss_tol": float(result["worst_miss"][0]),
                     "tune_wall_s": seconds, "load": _load()})
    return rows


def sweep_speed(count: int = 10000) -> dict:
    """The sweep (axes parsed, hashes, chunks, progress off) against one direct batch call
    of the same tunes."""
    setup = cvtlab.example("baja-gx9-ch440")
    axes = [parse_axis(a, setup) for a in SWEEP_AXES]
    values = points(axes, f"lhs:{count}")
    cvtlab.sweep(setup, list(SWEEP_AXES), sample="lhs:50")  # warm
    pairs = []
    for _ in range(2):
        start = time.perf_counter()
        cvtlab.shift_metrics(setup, **batch_arguments(setup, {a.key: values[:, j]
                                                              for j, a in enumerate(axes)}))
        direct = time.perf_counter() - start
        start = time.perf_counter()
        cvtlab.sweep(setup, list(SWEEP_AXES), sample=f"lhs:{count}")
        swept = time.perf_counter() - start
        pairs.append((swept, direct))
    swept, direct = (float(np.median([p[i] for p in pairs])) for i in (0, 1))
    return {"tunes": count, "sweep_s": swept, "direct_batch_s": direct,
            "sweep_over_direct": swept / direct, "load": _load(), "cores": os.cpu_count()}


def launches(count: int, workers: int) -> dict:
    """``count`` 10 s time-domain launches (a helix x flyweight grid) serial, then on a
    local cluster of ``workers`` processes: the same rows, the ratio."""
    setup = cvtlab.example("baja-gx9-ch440")
    side = int(math.ceil(math.sqrt(count)))
    vary = [f"secondary.helix_angle=30..42 deg step {12 / max(side - 1, 1)}",
            f"primary.flyweight_mass=120..150 g step {30 / max(side - 1, 1)}"]
    rows = len(points([parse_axis(v, setup) for v in vary]))
    start = time.perf_counter()
    serial = cvtlab.sweep(setup, vary, time_domain=True)
    serial_s = time.perf_counter() - start
    load_serial = _load()
    start = time.perf_counter()
    parallel = cvtlab.sweep(setup, vary, time_domain=True, workers=workers)
    parallel_s = time.perf_counter() - start
    same = bool(np.array_equal(serial["time_to_300_wheel_rpm_s"],
                               parallel["time_to_300_wheel_rpm_s"], equal_nan=True))
    return {"launches": rows, "serial_s": serial_s, "per_launch_ms": 1e3 * serial_s / rows,
            "serial_1000_launches_s_extrapolated": serial_s / rows * 1000,
            f"workers_{workers}_s": parallel_s, "speedup": serial_s / parallel_s,
            "scaling_per_worker": serial_s / parallel_s / workers, "same_results": same,
            "load_serial": load_serial, "load_parallel": _load()}


def shared_builds(count: int = 100, pairs: int = 3) -> dict:
    """A time-domain sweep of ``count`` launches (helix x flyweight mass) with what its
    trials share when they build their models (the flyweight linkage's contact solve, the
    engine's tables, the ratio range) against the same sweep with nothing remembered,
    alternated in this process: per-launch time, the ratio pair by pair, and the results
    compared."""
    from cvtlab import geometry
    from cvtlab import model as model_module
    from cvtlab.parts import flyweights

    setup = cvtlab.example("baja-gx9-ch440")
    side = int(math.ceil(math.sqrt(count)))
    vary = [f"secondary.helix_angle=30..42 deg step {12 / max(side - 1, 1)}",
            f"primary.flyweight_mass=120..150 g step {30 / max(side - 1, 1)}"]
    rows = len(points([parse_axis(v, setup) for v in vary]))
    remembered, ratio_range = model_module._engine_model_of, geometry._ratio_range

    def run(shared: bool):
        flyweights.CONTACTS_KEPT = 32 if shared else 0
        model_module._engine_model_of = remembered if shared else \
            model_module._build_engine_model
        geometry._ratio_range = ratio_range if shared else ratio_range.__wrapped__
        flyweights._CONTACTS.clear()
        start = time.perf_counter()
        table = cvtlab.sweep(setup, vary, time_domain=True)
        return time.perf_counter() - start, table

    run(True)
    shared_s, scratch_s, same = [], [], True
    try:
        for _ in range(pairs):
            (a, ours), (b, theirs) = run(True), run(False)
            shared_s.append(a)
            scratch_s.append(b)
            same &= all(np.array_equal(column, theirs.columns[name], equal_nan=True)
                        for name, column in ours.columns.items()
                        if np.asarray(column).dtype.kind == "f")
    finally:
        flyweights.CONTACTS_KEPT, model_module._engine_model_of = 32, remembered
        geometry._ratio_range = ratio_range
    ratios = [b / a for a, b in zip(shared_s, scratch_s, strict=True)]
    return {"launches": rows, "shared_ms_per_launch": 1e3 * float(np.median(shared_s)) / rows,
            "scratch_ms_per_launch": 1e3 * float(np.median(scratch_s)) / rows,
            "ratio_by_pair": ratios, "same_results": bool(same), "load": _load()}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--launches", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--shared-builds", action="store_true",
                        help="only the time-domain sweep with and without shared builds")
    args = parser.parse_args()
    if args.shared_builds:
        print(json.dumps(shared_builds(), indent=1))
        return
    report = {"inverse": inverse_accuracy(), "sweep": sweep_speed(),
              "shared_builds": shared_builds(),
              "launches": launches(args.launches, args.workers)}
    if args.json:
        print(json.dumps(report, indent=1))
        return
    for row in report["inverse"]:
        print(f"inverse {row['example']}: engagement miss "
              f"{row['continuous_engagement_miss_rpm']:+.2f} rpm, held miss "
              f"{row['continuous_held_miss_rpm']:+.2f} rpm (continuous); snapped rank 1 worst "
              f"{row['snapped_rank1_worst_miss_tol']:.2f} tolerances; {row['tune_wall_s']:.1f} s"
              f" (load {row['load']})")
    s = report["sweep"]
    print(f"sweep {s['tunes']} quasi-static tunes: {s['sweep_s']:.2f} s, direct batch "
          f"{s['direct_batch_s']:.2f} s, ratio {s['sweep_over_direct']:.3f} (load {s['load']})")
    b = report["shared_builds"]
    print(f"time-domain sweep of {b['launches']} launches: {b['shared_ms_per_launch']:.1f} ms "
          f"a launch with the trials' shared builds, {b['scratch_ms_per_launch']:.1f} ms "
          f"built from scratch (ratio by pair {', '.join(f'{r:.2f}' for r in b['ratio_by_pair'])};"
          f" same results: {b['same_results']}; load {b['load']})")
    print(json.dumps(report["launches"], indent=1))


if __name__ == "__main__":
    main()
