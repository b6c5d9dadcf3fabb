"""The first half second after the wheels move: engine rpm and CVT ratio at move + 0.3 s and
move + 0.5 s, logs against a model (rigid or with overrides), per run.

``python research/early_shift.py SETUP.toml|- [override ...]``
"""
import sys
from pathlib import Path

import numpy as np
from runs import LOGS, table

from cvtlab.metrics import moving_median


def early(run):
    t = np.asarray(run["time_s"], float)
    e = moving_median(np.asarray(run["engine_speed_rpm"], float), 5)
    w = moving_median(np.asarray(run["wheel_speed_rpm"], float), 5)
    i = np.flatnonzero(w > 20)[0]
    out = []
    for dt in (0.1, 0.3, 0.5, 0.7):
        j = np.searchsorted(t, t[i] + dt)
        out.append((e[j], e[j] / (w[j] * 8.32)))
    return out


path = sys.argv[1] if len(sys.argv) > 1 and sys.argv[1] != "-" else None
lines, runs, sims = table(path, sys.argv[2:])
print("\n".join(lines))
print("run: (engine rpm, ratio) at move + 0.1 / 0.3 / 0.5 / 0.7 s, log | model")
for (log, tune), sim in zip(LOGS, sims, strict=True):
    a, b = early(log), early(sim)
    print(f"{Path(log.meta['source']).name} {tune['theta_helix']}/{tune['pretension']}: "
          + " ".join(f"{e:.0f}/{r:.2f}" for e, r in a) + " | "
          + " ".join(f"{e:.0f}/{r:.2f}" for e, r in b))
