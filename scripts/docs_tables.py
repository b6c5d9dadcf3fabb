"""The result tables of the documentation, computed from the code.

No result number is typed into the docs: a page holds a marker ``<!-- cvtlab:NAME -->`` and
the site build (``docs/hooks/cvtlab_docs.py``) replaces it with ``TABLES[NAME]()``, so each
table is what the code of the commit being built computes. Run it by hand to see them::

    python scripts/docs_tables.py              # every table
    python scripts/docs_tables.py launches     # one (names: python scripts/docs_tables.py -l)

Everything here goes through the public API (``cvtlab.example``, ``cvtlab.shift_curve``,
``cvtlab.simulate``, ``cvtlab.fixed_ratio``, ``cvtlab.run_metrics``) and the same helpers the
command line uses, so the numbers are the ones a user gets. The whole set takes a few
seconds.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import shlex
import sys
import tempfile
import tomllib
from functools import cache

INCH, MPH, FOOT = 0.0254, 0.44704, 0.3048


# ---- helpers ---------------------------------------------------------------------------

def _table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _rpm(value) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.0f} rpm"


def _s(value, digits=2) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.{digits}f} s"


def _speed(mps) -> str:
    return "—" if mps is None else f"{mps:.1f} m/s ({mps / MPH:.1f} mph)"


@cache
def _examples() -> tuple[str, ...]:
    import cvtlab

    return tuple(cvtlab.list_examples())


@cache
def _setup(name: str, *overrides: str):
    import cvtlab

    return cvtlab.example(name, overrides=list(overrides))


@cache
def _curve(name: str, *overrides: str, thrust_model: str | None = None):
    import cvtlab

    options = None if thrust_model is None else cvtlab.ModelOptions(thrust_model=thrust_model)
    return cvtlab.shift_curve(_setup(name, *overrides), model_options=options)


@cache
def _launch(name: str, *overrides: str, duration: str = "30 s"):
    import cvtlab

    return cvtlab.simulate(_setup(name, *overrides), "launch", duration=duration)


# ---- the bundled examples ----------------------------------------------------------------

def examples() -> str:
    """What ``cvtlab check`` says about each bundled example."""
    from cvtlab.cli.commands import check_summary

    rows = []
    for name in _examples():
        s = check_summary(_setup(name))
        rows.append((f"`{name}`", f"{s['low_ratio']:.3f} → {s['high_ratio']:.3f}",
                     f"{s['center_distance_in']:.3f} in", f"{s['belt_pitch_length_in']:.3f} in",
                     f"{s['power_peak_hp']:.2f} hp at {s['power_peak_speed_rpm']:.0f} rpm",
                     f"{s['power_band_low_rpm']:.0f}–{s['power_band_high_rpm']:.0f} rpm"))
    return _table(("example", "ratio range", "centre distance", "belt pitch length",
                   "power peak (torque scale applied)", "power band (≥ 95 % of peak)"), rows)


def shift_curves() -> str:
    """``cvtlab.shift_curve`` of each example: full throttle, upshift, the setup's load."""
    rows = []
    for name in _examples():
        s = _curve(name).summary
        governor = s.get("held_shift_on_governor_s") or 0.0
        held = _rpm(s["held_shift_speed_rpm"])
        if governor > 0:
            held += f" (then {governor:.1f} s on the governor)"
        rows.append((f"`{name}`", _rpm(s["engagement_speed_rpm"]), _rpm(s["launch_speed_rpm"]),
                     f"{_rpm(s['shift_out_speed_rpm'])} at "
                     f"{s['shift_out_vehicle_speed_mps']:.1f} m/s", held,
                     f"{_speed(s['top_vehicle_speed_mps'])} at "
                     f"{s['top_speed_engine_rpm']:.0f} rpm"))
    return _table(("example", "engages", "launch (slip)", "shift-out", "held shift",
                   "top speed"), rows)


