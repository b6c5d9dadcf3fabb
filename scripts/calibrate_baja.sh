#!/bin/sh
# How the bundled baja-gx9-ch440 example is calibrated: nine logged launches of two tunes of
# the Terps Racing 2024 car (cvtlab example-logs), one set of physical parameters for both.
#
#   sh scripts/calibrate_baja.sh [OUT.toml]     (from the repository root, cvtlab installed)
#
# refits every calibrated parameter from the shipped values (about a minute) and writes the
# result (the torque curve stays a reference to its CSV when OUT's folder holds it); run on
# the shipped example it returns to the same point. The misfit has several
# local minima (the hybrid model's mode changes, and the first ratio bin's edge at 3.0 on the
# ramp's corner), so the shipped values were found by fits in stages, each from where the
# last stopped, starting from the calibration before the tyre and the belt friction were
# fitted:
#   1. rigid tyre, the eight parameters below without the last three, and belt.friction
#      (from 0.5: it had been held at 0.9 on its bound);
#   2. the traction-limited tyre at the peak the logs' accelerometer gives at the grab (0.95),
#      with the car's estimated weight split and c.g. (vehicle.driven_load_share 0.6,
#      cg_height 20 in, wheelbase 60 in; sources in the setup);
#   3. everything below, with secondary.helix_friction from 0.05;
#   4. everything below, with engine.governor_time_constant from 0.15 s (the governor's lag:
#      the 28 deg tune's overshoot at the start of its shift), then once more from there.
set -e
OUT=${1:-src/cvtlab/examples/baja-gx9-ch440.toml}
WORK=${TMPDIR:-/tmp}/cvtlab-baja-calibration
FIT="primary.deadzone,vehicle.rolling_resistance,engine.torque_scale,primary.sheave_damping"
FIT="$FIT,engine.governor_band,secondary.torsion_hole_pitch,primary.ramp[1].length"
FIT="$FIT,primary.ramp[2].angle,belt.friction,secondary.helix_friction,vehicle.tire_friction"
FIT="$FIT,engine.governor_time_constant"
rm -rf "$WORK" && mkdir -p "$WORK"
cvtlab example-logs -o "$WORK/logs" > /dev/null
cvtlab example baja-gx9-ch440 -o "$WORK/start.toml" > /dev/null
cvtlab calibrate "$WORK/start.toml" "$WORK"/logs/*.log --fit "$FIT" \
  --prior "secondary.torsion_hole_pitch=24 deg+-6 deg" --max-evaluations 150 \
  -o "$OUT" --plot "$WORK/calibrated.png"
