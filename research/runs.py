"""The nine logged runs and their simulations with a setup (shared by the research scripts).

``python research/runs.py SETUP.toml [override ...]`` prints the per-tune table of the
calibration (bins, held, t300, launch: model - logs) and the first second of one run per
tune.
"""
import sys
from pathlib import Path

import numpy as np

import cvtlab
from cvtlab.io.logs import calibration_logs
from cvtlab.metrics import ratio_bin_keys
from cvtlab.tuning.calibrate import tune_label, tune_overrides
from cvtlab.tuning.residuals import LoggedRun, metrics_of, tune_groups, tune_means

FOLDER = Path(cvtlab.__file__).parent / "examples" / "logs" / "terps-2024"
LOGS = calibration_logs(FOLDER)


def load(path, overrides=()):
    return cvtlab.load_setup(path, overrides=list(overrides)) if path else cvtlab.example(
        "baja-gx9-ch440", list(overrides))


def runs_for(setup):
    return [LoggedRun(log, Path(log.meta["source"]).name, tune_overrides(t, setup),
                      tune_label(t)) for log, t in LOGS]


def table(setup_path, extra=(), model_options=None):
    base = load(setup_path, extra)
    runs = runs_for(base)
    sims, logm, simm = [], [], []
    for run in runs:
        trial = load(setup_path, [*extra, *run.overrides])
        dur = float(np.nanmax(run.log["time_s"]))
        sim = cvtlab.simulate(trial, "launch", duration=dur, model_options=model_options)
        sims.append(sim)
        logm.append(metrics_of(run.log, trial))
        simm.append(metrics_of(sim, trial))
    groups = tune_groups(runs)
    lm, sm = tune_means(logm, groups), tune_means(simm, groups)
    lines = []
    for label in groups:
        b = [(sm[label][k] if sm[label][k] is not None else np.nan) - lm[label][k]
             for k in ratio_bin_keys()]
        h = (sm[label]["held_shift_1_3_speed_rpm"], lm[label]["held_shift_1_3_speed_rpm"])
        t3 = (sm[label]["time_to_300_wheel_rpm_from_move_s"],
              lm[label]["time_to_300_wheel_rpm_from_move_s"])
        la = (sm[label]["launch_speed_rpm"], lm[label]["launch_speed_rpm"])
        lines.append(f"{label}: bins {' '.join(f'{x:+.0f}' for x in b)}; held {h[0]:.0f} vs "
                     f"{h[1]:.0f}; t300 {t3[0]:.2f} vs {t3[1]:.2f}; launch {la[0]:.0f} vs "
                     f"{la[1]:.0f}")
    return lines, runs, sims


def first_second(run, sim, step=0.04, end=1.2):
    t, tl = sim["time_s"], run.log["time_s"]
    print(f"-- {run.label} ({run.tune})")
    for tt in np.arange(0.0, end, step):
        i, j = np.searchsorted(t, tt), np.searchsorted(tl, tt)
        el, wl = run.log["engine_speed_rpm"][j], run.log["wheel_speed_rpm"][j]
        em, wm = sim["engine_speed_rpm"][i], sim["wheel_speed_rpm"][i]
        rl = el / (wl * 8.32) if wl > 20 else np.nan
        rm = em / (wm * 8.32) if wm > 20 else np.nan
        extra = ""
        if "tire_slip_speed_mps" in sim.columns:
            extra = f" tyre slip {sim['tire_slip_speed_mps'][i]:5.2f} m/s"
        print(f"t {tt:4.2f}  log {el:5.0f} rpm axle {wl:5.1f} ratio {rl:5.2f} | model {em:5.0f} "
              f"axle {wm:5.1f} ratio {rm:5.2f} belt {'L' if sim['belt_locked'][i] else 'S'}"
              f"{extra}")


if __name__ == "__main__":
    path = sys.argv[1] if len(sys.argv) > 1 and sys.argv[1] != "-" else None
    lines, runs, sims = table(path, sys.argv[2:])
    print("\n".join(lines))
    for k in (0, 4 + 2):
        first_second(runs[k], sims[k])