def launches() -> str:
    """A 30 s full-throttle launch and a 500 ft drag race of each example."""
    import cvtlab

    rows = []
    for name in _examples():
        run = _launch(name)
        s = run.summary
        drag = cvtlab.simulate(_setup(name), "drag", distance="500 ft").summary
        rows.append((f"`{name}`", _rpm(s["engagement_speed_rpm"]), _s(s["lock_up_time_s"]),
                     _rpm(s["held_shift_speed_rpm"]), _s(s.get("time_to_10_mps_s")),
                     f"{s['distance_at_10_s_m']:.1f} m",
                     f"{drag['elapsed_time_s']:.2f} s, {drag['trap_speed_mps'] / MPH:.1f} mph",
                     f"{s['slip_energy_j']:.0f} J", f"{s['energy_balance_residual']:.1e}"))
    return _table(("example", "engages", "belt locks", "held shift", "0–10 m/s",
                   "distance at 10 s", "500 ft", "slip energy", "energy residual"), rows)


def belt_closures() -> str:
    """The quasi-static shift curve of each example with the two belt closures."""
    rows = []
    for name in _examples():
        for closure in ("uniform", "creep"):
            s = _curve(name, thrust_model=closure).summary
            held = s["held_shift_speed_rpm"]
            rows.append((f"`{name}`", f"`{closure}`",
                         "— (the shift happens on the governor)" if held is None else _rpm(held),
                         f"{_speed(s['top_vehicle_speed_mps'])} at ratio "
                         f"{s['ratio_at_top_speed']:.3f}"))
    return _table(("example", "belt closure", "held shift", "top speed"), rows)


# ---- the thesis ---------------------------------------------------------------------------

def thesis_fixed_ratio() -> str:
    """The thesis's three fixed-ratio models as ``cvtlab demo`` runs them."""
    import cvtlab

    setup = _setup("thesis-arctic-cat-2004")
    low = cvtlab.fixed_ratio(setup, "low", torque="100 lbf*ft", equilibrium_speed="153 rpm",
                             include_vehicle=False)
    damping = low.meta["driven_damping_n_m_s_per_rad"]
    rows = []
    for ratio in ("low", "mid", "high"):
        run = low if ratio == "low" else cvtlab.fixed_ratio(
            setup, ratio, torque="100 lbf*ft", driven_damping=damping, include_vehicle=False)
        s = run.summary
        rows.append((ratio, f"{s['ratio']:.3f}", f"{s['equilibrium_driver_speed_rpm']:.2f} rpm",
                     f"{s['equilibrium_driven_speed_rpm']:.2f} rpm",
                     f"{s['torque_multiplication']:.3f}", f"{s['time_constant_s'] * 1e3:.2f} ms",
                     f"{s['energy_balance_residual']:.1e}"))
    return _table(("model", "ratio", "driver at equilibrium", "driven at equilibrium",
                   "torque x (at the end of the run)", "time constant", "energy residual"),
                  rows)


# ---- validation ---------------------------------------------------------------------------

def case_1() -> str:
    """The thesis's sample calculations, with units."""
    from cvtlab import equations as eq

    rows = [
        ("eq 10, HP = T V", "1 lbf·ft at 1 rpm", "1/33,000 hp = 3.03e-5 hp",
         f"{eq.power('1 lbf*ft', '1 rpm').to('hp').magnitude:.5e} hp"),
        ("eq 12, I = k m R²", "k = 0.5, 1 lb, 1 in", "0.5 lb·in²",
         f"{eq.moment_of_inertia(0.5, '1 lb', '1 in').to('lb*in^2').magnitude:g} lb·in²"),
        ("eq 13, SF = T SR 12 / (2 r tan α)", "1 lbf·ft, SR 1, r = 1 in, 45°", "6 lbf",
         f"{eq.secondary_side_force('1 lbf*ft', 1, '1 in', '45 deg').to('lbf').magnitude:.4f}"
         " lbf"),
        ("eq 15, Fpt = Rs (lf − li)", "60 lbf/in, 3 in free, 1.875 in installed", "—",
         f"{eq.spring_pretension('60 lbf/in', '3 in', '1.875 in').to('lbf').magnitude:.2f} lbf"),
        ("eq 16, η = driven / driver", "50 hp of 100 hp", "0.5",
         f"{float(eq.efficiency('50 hp', '100 hp')):g}"),
    ]
    return _table(("equation", "inputs", "printed", "cvtlab"), rows)


