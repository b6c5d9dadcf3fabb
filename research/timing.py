"""Warm 30 s launch wall time (median of 15), default path and optional overrides."""
import statistics
import sys
import time

import cvtlab

setup = cvtlab.example("baja-gx9-ch440", sys.argv[1:])
cvtlab.simulate(setup, "launch", duration=30.0)
walls = []
for _ in range(15):
    t = time.perf_counter()
    r = cvtlab.simulate(setup, "launch", duration=30.0)
    walls.append(time.perf_counter() - t)
print(f"{' '.join(sys.argv[1:]) or 'default'}: {statistics.median(walls) * 1e3:.1f} ms "
      f"(min {min(walls) * 1e3:.1f}), rhs {r.meta['rhs_evaluations']}, segments "
      f"{r.meta['segments']}")
