"""Quick experiments on what makes bin 1 (ratio 3.0-2.5): per-run log values against idle,
and the model's per-tune bin 1 under changes of the existing parameters.

``python research/candidates.py research/base.toml``
"""
import sys

from runs import load, runs_for, table  # noqa: F401

from cvtlab.metrics import ratio_bin_keys
from cvtlab.tuning.residuals import metrics_of

BIN1 = ratio_bin_keys()[0]
path = sys.argv[1]
base = load(path)
print("per-run log bin 1 / held 1-3 / launch, with idle:")
for run in runs_for(base):
    m = metrics_of(run.log, base)
    idle = [o for o in run.overrides if o.startswith("engine.idle_speed")][0]
    print(f"  {run.label} {run.tune:16s} {idle:28s} bin1 {m[BIN1]:5.0f} held "
          f"{m['held_shift_1_3_speed_rpm']:5.0f} launch {m['launch_speed_rpm']:5.0f} "
          f"move {m['move_time_s']:.2f} s")
cases = [[], ["belt.friction=0.6"], ["belt.friction=1.2"], ["primary.deadzone=2.4 mm"],
         ["primary.deadzone=2.65 mm"], ["primary.sheave_damping=4000 N*s/m"],
         ["primary.sheave_damping=16000 N*s/m"], ["engine.inertia=0.02 kg*m^2"],
         ["engine.inertia=0.045 kg*m^2"], ["vehicle.mass=400 lb"],
         ["driveline.inertia=0.3 kg*m^2"]]
for extra in cases:
    lines, _, _ = table(path, extra)
    print(" ".join(extra) or "base", "|", " || ".join(lines))