def case_2() -> str:
    """The belt geometry case, with the exact open-belt formulas."""
    from cvtlab import geometry as g

    L, beta, rp0, rs0 = 0.953262, 0.200712864, 0.0362077, 0.1016
    deadzone, travel, cord = 2.4892e-3, 19.05e-3, 2.54e-3
    C = g.center_distance(L, rp0, rs0)
    rp1 = g.radius_from_travel(travel, rp0, beta, deadzone=deadzone, direction=1.0)
    rs1 = g.secondary_radius(L, C, rp1)
    wraps0 = [math.degrees(w) for w in g.wrap_angles(rp0, rs0, C)]
    wraps1 = [math.degrees(w) for w in g.wrap_angles(rp1, rs1, C)]
    cord_low = g.ratio_from_radii(g.pitch_radius(rp0, cord), g.pitch_radius(rs0, cord))
    cord_high = g.ratio_from_radii(g.pitch_radius(rp1, cord), g.pitch_radius(rs1, cord))
    rows = [
        ("centre distance", "0.251617 m (9.906 in)", f"{C:.7f} m ({C / INCH:.3f} in)"),
        ("r_p, r_s at full travel", "0.076907 m, 0.066196 m", f"{rp1:.7f} m, {rs1:.7f} m"),
        ("geometric ratio", "2.806 → 0.8607",
         f"{g.ratio_from_radii(rp0, rs0):.4f} → {g.ratio_from_radii(rp1, rs1):.4f}"),
        ("ratio at the cord line", "2.942 → 0.8560", f"{cord_low:.4f} → {cord_high:.4f}"),
        ("wraps at s = 0", "149.87° / 210.13°", f"{wraps0[0]:.3f}° / {wraps0[1]:.3f}°"),
        ("wraps at full travel", "184.88° / 175.12°", f"{wraps1[0]:.3f}° / {wraps1[1]:.3f}°"),
    ]
    # the small-angle formula L = 2C + pi (rp + rs) + sign (rs - rp)^2 / C, solved for C
    for sign, label in ((1.0, "small-angle formula, centre distance error"),
                        (-1.0, "the same with the sign of its last term flipped")):
        B = L - math.pi * (rp0 + rs0)
        small = (B + math.sqrt(B * B - sign * 8 * (rs0 - rp0) ** 2)) / 4
        rows.append((label, "~6.6 % high" if sign > 0 else "—",
                     f"{100 * (small / C - 1):+.3f} %"))
    return _table(("quantity", "reference", "cvtlab"), rows)


def case_3() -> str:
    """The GX9 side force (thesis eq 13 with the Baja numbers)."""
    from cvtlab import equations as eq

    force = eq.secondary_side_force("25.4 N*m", 3.9, "46.04 mm", "33 deg").to("lbf").magnitude
    return _table(("inputs", "reference", "cvtlab"),
                  [("25.4 N·m, ratio 3.9, ramp radius 46.04 mm, 33°", "372 lbf",
                    f"{force:.2f} lbf")])


def case_4() -> str:
    """One 2 deg helix step on the quasi-static shift curve."""
    cases = [("`baja-gx9-ch440`", "baja-gx9-ch440", (), 38),
             ("`thesis-arctic-cat-2004` with 70 g weights", "thesis-arctic-cat-2004",
              ("primary.flyweight_mass=70 g",), 46)]
    rows = []
    for label, name, extra, angle in cases:
        base = _curve(name, *extra, f"secondary.helix_angle={angle} deg").summary
        lower = _curve(name, *extra, f"secondary.helix_angle={angle - 2} deg").summary
        rows.append((label, f"{angle}° → {angle - 2}°",
                     f"{lower['held_shift_speed_rpm'] - base['held_shift_speed_rpm']:+.0f} rpm",
                     f"{lower['shift_out_speed_rpm'] - base['shift_out_speed_rpm']:+.0f} rpm"))
    return _table(("setup", "helix", "held shift speed", "shift-out speed"), rows)


# ---- calibration --------------------------------------------------------------------------

@cache
def _calibration_record() -> dict:
    from cvtlab.examples import example_path

    with example_path("baja-gx9-ch440").open("rb") as handle:
        return tomllib.load(handle).get("calibration", {})


