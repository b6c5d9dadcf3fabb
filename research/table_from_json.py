"""Per-tune table (model - logs) of a ``cvtlab calibrate --json`` output, from its per_tune
records: ``python research/table_from_json.py FIT.json``."""
import json
import sys

from cvtlab.metrics import ratio_bin_keys

data = json.load(open(sys.argv[1]))
for tune in data["summary"]["per_tune"]:
    def pair(key, tune=tune):
        return tune[f"simulated_{key}"], tune[f"measured_{key}"]
    bins = " ".join(f"{a - b:+.0f}" for a, b in (pair(k) for k in ratio_bin_keys()))
    held, t300, launch = (pair(k) for k in ("held_shift_1_3_speed_rpm",
                                            "time_to_300_wheel_rpm_from_move_s",
                                            "launch_speed_rpm"))
    print(f"{tune['tune']}: bins {bins}; held {held[0]:.0f} vs {held[1]:.0f}; t300 "
          f"{t300[0]:.2f} vs {t300[1]:.2f} s; launch {launch[0]:.0f} vs {launch[1]:.0f}")
print(f"cost {data['summary']['cost']:.1f}")
