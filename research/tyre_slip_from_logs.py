"""Tyre slip speed in the logs: tread speed (axle RPM2 x r_w) minus the vehicle speed from the
logger's accelerometer (AccelX, sign forward, offset = its mean over the second before time
0, integrated from rest at time 0). The accelerometer's drift (0.01 g of offset is 0.1 m/s
per second) bounds what this can say after the first second.

``python research/tyre_slip_from_logs.py``
"""
import contextlib
import io

import numpy as np

with contextlib.redirect_stdout(io.StringIO()):
    from accel_check import FOLDER, R_W, G, Path, calibration_logs, moving_median, raw

MARKS = (0.0, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 3.0)
print("slip speed (m/s) at move + " + " / ".join(f"{m:g}" for m in MARKS) + " s; "
      "tread speed at move + 1 s; traction coefficient needed at move + 0.05..0.2 s "
      "(accelerometer, RWD share 0.6, h/L 0.33, rolling 0.05)")
for log, tune in calibration_logs(FOLDER):
    t0 = log.meta["time_zero"]
    r = raw(Path(log.meta["source"]), ["Interval", "AccelX"])
    t = (r["Interval"] - t0) / 1e3
    ok = np.isfinite(r["AccelX"])
    ta, ax = t[ok], -r["AccelX"][ok]
    ax = ax - np.mean(ax[(ta < 0) & (ta > -1.0)])
    grid = np.asarray(log["time_s"], float)
    a = np.interp(grid, ta, ax) * G
    v = np.concatenate(([0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(grid))))
    u = moving_median(np.asarray(log["wheel_speed_rpm"], float), 5) * np.pi / 30 * R_W
    i = np.flatnonzero(u > 20 * np.pi / 30 * R_W)[0]
    slips = [np.interp(grid[i] + m, grid, u - v) for m in MARKS]
    sel = (grid >= grid[i] + 0.05) & (grid <= grid[i] + 0.2)
    acc = float(np.mean(a[sel])) / G
    mu = (acc + 0.05) / (0.6 + 0.33 * acc)
    print(f"{Path(log.meta['source']).name} {tune['theta_helix']}/{tune['pretension']}: "
          + " ".join(f"{s:+.2f}" for s in slips)
          + f"; tread {np.interp(grid[i] + 1.0, grid, u):.2f} m/s; accel {acc:.2f} g, mu {mu:.2f}")