def calibration_record() -> str:
    """The fitted parameters of ``baja-gx9-ch440.toml``: value, error, status, meaning."""
    from cvtlab.tuning.parameters import parameter

    record = _calibration_record()
    rows = []
    for item in record.get("fitted", []):
        key, text = item.split(" = ", 1)
        value, _, status = text.rpartition(" (")
        rows.append((f"`{key}`", value, status.rstrip(")"), parameter(key).meaning))
    text = _table(("parameter", "fitted ± standard error", "status", "what it is"), rows)
    logs = ", ".join(f"`{log}`" for log in record.get("logs", []))
    note = f" {record['note']}." if record.get("note") else ""
    return f"{text}\n\nFitted on {logs} (recorded {record.get('date', '?')}).{note}"


@cache
def _per_tune():
    """Per tune: (label, runs, model means, log means) of the shipped setup on the logs."""
    import numpy as np

    import cvtlab
    from cvtlab.examples import example_logs
    from cvtlab.io.logs import calibration_logs
    from cvtlab.tuning.calibrate import tune_label, tune_overrides
    from cvtlab.tuning.residuals import LoggedRun, metrics_of, tune_groups, tune_means

    setup = _setup("baja-gx9-ch440")
    runs, model = [], []
    for log, row in calibration_logs(example_logs()):
        overrides = tune_overrides(row, setup)
        tuned = cvtlab.example("baja-gx9-ch440", overrides)
        sim = cvtlab.simulate(tuned, "launch", duration=float(np.nanmax(log["time_s"])))
        runs.append(LoggedRun(log, row["logfile"], overrides, tune_label(row)))
        model.append(metrics_of(sim, setup))
    measured = [metrics_of(r.log, setup) for r in runs]
    groups = tune_groups(runs)
    return (groups, tune_means(model, groups), tune_means(measured, groups),
            [(r.label, m, s) for r, m, s in zip(runs, measured, model, strict=True)])


def _signed(value) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:+.0f}"


def calibration_fit() -> str:
    """The fit-set table of issue 10, re-measured: per tune, model minus logs."""
    from cvtlab.metrics import ratio_bin_keys

    groups, model, logs, _ = _per_tune()
    rows = []
    for tune in groups:
        m, g = model[tune], logs[tune]
        bins = " ".join(_signed(m[k] - g[k]) for k in ratio_bin_keys())
        rows.append((f"{tune} ({len(groups[tune])} runs)", bins,
                     f"{m['held_shift_1_3_speed_rpm']:.0f} vs {g['held_shift_1_3_speed_rpm']:.0f}",
                     f"{m['time_to_300_wheel_rpm_from_move_s']:.2f} vs "
                     f"{g['time_to_300_wheel_rpm_from_move_s']:.2f} s",
                     f"{m['launch_speed_rpm']:.0f} vs {g['launch_speed_rpm']:.0f}"))
    return _table(("tune", "bins 3.0 → 0.9, model − logs (rpm)", "held, ratio 1–3 (rpm)",
                   "t300 from first movement", "launch (rpm)"), rows)


def calibration_runs() -> str:
    """Each bundled log against the shipped setup run with that log's own tune and idle."""
    _, _, _, runs = _per_tune()

    def pair(sim, meas, key, form):
        a, b = sim.get(key), meas.get(key)
        if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
            return "—"
        return f"{form.format(a)} / {form.format(b)}"

    rows = [(f"`{name}`", pair(sim, meas, "held_shift_1_3_speed_rpm", "{:.0f}"),
             pair(sim, meas, "time_to_300_wheel_rpm_from_move_s", "{:.2f}"),
             pair(sim, meas, "launch_speed_rpm", "{:.0f}")) for name, meas, sim in runs]
    return _table(("log", "held 1–3, model / log (rpm)", "t300 from move, model / log (s)",
                   "launch, model / log (rpm)"), rows)


PREDICTED_TUNES = (("28° helix, hole 6, idle 2055 rpm", 28, 6, 2055),
                   ("38° helix, hole 4, idle 2100 rpm", 38, 4, 2100))


