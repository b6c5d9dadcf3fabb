"""Batch speed and memory: 10,000 quasi-static tunes, 100,000 in bounded memory, and the
``cvtlab sweep`` of 10,000 tunes, each against the same code at an earlier revision.

Targets (issue "[4 of 5]"): batch metrics of 10,000 tunes <= 1 s; ``cvtlab sweep`` of
10,000 tunes <= 2 s; 100,000 tunes in constant memory (chunked, results identical).

- batch: ``shift_metrics_batch`` on 10,000 tunes varying four parts (flyweight mass,
  spring rate, helix angle, torsion preload) at 81 nodes, against the batch of revision
  76e02d8 on the same model tables (:mod:`baseline`, read with ``git show``); alternated
  A B for ``--pairs`` pairs, in one process; agreement: every metric of every tune.
- memory: the peak traced by :mod:`tracemalloc` while the batch runs 10,000 and 100,000
  tunes (the output arrays are 65 bytes a tune); the baseline's peak at 10,000 (it holds
  every tune x node table at once).
- sweep: ``cvtlab sweep SETUP --vary ... --sample lhs:10000 -o OUT.csv`` as a
  whole process, both sides on the same setup file (the baseline revision's own
  ``baja-gx9-ch440.toml``) (interpreter start, imports, example load, the sweep, the CSV) against
  the same command run on revision 76e02d8's source (``git archive``, ``PYTHONPATH``);
  alternated A B for ``--sweep-pairs`` pairs; agreement: the two CSV files' metric columns.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from baseline import baseline_solvers, baseline_source

SWEEP_AXES = ("secondary.helix_angle=24..42 deg", "primary.flyweight_mass=100..160 g",
              "primary.spring_rate=40..80 lbf/in", "secondary.torsion_preload=36..108 deg")


def tunes(count: int, seed: int = 2026) -> dict:
    rng = np.random.default_rng(seed)
    return dict(flyweight_mass_scale=rng.uniform(0.8, 1.25, count),
                spring_rate=rng.uniform(45, 80, count) * 175.1268,
                helix_angle=np.radians(rng.uniform(28, 42, count)),
                torsion_preload=np.radians(rng.uniform(12, 84, count)))


def timed(func):
    start = time.perf_counter()
    value = func()
    return time.perf_counter() - start, value


def peak_memory(func) -> float:
    """Peak bytes traced while ``func`` runs."""
    tracemalloc.start()
    try:
        func()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def worst_gap(ours: dict, theirs: dict) -> float:
    """Largest difference over the metrics both give, NaN where they agree on NaN; inf
    where one is NaN and the other not."""
    gap = 0.0
    for key, value in theirs.items():
        a, b = np.asarray(ours[key], float), np.asarray(value, float)
        if not np.array_equal(np.isnan(a), np.isnan(b)):
            return float("inf")
        if np.isfinite(a).any():
            gap = max(gap, float(np.nanmax(np.abs(a - b))))
    return gap


def sweep_command(setup: str, output: Path) -> list[str]:
    command = [sys.executable, "-m", "cvtlab", "sweep", setup, "--sample",
               "lhs:10000", "-o", str(output)]
    for axis in SWEEP_AXES:
        command += ["--vary", axis]
    return command


def run_sweep(setup: str, output: Path, source: Path | None) -> float:
    """Wall time of one whole ``cvtlab sweep`` process (``source``: a PYTHONPATH)."""
    output.unlink(missing_ok=True)
    env = dict(os.environ)
    if source is not None:
        env["PYTHONPATH"] = str(source)
    start = time.perf_counter()
    subprocess.run(sweep_command(setup, output), env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def csv_gap(a: Path, b: Path) -> float:
    """Largest difference between the numeric columns of two sweep CSV files."""
    def read(path):
        with path.open(encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
        return {k: np.array([float(r[k]) if r[k] not in ("", "nan") else np.nan
                             for r in rows]) for k in rows[0] if k != "setup_hash"}
    ours, theirs = read(a), read(b)
    return worst_gap(ours, theirs)


def med(values):
    return statistics.median(values)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=3, help="A B pairs for the batch")
    parser.add_argument("--sweep-pairs", type=int, default=3, help="A B pairs for the sweep")
    args = parser.parse_args()
    import cvtlab
    from cvtlab.solvers.shift_batch import CHUNK_SIZE, shift_metrics_batch

    built = cvtlab.build_model(cvtlab.example("baja-gx9-ch440"))
    model, drive = built.cvt, built.drive()
    baseline = baseline_solvers(built)
    table = Table(title=f"batch benchmark (baja-gx9-ch440; load average "
                        f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores)")
    for column in ("case", "cvtlab", f"revision {baseline.revision if baseline else '-'}",
                   "ratio (by pair)", "agreement", "target"):
        table.add_column(column)

    ten = tunes(10000)
    ours = shift_metrics_batch(model, drive, **ten)
    if baseline is not None:
        theirs = baseline.batch(81, **ten)
        t_new, t_old = [], []
        for _ in range(args.pairs):
            t_new.append(timed(lambda: shift_metrics_batch(model, drive, **ten))[0])
            t_old.append(timed(lambda: baseline.batch(81, **ten))[0])
        ratios = [o / n for n, o in zip(t_new, t_old, strict=True)]
        table.add_row("10,000 tunes, 4 parts, 81 nodes",
                      f"{med(t_new):.3f} s (min {min(t_new):.3f})",
                      f"{med(t_old):.3f} s (min {min(t_old):.3f})",
                      f"{med(ratios):.1f}x ({min(ratios):.1f}-{max(ratios):.1f})",
                      f"within {worst_gap(ours, theirs):.0e} (rpm, m/s, mm)", "<= 1 s")

    hundred = tunes(100000, seed=7)
    peaks = [peak_memory(lambda: shift_metrics_batch(model, drive, **ten)),
             peak_memory(lambda: shift_metrics_batch(model, drive, **hundred))]
    t_hundred = timed(lambda: shift_metrics_batch(model, drive, **hundred))[0]
    whole = shift_metrics_batch(model, drive, chunk_size=10000, **ten)
    same = all(np.array_equal(whole[k], ours[k], equal_nan=True) for k in ours)
    old_peak = peak_memory(lambda: baseline.batch(81, **ten)) if baseline else None
    table.add_row(f"memory: 10,000 / 100,000 tunes (chunks of {CHUNK_SIZE})",
                  f"{peaks[0] / 1e6:.1f} / {peaks[1] / 1e6:.1f} MB peak; 100,000 in "
                  f"{t_hundred:.2f} s",
                  f"{old_peak / 1e6:.0f} MB at 10,000" if old_peak else "-", "-",
                  "one chunk of 10,000 gives identical results" if same else
                  "CHUNKED RESULTS DIFFER",
                  "constant beyond the outputs (6.5 MB at 100,000)")

    source = baseline_source()
    with tempfile.TemporaryDirectory() as folder:
        new_csv, old_csv = Path(folder) / "new.csv", Path(folder) / "old.csv"
        # both processes sweep the same setup file: the baseline revision's own example
        # (the current example carries fields that revision does not know)
        setup = "baja-gx9-ch440"
        if source is not None:
            examples = source / "cvtlab" / "examples"
            setup = str(examples / "baja-gx9-ch440.toml")
        s_new, s_old = [], []
        for _ in range(args.sweep_pairs):
            s_new.append(run_sweep(setup, new_csv, None))
            if source is not None:
                s_old.append(run_sweep(setup, old_csv, source))
        if source is not None:
            ratios = [o / n for n, o in zip(s_new, s_old, strict=True)]
            table.add_row("cvtlab sweep, 10,000 tunes (whole process)",
                          f"{med(s_new):.2f} s (min {min(s_new):.2f})",
                          f"{med(s_old):.2f} s (min {min(s_old):.2f})",
                          f"{med(ratios):.1f}x ({min(ratios):.1f}-{max(ratios):.1f})",
                          f"CSV within {csv_gap(new_csv, old_csv):.0e}", "<= 2 s")
        else:
            table.add_row("cvtlab sweep, 10,000 tunes (whole process)",
                          f"{med(s_new):.2f} s", "-", "-", "-", "<= 2 s")
    (Console() if sys.stdout.isatty() else Console(width=150)).print(table)


if __name__ == "__main__":
    main()
