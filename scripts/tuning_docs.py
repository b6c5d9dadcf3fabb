"""Regenerate docs/tuning.md and docs/procedure.md from real runs of the commands.

    python scripts/tuning_docs.py

Each block is the command as shown and its output as printed (COLUMNS=150, in a scratch
folder), so the docs never drift from what cvtlab does.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(command: str, folder: Path) -> str:
    env = {**os.environ, "COLUMNS": "150", "NO_COLOR": "1", "TERM": "dumb"}
    done = subprocess.run(shlex.split(command), cwd=folder, env=env, capture_output=True,
                          text=True, check=False)
    text = (done.stdout + done.stderr).rstrip()
    return f"```console\n$ {command}\n{text}\n```\n"


TUNING = [
    ("## `cvtlab tune`: from targets to a tune\n\nEngagement at 2600 rpm and the held shift "
     "at 3100 rpm on the Baja car, the spring from the Gaged GX9 catalogue (black, orange, "
     "purple), the flyweights in half grams, the pretension in 0.03 in shims. The "
     "continuous solve runs on the quasi-static batch, the snapped tunes are built as "
     "setups and run in full (a 10 s time-domain launch gives t300 and the held shift in "
     "time), ranked: tunes meeting every target first, by the size of the change.",
     'cvtlab tune baja-gx9-ch440 --target "engagement=2600 rpm" --target '
     '"held_shift=3100 rpm" --parts gx9 -o baja-tuned.toml'),
    ("When no tune within the bounds meets a target, the command says which target and "
     "which bound holds it:",
     'cvtlab tune baja-gx9-ch440 --target "held_shift=3300 rpm" --vary '
     '"primary.flyweight_mass=125..150 g" --verify 1'),
    ("## `cvtlab sweep`: a grid or a Latin hypercube\n\nAny float-valued setup key is an "
     "axis (a model is built per value where the batch cannot vary it, so "
     "`engine.altitude` works once the field exists). Rows are keyed by setup hash; an "
     "interrupted sweep run again skips the rows in `sweep.csv.rows.jsonl`. `--workers N`, "
     "`--parallel` or `--scheduler ADDRESS` run the chunks on Dask.",
     'cvtlab sweep baja-gx9-ch440 --vary "secondary.helix_angle=24..42 deg step 2" --vary '
     '"primary.flyweight_mass=120..150 g step 5" -o sweep.csv --plot sweep.png'),
    ("## `cvtlab sensitivity`: per gram, per 2 deg, per hole, per spring step\n\nCentral "
     "differences of full runs (quasi-static curve, a 10 s launch, a 500 ft drag run), one "
     "tuner unit either side; the spring step is the median step of the catalogue family. "
     "The bands recompute the table per calibrated parameter either side (`--no-bands` "
     "runs it once; `--quasi-static` leaves out the time-domain columns).",
     "cvtlab sensitivity baja-gx9-ch440 --parts gx9"),
    ("## `cvtlab advise`: what is wrong and what to change\n\nOn the thesis sled as bundled "
     "(its simulated launch; `--log RUN.log` reads a logged one):",
     "cvtlab advise thesis-arctic-cat-2004"),
    ("## The thesis sled: a tune cvtlab proposes\n\nAs bundled, the thesis's 2004 Arctic Cat "
     "holds 7246 rpm across the shift against its 6534 rpm power peak, slips to 14 mph and "
     "spends 20 % of 0..top speed in its power band, against 51 % for a four-speed gearbox "
     "(`cvtlab gearbox thesis-arctic-cat-2004`). The advice above says the flyweights alone "
     "cannot bring the shift down within their range and that the helix must help; so the "
     "driving clutch and the helix are varied:",
     'cvtlab tune thesis-arctic-cat-2004 --target "held_shift=6534 rpm +- 50 rpm" --target '
     '"engagement=3000 rpm +- 100 rpm" --vary "primary.flyweight_mass=40..110 g" --vary '
     'primary.spring_rate --vary primary.spring_installed_length --vary '
     '"secondary.helix_angle=40..56 deg" --verify 3 -o thesis-tuned.toml'),
    ("The chosen tune against the four-speed gearbox:", "cvtlab gearbox thesis-tuned.toml"),
    ("and its shift curve summary:", "cvtlab shift-curve thesis-tuned.toml"),
    ("The quasi-static figures are not the whole story. In the time domain the same tune "
     "slips its belt for much longer than the shift curve's lock-up says: the primary holds "
     "the belt at its capacity through the start of the shift while the engine sits below "
     "the held rpm, and the launch wastes several times the slip energy of the bundled tune "
     "(the curve's smallest slip margin stays positive, so the curve does not see it). Read "
     "the belt-lock time and the slip energy of its launch:",
     'cvtlab simulate thesis-tuned.toml --duration "10 s"'),
    ("Asking for the launch slip to end as well (`lock_up_time`, checked on the verifying "
     "time-domain runs) shows that no tune of these knobs does it on this sled: the target "
     "is reported as blocking. Take the proposed tune as the direction of the change (more "
     "flyweight, a stiffer and shorter spring, a steeper helix), not as a finished tune; "
     "measure the sled's flyweight and ramp (estimated in the example) before trusting the "
     "slip:",
     'cvtlab tune thesis-arctic-cat-2004 --target "held_shift=6534 rpm +- 50 rpm" --target '
     '"engagement=3000 rpm +- 100 rpm" --target "lock_up_time<=1.5 s" --vary '
     '"primary.flyweight_mass=40..110 g" --vary primary.spring_rate --vary '
     'primary.spring_installed_length --vary "secondary.helix_angle=40..56 deg" --verify 6 '
     '-o thesis-tuned-2.toml'),
]

HEAD = """# Tuning: from targets to a tune

