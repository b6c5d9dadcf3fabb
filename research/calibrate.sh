#!/bin/sh
# The joint calibration of research/calibrated.toml, from the shipped example (run from the
# repository root; ~7 min on one core). Three fits in a row: the misfit has several local
# minima (the hybrid model's mode changes, and bin 1's edge at ratio 3.0 sitting on the
# ramp's corner), and a single fit of all eleven parameters from the shipped values stops in
# a worse one (cost 63.8, bins 1 +104 / -104; research/README.md).
set -e
FIT="primary.deadzone,vehicle.rolling_resistance,engine.torque_scale,primary.sheave_damping,engine.governor_band,secondary.torsion_hole_pitch,primary.ramp[1].length,primary.ramp[2].angle"
PRIOR="secondary.torsion_hole_pitch=24 deg+-6 deg"
WORK=${TMPDIR:-/tmp}/cvtlab-tyre-calibration
mkdir -p "$WORK"
cvtlab example-logs -o "$WORK/logs"
# 1. rigid tyre, belt friction free (it was held at 0.9 on its bound)
cvtlab calibrate baja-gx9-ch440 "$WORK"/logs/*.log --fit "$FIT,belt.friction" \
  --set belt.friction=0.5 --prior "$PRIOR" --max-evaluations 200 -o "$WORK/step1.toml"
# 2. the traction-limited tyre at the peak the logs' accelerometer gives at the grab (0.95 on
#    a rear-driven car with 60 % of the weight on the rear and h / L = 1/3)
cvtlab calibrate "$WORK/step1.toml" "$WORK"/logs/*.log --fit "$FIT,belt.friction" \
  --set vehicle.tire_friction=0.95 --set vehicle.driven_load_share=0.6 \
  --set "vehicle.cg_height=20 in" --set "vehicle.wheelbase=60 in" --prior "$PRIOR" \
  --max-evaluations 250 -o "$WORK/step2.toml"
# 3. everything, with the tyre's peak and the helix button friction free
cvtlab calibrate "$WORK/step2.toml" "$WORK"/logs/*.log \
  --fit "$FIT,belt.friction,secondary.helix_friction,vehicle.tire_friction" \
  --set secondary.helix_friction=0.05 --prior "$PRIOR" --max-evaluations 300 \
  -o research/calibrated.toml --plot research/calibrated.png --json > research/calibrated.json
# the written file rounds each value to its error; bin 1 needs them as fitted
python research/unround.py research/calibrated.json research/calibrated.toml
python research/set_sources.py research/calibrated.toml
