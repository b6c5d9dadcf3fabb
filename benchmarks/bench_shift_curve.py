"""Shift-curve speed: cvtlab's vectorised solvers vs a naive per-point scipy root-find.

Targets (issue: the shift curve from the clutch hardware): a 200-point curve well under
20 ms; a batch of 1,000 setups under 2 s. Both are measured against a baseline that
solves the same sheave force balance one vehicle speed (or one tune) at a time with
``scipy.optimize.brentq``, in the same run.
"""

from __future__ import annotations

import math
import time

import numpy as np
from rich.console import Console
from rich.table import Table
from scipy.optimize import brentq

import cvtlab
from cvtlab.api import cvt_model, drive_for, shift_curve
from cvtlab.solvers.shift_batch import shift_metrics_batch


def best_of(func, repeat=5):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return min(times)


def naive_curve(model, drive, speeds):
    """Per-point brentq on the travel at each vehicle speed (locked belt phases only)."""
    s0, s1 = model.low_travel, model.high_travel
    out = []
    for v in speeds:
        omega_s = float(drive.secondary_speed(v))

        def g(s, omega_s=omega_s):
            omega = float(model.ratio_at(s)) * omega_s
            return float(model.residual(omega, s, drive.engine_torque(omega), 1.0))

        g0, g1 = g(s0), g(s1)
        if g0 <= 0 or g1 >= 0:
            out.append(s0 if g0 <= 0 else s1)
        else:
            out.append(brentq(g, s0, s1, xtol=1e-13))
    return np.array(out)


def naive_batch(model, drive, scales, nodes=41):
    """Per tune, per travel node: brentq on the engine speed (same balance as the batch)."""
    travel = np.linspace(model.low_travel, model.high_travel, nodes)
    held = []
    for scale in scales:
        omegas = []
        for s in travel:
            def g(omega, s=s, scale=scale):
                available = scale * float(model._at(model.flyweight_coefficient, s)) * omega**2 \
                    - float(model._at(model.spring_force, s))
                return available - float(model.primary_required(drive.engine_torque(omega),
                                                                 omega, s))
            hi = drive.governed_speed
            lo = math.sqrt(float(model._at(model.spring_force, s))
                           / (scale * float(model._at(model.flyweight_coefficient, s))))
            omegas.append(brentq(g, lo, hi) if g(lo) < 0 < g(hi) else np.nan)
        held.append(np.nanmean(omegas))
    return np.array(held)


def main():
    setup = cvtlab.example("baja-gx9-ch440")
    model, drive = cvt_model(setup), drive_for(setup)
    shift_curve(setup)  # warm up (tables, caches)
    curve = shift_curve(setup)
    speeds = curve["vehicle_speed_mps"][3:]
    t_curve = best_of(lambda: shift_curve(setup))
    t_naive = best_of(lambda: naive_curve(model, drive, speeds), repeat=1)

    rng = np.random.default_rng(2026)
    count = 1000
    tunes = dict(flyweight_mass_scale=rng.uniform(0.8, 1.25, count),
                 spring_rate=rng.uniform(45, 80, count) * 175.1268,
                 helix_angle=np.radians(rng.uniform(28, 42, count)),
                 torsion_preload=np.radians(rng.uniform(12, 84, count)))
    t_batch = best_of(lambda: shift_metrics_batch(model, drive, **tunes), repeat=3)
    sample = 20
    t_naive_batch = best_of(lambda: naive_batch(model, drive,
                                                tunes["flyweight_mass_scale"][:sample]),
                            repeat=1) * count / sample

    table = Table(title="shift-curve benchmark (baja-gx9-ch440, this machine)")
    for column in ("case", "cvtlab", "naive scipy", "speed-up", "target"):
        table.add_column(column)
    table.add_row("200-point shift curve", f"{t_curve * 1e3:.1f} ms", f"{t_naive * 1e3:.0f} ms",
                  f"{t_naive / t_curve:.0f}x", "well under 20 ms")
    table.add_row("1,000-tune batch (41 travel nodes)", f"{t_batch:.3f} s",
                  f"{t_naive_batch:.1f} s (from {sample})", f"{t_naive_batch / t_batch:.0f}x",
                  "under 2 s")
    Console().print(table)


if __name__ == "__main__":
    main()