def tune_predictions() -> str:
    """Two tunes that are not in the logs, with their bands from the calibration."""
    import cvtlab
    from cvtlab.metrics import ratio_bin_keys

    rows = []
    for label, helix, hole, idle in PREDICTED_TUNES:
        tuned = cvtlab.example("baja-gx9-ch440", [f"secondary.helix_angle={helix} deg",
                                                  f"secondary.torsion_preload_hole={hole}",
                                                  f"engine.idle_speed={idle} rpm"])
        bands = cvtlab.prediction_bands(tuned, "launch", duration="6 s")

        def show(key, digits=0, bands=bands):
            band = bands.get(key)
            if band is None:
                return "—"
            return f"{band.value:.{digits}f} ± {band.standard_error:.{digits}f}"

        rows.append((label, show("held_shift_1_3_speed_rpm"),
                     show("time_to_300_wheel_rpm_from_move_s", 2),
                     " / ".join(show(k) for k in ratio_bin_keys())))
    return _table(("tune (6 s launch)", "held, ratio 1–3 (rpm)", "t300 from move (s)",
                   "bins 3.0 → 0.9 (rpm)"), rows)


# ---- the logbook session --------------------------------------------------------------------

LOGBOOK_SESSION = [
    "cvtlab example-logs -o logs",
    'cvtlab log add baja-gx9-ch440 --run logs/8-6-24-tune1-2.log logs/8-6-24-tune1-3.log '
    '--note "tune 1: 38 deg helix, hole 6" --when 2024-08-06 --place "College Park" '
    '--altitude "150 ft" --air-temperature "29 degC" --surface "packed dirt" --tag tune1',
    'cvtlab log add baja-gx9-ch440 --set "secondary.helix_angle=28 deg" '
    '--set "secondary.torsion_preload=12 deg" --run logs/8-6-24-tune4-2.log '
    'logs/8-6-24-tune4-3.log --note "tune 4: 28 deg helix, hole 4" --when "2024-08-06 15:10" '
    '--place "College Park" --altitude "150 ft" --air-temperature "32 degC" '
    '--surface "packed dirt" --tag tune4',
    "cvtlab log list",
    "cvtlab log diff 1 2",
    "cvtlab log export 2 -o tune4",
]


def _wrapped(command: str, width: int = 88) -> str:
    """A long command as shell lines continued with a backslash (an option stays on the
    line of its value)."""
    words = [shlex.quote(word) for word in shlex.split(command)]
    groups = []
    for word in words:
        if groups and groups[-1].startswith("-") and " " not in groups[-1] \
                and not word.startswith("-"):
            groups[-1] += " " + word
        else:
            groups.append(word)
    lines, line = [], "$"
    for group in groups:
        if len(line) + 1 + len(group) > width and line.strip() != "$":
            lines.append(line + " \\")
            line = "     "
        line += " " + group
    lines.append(line)
    return "\n".join(lines)


def logbook_session() -> str:
    """The logbook session run in a scratch folder, as a console transcript."""
    from cvtlab.cli.main import main

    old_cwd, old_env = os.getcwd(), dict(os.environ)
    out = []
    with tempfile.TemporaryDirectory() as scratch:
        os.chdir(scratch)
        os.environ.update(XDG_DATA_HOME=os.path.join(scratch, "data"), COLUMNS="100",
                          NO_COLOR="1")
        try:
            for command in LOGBOOK_SESSION:
                buffer = io.StringIO()
                with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
                    code = main(shlex.split(command)[1:])
                if code != 0:
                    raise RuntimeError(f"{command!r} exited {code}:\n{buffer.getvalue()}")
                text = buffer.getvalue().replace(os.path.join(scratch, "data"),
                                                 "~/.local/share")
                text = "\n".join(line.rstrip() for line in text.splitlines())
                out += [_wrapped(command), text, ""]
        finally:
            os.chdir(old_cwd)
            os.environ.clear()
            os.environ.update(old_env)
    return "```console\n" + "\n".join(out).rstrip() + "\n```"


TABLES = {
    "examples": examples, "shift-curves": shift_curves, "launches": launches,
    "belt-closures": belt_closures, "thesis-fixed-ratio": thesis_fixed_ratio,
    "case-1": case_1, "case-2": case_2, "case-3": case_3, "case-4": case_4,
    "calibration-record": calibration_record, "calibration-fit": calibration_fit,
    "calibration-runs": calibration_runs, "tune-predictions": tune_predictions,
    "logbook-session": logbook_session,
}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["-l"]:
        print("\n".join(TABLES))
        return 0
    for name in argv or TABLES:
        if name not in TABLES:
            print(f"unknown table {name!r}; known: {', '.join(TABLES)}", file=sys.stderr)
            return 2
        print(f"<!-- {name} -->\n{TABLES[name]()}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
