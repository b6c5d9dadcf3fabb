"""Bin 1 and the other targets with a traction-limited tyre: a small scan of the tyre's
parameters on a calibrated setup (the rest held).

``python research/tyre_scan.py SETUP.toml``
"""
import sys

from runs import table

TYRE = ["vehicle.driven_load_share=0.6", "vehicle.cg_height=20 in", "vehicle.wheelbase=60 in"]
path = sys.argv[1] if len(sys.argv) > 1 and sys.argv[1] != "-" else None
for peak, slide in ((None, None), (0.68, 0.65), (0.6, 0.55), (0.8, 0.75), (0.9, 0.85),
                    (0.68, 0.5), (1.0, 1.0)):
    extra = [] if peak is None else [f"vehicle.tire_friction={peak}",
                                     f"vehicle.tire_slip_friction={slide}", *TYRE]
    lines, _, _ = table(path, extra)
    label = "rigid" if peak is None else f"mu {peak}/{slide}"
    print(label, "|", " || ".join(lines), flush=True)
