"""First second of each logged launch: engine, axle, ratio, and the logger's accelerometer."""
import csv
import sys
from pathlib import Path

import numpy as np

import cvtlab
from cvtlab.io.logs import calibration_logs

FOLDER = Path(cvtlab.__file__).parent / "examples" / "logs" / "terps-2024"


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


for log, tune in calibration_logs(FOLDER):
    name = Path(log.meta["source"]).name
    t0 = log.meta["time_zero"]
    r = raw(Path(log.meta["source"]), ["Interval", "AccelX", "AccelY", "RPM2", "RPM3", "Speed"])
    t = (r["Interval"] - t0) / 1e3
    print(f"== {name} helix {tune['theta_helix']} hole {tune['pretension']} idle {tune['idle']}")
    for k in range(0, 100, 4):
        tt = k * 0.01
        i = np.searchsorted(log["time_s"], tt)
        e, w = log["engine_speed_rpm"][i], log["wheel_speed_rpm"][i]
        sel = np.isfinite(r["AccelX"]) & (np.abs(t - tt) <= 0.03)
        ax = np.nanmean(r["AccelX"][sel]) if sel.any() else np.nan
        sel = np.isfinite(r["Speed"]) & (np.abs(t - tt) <= 0.1)
        sp = np.nanmean(r["Speed"][sel]) if sel.any() else np.nan
        ratio = e / (w * 8.32) if w > 20 else np.nan
        print(f"t={tt:4.2f} eng {e:6.0f} axle {w:6.1f} ratio {ratio:5.2f} ax {ax:5.2f} g "
              f"gps {sp:5.1f} mph")
    if len(sys.argv) > 1:
        break
