"""Which change moves bin 1 (ratio 3.0-2.5) of the two tunes apart without moving bins 2-7?

Model - logs per tune for the shipped example, then each change on its own. The target is
bin 1 38/6 down by ~100 rpm and 28/4 up by ~150 rpm.

``python research/bin1_sensitivity.py``
"""
from runs import table

CASES = [
    [],
    ["secondary.helix_friction=0.05"],
    ["primary.sheave_friction=20 lbf"],
    ["secondary.torsion_hole_zero=4.0"],
    ["secondary.torsion_hole_pitch=24 deg"],
    ["secondary.torque_share=0.4"],
    ["engine.inertia=0.045 kg*m^2"],
    ["primary.moving_sheave_mass=1 kg"],
    ["belt.friction=0.5"],
    ["vehicle.tire_friction=0.9", "vehicle.driven_load_share=0.6", "vehicle.cg_height=20 in",
     "vehicle.wheelbase=60 in"],
    ["vehicle.tire_friction=0.7", "vehicle.driven_load_share=1"],
]
for extra in CASES:
    lines, _, _ = table(None, extra)
    print(" ".join(extra) or "shipped", "|", " || ".join(lines), flush=True)
