"""Logger accelerometer (AccelX) against the acceleration the axle speed implies (rigid tyre).

AccelX offset: its mean over the second before time 0 (car at rest, engine idling).
Axle-implied: d(axle rpm)/dt x 2 pi / 60 x r_w (11.5 in), from a 0.1 s moving median and a
0.1 s central difference.
"""
import csv
from pathlib import Path

import numpy as np

import cvtlab
from cvtlab.io.logs import calibration_logs
from cvtlab.metrics import moving_median

FOLDER = Path(cvtlab.__file__).parent / "examples" / "logs" / "terps-2024"
R_W = 11.5 * 0.0254
G = 9.80665


def raw(path, names):
    rows = list(csv.reader(path.read_text().splitlines()))
    header = [h.split("|")[0].strip('"') for h in rows[0]]
    idx = {n: header.index(n) for n in names}
    out = {n: [] for n in names}
    for r in rows[1:]:
        for n in names:
            c = r[idx[n]] if idx[n] < len(r) else ""
            out[n].append(float(c) if c.strip() else np.nan)
    return {n: np.array(v) for n, v in out.items()}


def accel_on_grid(log):
    t0 = log.meta["time_zero"]
    r = raw(Path(log.meta["source"]), ["Interval", "AccelX", "Speed"])
    t = (r["Interval"] - t0) / 1e3
    ok = np.isfinite(r["AccelX"])
    ta, ax = t[ok], r["AccelX"][ok]
    offset = np.mean(ax[(ta < 0) & (ta > -1.0)])
    grid = log["time_s"]
    # 0.1 s running mean of the raw accelerometer
    sm = np.array([np.mean(ax[np.abs(ta - g) <= 0.05]) if np.any(np.abs(ta - g) <= 0.05)
                   else np.nan for g in grid])
    okg = np.isfinite(r["Speed"])
    return -(sm - offset), offset, t[okg], r["Speed"][okg]


rows = []
for log, tune in calibration_logs(FOLDER):
    name = Path(log.meta["source"]).name
    a_meas, offset, ts, gps = accel_on_grid(log)
    t = log["time_s"]
    w = moving_median(np.asarray(log["wheel_speed_rpm"], float), 5)
    dt = 0.05
    a_axle = np.interp(t + dt, t, w) - np.interp(t - dt, t, w)
    a_axle = a_axle / (2 * dt) * 2 * np.pi / 60 * R_W / G
    moving = np.flatnonzero(w > 20)
    tm = t[moving[0]]
    print(f"== {name} {tune['theta_helix']}/{tune['pretension']} idle {tune['idle']}: AccelX "
          f"offset {offset:+.2f} g, moves at {tm:.2f} s; GPS samples in 0-3 s: "
          f"{np.sum((ts > 0) & (ts < 3))}")
    for lo, hi in ((tm, tm + 0.1), (tm + 0.1, tm + 0.2), (tm + 0.2, tm + 0.3), (tm + 0.3, tm + 0.5),
                   (tm + 0.5, tm + 1.0), (tm + 1.0, tm + 2.0), (tm + 2.0, tm + 3.0),
                   (tm + 3.0, tm + 4.5)):
        sel = (t >= lo) & (t < hi)
        print(f"  {lo - tm:4.1f}-{hi - tm:3.1f} s after move: accelerometer "
              f"{np.nanmean(a_meas[sel]):5.2f} g, axle-implied {np.nanmean(a_axle[sel]):5.2f} g, "
              f"axle {np.nanmean(w[sel]):5.0f} rpm")
    rows.append((name, offset))
