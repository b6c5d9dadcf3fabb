"""Inverse of bin 1: the belt torque the model's quasi-static force balance needs to hold each
logged (engine rpm, CVT ratio) sample, against the torque the engine can put into the belt
there (full-throttle torque of the setup at that rpm minus J_e omega_e', the engine's
acceleration from the smoothed log). Where the balance needs more than the engine can give,
no load on the wheels (rigid or spinning tyre, any vehicle mass) can hold that ratio at that
rpm: the CVT's own balance (flyweights, springs, helix) would have to differ.

``python research/required_torque.py [SETUP.toml]``
"""
import sys

import numpy as np
from runs import load, runs_for

from cvtlab.constants import RPM
from cvtlab.metrics import moving_median
from cvtlab.model import build_model
from cvtlab.numerics import brent

path = sys.argv[1] if len(sys.argv) > 1 else None
base = load(path)
BANDS = ((3.6, 3.0), (3.0, 2.5), (2.5, 2.0), (2.0, 1.6))
print("per run and ratio band: median (engine rpm, torque the balance needs, torque the "
      "engine can give), N m")
for run in runs_for(base):
    setup = load(path, run.overrides)
    built = build_model(setup)
    cvt = built.cvt
    t = np.asarray(run.log["time_s"], float)
    e = moving_median(np.asarray(run.log["engine_speed_rpm"], float), 5)
    w = moving_median(np.asarray(run.log["wheel_speed_rpm"], float), 5)
    ratio = np.where(w > 20, e / (w * setup.driveline.reduction), np.nan)
    accel = np.gradient(e * RPM, t)
    travel = np.asarray(cvt.travel)
    ratios = np.asarray(cvt.ratio_at(travel))
    out = []
    for high, low in BANDS:
        sel = np.flatnonzero((ratio <= high) & (ratio > low) & (t > 0))
        need, give = [], []
        for i in sel:
            omega = e[i] * RPM
            s = float(np.interp(-ratio[i], -ratios, travel))
            available = float(cvt.primary_available(omega, s))

            def gap(tau, s=s, omega=omega, available=available, cvt=cvt):
                return float(cvt.sheave_force_required(tau, omega, s, 1)) - available

            tau = 0.0 if gap(0.0) >= 0 else (brent(gap, 0.0, 400.0) if gap(400.0) > 0 else 400.0)
            jfw = float(cvt.at(cvt.flyweight_inertia, s))
            engine = float(built.engine.torque(omega)) - (built.driver_inertia + jfw) * accel[i]
            need.append(tau)
            give.append(engine)
        if sel.size:
            out.append(f"{high}-{low}: {np.median(e[sel]):4.0f} rpm need {np.median(need):5.1f} "
                       f"give {np.median(give):5.1f}")
    print(f"{run.label} {run.tune}: " + "; ".join(out))
