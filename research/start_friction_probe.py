"""Probe of "what would": a secondary that resists the start of its travel more than the
model says, as static (breakaway) friction of the cam buttons would. Emulated by a helix whose
first ``X`` mm of secondary travel run at ``theta - DELTA`` (the upshift clamp of a button
friction angle DELTA: tan(theta - rho)), then at theta; the same DELTA and X on both tunes.
Not physics to ship: a question to the logs.

``python start_friction_probe.py SETUP.toml``
"""
import dataclasses
import sys

import numpy as np
from runs import load, runs_for

import cvtlab
from cvtlab.constants import DEG
from cvtlab.metrics import ratio_bin_keys
from cvtlab.tuning.residuals import metrics_of, tune_groups, tune_means


def table_start(path, delta, until):
    base = load(path)
    runs = runs_for(base)
    logm, simm = [], []
    for run in runs:
        trial = load(path, run.overrides)
        theta = trial.secondary.helix_angle
        if delta > 0:
            sec = dataclasses.replace(trial.secondary, helix_angle=None, helix_segments=(
                (theta - delta, until), (theta, None)))
            trial = trial.replace(secondary=sec)
        sim = cvtlab.simulate(trial, "launch", duration=float(np.nanmax(run.log["time_s"])))
        logm.append(metrics_of(run.log, trial))
        simm.append(metrics_of(sim, trial))
    groups = tune_groups(runs)
    lm, sm = tune_means(logm, groups), tune_means(simm, groups)
    return " || ".join(
        f"{label}: bins " + " ".join(f"{sm[label][k] - lm[label][k]:+.0f}" for k in
                                     ratio_bin_keys())
        + f"; held {sm[label]['held_shift_1_3_speed_rpm']:.0f}" for label in groups)


path = sys.argv[1] if len(sys.argv) > 1 else None
for delta, until in ((0, 0), (6 * DEG, 2e-3), (6 * DEG, 4e-3), (10 * DEG, 3e-3)):
    print(f"start {delta / DEG:.0f} deg lower for {until * 1e3:.0f} mm |",
          table_start(path, delta, until), flush=True)
