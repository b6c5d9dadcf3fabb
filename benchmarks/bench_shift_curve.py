"""Shift-curve speed: cvtlab's vectorised solvers vs a naive per-point scipy root-find and
vs the same solvers at an earlier revision.

Targets (issue: the shift curve from the clutch hardware): a 200-point curve well under
20 ms; a batch of 1,000 setups under 2 s; and (issue "[2 of 5]") the curve in half the time
of revision 76e02d8 (<= 5 ms where that took ~10 ms). Each is measured against a baseline
that solves the same sheave force balance one point at a time with
``scipy.optimize.brentq``, in the same process, and the baseline's answers are checked
against cvtlab's:

- curve against the earlier revision: ``shift_curve(setup)`` against that revision's
  ``solve_shift_curve`` on the same model tables (its root finder, helix law, CVT model and
  solvers read with ``git show``, :mod:`baseline`); alternated A B; agreement: the travel
  and engine speed at every point of the curve.

- curve: ``shift_curve(setup)`` (200 points, its full table of columns) against brentq on
  the primary travel at each of the curve's vehicle speeds past the launch (the belt
  locked: the ratio ties engine to wheel); both warmed once, then alternated A B for
  ``--repeat`` pairs; the ratio pair by pair, medians quoted. Agreement: the travel at
  the curve's shifting points.
- batch: ``shift_metrics_batch`` on 1,000 tunes that differ in flyweight mass only, at 41
  travel nodes, against brentq on the engine speed at every node of every tune (timed on
  the first 20 tunes and scaled to 1,000; the batch also computes the held-shift
  quantiles, the baseline only the roots). Agreement: shift-out and shift-end engine
  speed of those 20 tunes. A second row times the batch on 1,000 tunes that vary four
  parts (flyweight mass, spring rate, helix angle, torsion preload) at its default 81
  nodes against the 2 s target; the naive baseline cannot vary those parts, so that row
  has no ratio.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numpy as np
from rich.console import Console
from rich.table import Table
from scipy.optimize import brentq

from baseline import baseline_solvers


def cvtlab_pieces(example: str):
    """Everything this script asks of cvtlab: the curve, the batch, and the force balance
    (with its travel range, ratio and drive) that the naive baselines solve."""
    import cvtlab
    from cvtlab.api import shift_curve
    from cvtlab.solvers.shift_batch import shift_metrics_batch

    setup = cvtlab.example(example)
    built = cvtlab.build_model(setup)
    model, drive = built.cvt, built.drive()

    def curve():
        c = shift_curve(setup)
        return {key: np.asarray(c[key]) for key in ("vehicle_speed_mps", "primary_travel_mm",
                                                    "phase")}

    def batch(nodes, **tunes):
        return shift_metrics_batch(model, drive, nodes=nodes, **tunes)

    def balance(omega, s, scale=1.0):
        """Upshift sheave balance, N: flyweights x scale - spring - belt need - friction."""
        coefficient = float(model.at(model.flyweight_coefficient, s))
        spring = float(model.at(model.spring_force, s))
        need = float(model.sheave_force_required(drive.engine_torque(omega), omega, s))
        return scale * coefficient * omega**2 - spring - need

    def lowest_speed(s, scale=1.0):
        """Engine speed where the scaled flyweights first beat the spring and friction."""
        push = float(model.at(model.spring_force, s)) + model.sheave_friction
        return math.sqrt(max(push, 0.0) / (scale * float(model.at(model.flyweight_coefficient,
                                                                   s))))

    return {
        "curve": curve, "batch": batch, "balance": balance, "lowest_speed": lowest_speed,
        "baseline": baseline_solvers(built), "full_curve": lambda: shift_curve(setup),
        "built_curve": lambda: shift_curve(built),
        "travel": (model.low_travel, model.high_travel), "max_speed": drive.max_speed,
        "ratio_at": lambda s: float(model.ratio_at(s)),
        "secondary_speed": lambda v: float(drive.secondary_speed(v)),
        "vehicle_speed": lambda omega_s: float(drive.vehicle_speed(omega_s)),
    }


def naive_curve(cvt, speeds):
    """Per vehicle speed, brentq on the travel (belt locked: engine = ratio x secondary)."""
    s0, s1 = cvt["travel"]
    out = []
    for v in speeds:
        omega_s = cvt["secondary_speed"](v)

        def g(s, omega_s=omega_s):
            return cvt["balance"](cvt["ratio_at"](s) * omega_s, s)

        g0, g1 = g(s0), g(s1)
        if g0 <= 0 or g1 >= 0:
            out.append(s0 if g0 <= 0 else s1)
        else:
            out.append(brentq(g, s0, s1, xtol=1e-13))
    return np.array(out)


def naive_batch(cvt, scales, nodes):
    """Per tune, per travel node: brentq on the engine speed; then the shift-out (slowest
    balanced node) and shift-end (last balanced node) engine speeds, rad/s."""
    travel = np.linspace(*cvt["travel"], nodes)
    out = []
    for scale in scales:
        omegas = []
        for s in travel:
            def g(omega, s=s, scale=scale):
                return cvt["balance"](omega, s, scale)

            lo, hi = cvt["lowest_speed"](s, scale), cvt["max_speed"]
            omegas.append(brentq(g, lo, hi, xtol=1e-12) if g(lo) < 0 < g(hi) else np.nan)
        omegas = np.array(omegas)
        speed = np.array([cvt["vehicle_speed"](w / cvt["ratio_at"](s)) if np.isfinite(w)
                          else np.inf for w, s in zip(omegas, travel, strict=True)])
        if not np.isfinite(omegas).any():
            out.append((np.nan, np.nan))
            continue
        start = int(np.argmin(speed))
        stable = np.flatnonzero(np.isfinite(omegas) & (np.arange(nodes) >= start))
        out.append((omegas[start], omegas[stable[-1]]))
    return np.array(out)


def timed(func):
    start = time.perf_counter()
    value = func()
    return time.perf_counter() - start, value


def alternate(a, b, repeat):
    """Warm both, then A B A B ...: (times of a, times of b, ratios b/a pair by pair)."""
    a()
    b()
    ta, tb = [], []
    for _ in range(repeat):
        ta.append(timed(a)[0])
        tb.append(timed(b)[0])
    return ta, tb, [y / x for x, y in zip(ta, tb, strict=True)]


def med(values):
    return statistics.median(values)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--example", default="baja-gx9-ch440")
    parser.add_argument("--repeat", type=int, default=5, help="A B pairs for the curve")
    parser.add_argument("--batch-repeat", type=int, default=3, help="A B pairs for the batch")
    parser.add_argument("--pairs", type=int, default=40,
                        help="A B pairs for the curve against the earlier revision")
    args = parser.parse_args()
    cvt = cvtlab_pieces(args.example)
    rpm = 30 / math.pi

    curve = cvt["curve"]()
    locked = curve["vehicle_speed_mps"] > 0
    speeds = curve["vehicle_speed_mps"][locked]
    t_curve, t_naive, r_curve = alternate(cvt["curve"], lambda: naive_curve(cvt, speeds),
                                          args.repeat)
    shifting = (curve["phase"][locked] == "shift")
    naive_travel = naive_curve(cvt, speeds) * 1e3
    curve_gap = float(np.max(np.abs(naive_travel[shifting] - curve["primary_travel_mm"][
        locked][shifting]))) if shifting.any() else float("nan")

    baseline = cvt["baseline"]
    if baseline is not None:
        t_new, t_old, r_old = alternate(cvt["full_curve"], baseline.curve, args.pairs)
        ours, theirs = cvt["full_curve"](), baseline.curve()
        old_gap = (float(np.max(np.abs(ours["primary_travel_mm"] - theirs["primary_travel_mm"]))),
                   float(np.max(np.abs(ours["engine_speed_rpm"] - theirs["engine_speed_rpm"]))))

    # the same curve on the model built once (a setup's build_model, as every solver of an
    # experiment or a sweep takes it): the solve without the build
    cvt["built_curve"]()
    t_built = [timed(cvt["built_curve"])[0] for _ in range(args.pairs)]
    t_build = [timed(lambda: cvt["full_curve"]())[0] for _ in range(args.pairs)]

    rng = np.random.default_rng(2026)
    count, sample, nodes = 1000, 20, 41
    scales = rng.uniform(0.8, 1.25, count)
    t_batch, t_naive_batch, _ = alternate(
        lambda: cvt["batch"](nodes, flyweight_mass_scale=scales),
        lambda: naive_batch(cvt, scales[:sample], nodes), args.batch_repeat)
    ours = cvt["batch"](nodes, flyweight_mass_scale=scales[:sample])
    theirs = naive_batch(cvt, scales[:sample], nodes) * rpm
    both = np.column_stack([ours["shift_out_speed_rpm"], ours["shift_end_speed_rpm"]])
    batch_gap = float(np.nanmax(np.abs(both - theirs)))
    nan_match = bool(np.array_equal(np.isnan(both), np.isnan(theirs)))
    per_tune = [t / sample for t in t_naive_batch]
    batch_ratios = [p * count / b for p, b in zip(per_tune, t_batch, strict=True)]

    tunes = dict(flyweight_mass_scale=scales, spring_rate=rng.uniform(45, 80, count) * 175.1268,
                 helix_angle=np.radians(rng.uniform(28, 42, count)),
                 torsion_preload=np.radians(rng.uniform(12, 84, count)))
    cvt["batch"](81, **tunes)
    t_full = [timed(lambda: cvt["batch"](81, **tunes))[0] for _ in range(args.batch_repeat)]

    table = Table(title=f"shift-curve benchmark ({args.example}, one process, medians of "
                        f"alternated pairs)")
    for column in ("case", "cvtlab", "baseline", "ratio (by pair)", "agreement", "target"):
        table.add_column(column)
    table.add_row(f"200-point shift curve (naive: its {speeds.size} moving points)",
                  f"{med(t_curve) * 1e3:.1f} ms", f"{med(t_naive) * 1e3:.0f} ms",
                  f"{med(r_curve):.0f}x ({min(r_curve):.0f}-{max(r_curve):.0f})",
                  f"travel within {curve_gap:.1e} mm", "well under 20 ms")
    if baseline is not None:
        table.add_row(f"200-point shift curve against revision {baseline.revision}",
                      f"{med(t_new) * 1e3:.2f} ms (min {min(t_new) * 1e3:.2f})",
                      f"{med(t_old) * 1e3:.2f} ms (min {min(t_old) * 1e3:.2f})",
                      f"{med(r_old):.2f}x ({min(r_old):.2f}-{max(r_old):.2f})",
                      f"travel within {old_gap[0]:.0e} mm, {old_gap[1]:.0e} rpm",
                      "<= 5 ms, >= 2x")
    table.add_row("200-point shift curve on a built model (no build_model)",
                  f"{med(t_built) * 1e3:.2f} ms (min {min(t_built) * 1e3:.2f})",
                  f"from the setup: {med(t_build) * 1e3:.2f} ms", "—", "same solver",
                  "<= 5 ms")
    table.add_row(f"1,000 tunes, flyweight mass, {nodes} nodes",
                  f"{med(t_batch):.3f} s",
                  f"{med(per_tune) * count:.1f} s (from {sample})",
                  f"{med(batch_ratios):.0f}x ({min(batch_ratios):.0f}-{max(batch_ratios):.0f})",
                  f"within {batch_gap:.1e} rpm" + ("" if nan_match else ", NaN mismatch"),
                  "under 2 s")
    table.add_row("1,000 tunes, 4 parts, 81 nodes", f"{med(t_full):.3f} s", "—", "—", "—",
                  "under 2 s")
    (Console() if sys.stdout.isatty() else Console(width=140)).print(table)


if __name__ == "__main__":
    main()