Generated by `python scripts/tuning_docs.py` (every block below is a real run on this
commit). The same jobs are functions of the facade: `cvtlab.tune`, `cvtlab.sweep`,
`cvtlab.sensitivity`, `cvtlab.advise`, `cvtlab.procedure`.

Targets read `NAME=VALUE UNIT [+- TOL UNIT]`, `NAME<=VALUE UNIT` or `NAME>=VALUE UNIT`;
names: `engagement`, `shift_out`, `held_shift`, `spread`, `shift_end`, `shift_rise`
(quasi-static batch), `top_speed`, `overrev`, `power_band`, `lock_up`, `launch` (shift
curve), `t300` and `lock_up_time` (time-domain launch: 300 wheel rpm, the end of the
launch slip), `drag` (time-domain drag run, `--distance`). Varied
keys read `KEY` (a knob with its default range), `KEY=LOW..HIGH UNIT [step S]` or
`KEY=A,B,C UNIT`. Knobs: `primary.flyweight_mass` (per arm; a weight of the same shape),
`primary.spring_rate`, `primary.spring_installed_length` (shims: pretension, thesis eq 15),
`primary.spring_free_length`, `secondary.helix_angle`, `secondary.torsion_preload` (holes
of 24 deg, the GX9's; on a setup that gives its hole, `secondary.torsion_preload_hole`, the
knob is the hole itself, whole holes), `secondary.torsion_rate`, `secondary.spring_rate`.

Bands: with a calibrated setup whose `[calibration]` record carries the covariance
(`cvtlab calibrate`), each predicted metric of `tune` and each entry of `sensitivity`
carries its band (`cvtlab.tuning.bands`). Of the bundled examples the Baja car carries one
(its calibration on nine logged runs, docs/calibration.md), so its runs below show bands;
the thesis sled carries none.

"""


def main() -> None:
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        parts = [HEAD]
        for text, command in TUNING:
            parts.append(text + "\n\n" + run(command, folder) + "\n")
        (ROOT / "docs" / "tuning.md").write_text("".join(parts), encoding="utf-8")
        procedure = ["# The thesis's ten-step tuning procedure, run\n\n"
                     "Generated by `python scripts/tuning_docs.py`. The thesis (section 3.4) "
                     "lays out ten steps around its MSC Adams models and equations 10-16; "
                     "`cvtlab procedure SETUP` runs each one with the solver that now does "
                     "the job: the three ratio models from the belt and pulley stops (step "
                     "1), the torque curve (2), the fixed-ratio runs at the thesis's 100 "
                     "lbf*ft (3), eq 10 (4), the driving clutch against the power peak (5), "
                     "the pressure spring by eq 14/15 and a shim (6), eq 4 and 12 for the "
                     "flyweights (7), the flyweight what-if (8), the secondary's side force "
                     "by eq 13 and 2 deg of helix (9), eq 16 efficiency (10).\n\n",
                     run("cvtlab procedure thesis-arctic-cat-2004", folder),
                     "\nThen step 5's \"what to change\" is `cvtlab advise` and the change "
                     "itself `cvtlab tune` (docs/tuning.md).\n"]
        (ROOT / "docs" / "procedure.md").write_text("".join(procedure), encoding="utf-8")


if __name__ == "__main__":
    main()
