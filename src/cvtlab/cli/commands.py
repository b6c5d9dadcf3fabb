"""``cvtlab examples``, ``example``, ``check``, ``fixed-ratio`` and ``demo``.
They call the public API only; no physics."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from cvtlab.atomic import check_output
from cvtlab.cli.common import load
from cvtlab.cli.options import add_set
from cvtlab.cli.terminal import console, new_table
from cvtlab.conditions import optional_condition
from cvtlab.constants import HP, INCH, RPM
from cvtlab.errors import SetupError


def run_examples(args) -> int:
    from cvtlab.examples import list_examples

    table = new_table(title="bundled examples (cvtlab example NAME -o FILE)")
    table.add_column("name")
    table.add_column("description")
    for name, description in list_examples().items():
        table.add_row(name, description)
    console.print(table)
    return 0


def run_example(args) -> int:
    import re

    from cvtlab.atomic import check_output, copy_file, write_text
    from cvtlab.examples import example_path

    source = example_path(args.name)
    text = source.read_text(encoding="utf-8")
    data_files = re.findall(r'^torque_curve_file\s*=\s*"([^"]+)"', text, re.M)
    if not args.output:
        print(text, end="")
        if data_files:  # on stderr: the setup printed (or redirected) stays a setup
            print(f"note: this setup reads {', '.join(data_files)} beside it; "
                  f"`cvtlab example {args.name} -o FILE` writes it there too", file=sys.stderr)
        return 0
    target = Path(args.output)
    if target.is_dir():
        target = target / source.name
    check_output(target, (".toml",), "-o")
    for data_file in data_files:
        check_output(target.parent / data_file, None, "-o")
    for data_file in data_files:
        copy_file(source.parent / data_file, target.parent / data_file)
    write_text(target, text)
    console.print(f"wrote {target}" + "".join(f", {target.parent / f}" for f in data_files))
    return 0


def check_summary(setup) -> dict:
    """The numbers ``cvtlab check`` prints, SI converted to the units in the keys."""
    from cvtlab import geometry

    rr = setup.ratio_range
    distance = setup.layout.center_distance
    wraps = {}
    for end in ("low", "high"):
        primary = getattr(rr, f"{end}_primary_radius")
        secondary = getattr(rr, f"{end}_secondary_radius")
        wrap_p, wrap_s = geometry.wrap_angles(primary, secondary, distance)
        wraps[end] = (primary, secondary, math.degrees(wrap_p), math.degrees(wrap_s))
    engine = setup.engine
    peak_speed, peak_power = engine.power_peak()
    band_low, band_high = engine.power_band()
    top = engine.top_speed
    estimated = sorted(k for k, v in setup.annotations.items() if v.get("estimated"))
    estimated += [section for section in ("engine", "primary", "secondary", "belt", "layout",
                                          "driveline", "vehicle")
                  if getattr(setup, section).estimated]
    return {
        "setup": setup.name,
        "low_ratio": rr.low_ratio,
        "high_ratio": rr.high_ratio,
        "low_limited_by": rr.low_limited_by,
        "high_limited_by": rr.high_limited_by,
        "center_distance_in": distance / INCH,
        "belt_pitch_length_in": setup.belt.length / INCH,
        "low_primary_radius_in": wraps["low"][0] / INCH,
        "low_secondary_radius_in": wraps["low"][1] / INCH,
        "high_primary_radius_in": wraps["high"][0] / INCH,
        "high_secondary_radius_in": wraps["high"][1] / INCH,
        "low_wrap_primary_deg": wraps["low"][2],
        "low_wrap_secondary_deg": wraps["low"][3],
        "high_wrap_primary_deg": wraps["high"][2],
        "high_wrap_secondary_deg": wraps["high"][3],
        "belt_speed_at_governed_low_mps": top * wraps["low"][0],
        "belt_speed_at_governed_high_mps": top * wraps["high"][0],
        "governed_speed_rpm": top / RPM,
        "idle_speed_rpm": engine.idle_speed / RPM,
        "power_peak_speed_rpm": peak_speed / RPM,
        "power_peak_hp": peak_power / HP,
        "power_band_low_rpm": band_low / RPM,
        "power_band_high_rpm": band_high / RPM,
        "power_band_definition": "engine speeds with power >= 95 % of peak power",
        "estimated_values": estimated,
    }


def run_check(args) -> int:
    from cvtlab.model import build_model
    from cvtlab.results import jsonable
    from cvtlab.setup_checks import checks

    setup = load(args.setup, args.overrides, args.catalogues)
    build_model(setup)  # the solvers' own build: flyweight linkage, ramp, belt closure
    summary = check_summary(setup)
    found = checks(setup, launch=not args.no_launch)
    rows = [dict(zip(found.columns, values, strict=True))
            for values in zip(*found.columns.values(), strict=True)]
    if args.json:
        print(json.dumps({**summary, "checks": jsonable(rows)}, indent=2))
        return 0
    s = summary
    table = new_table(title=f"{setup.name or args.setup}: valid setup", show_header=False)
    table.add_column("what")
    table.add_column("value")
    rows = [
        ("ratio range", f"{s['low_ratio']:.3f} : 1 (low, {s['low_limited_by']} stop) -> "
                        f"{s['high_ratio']:.3f} : 1 (high, {s['high_limited_by']} stop)"),
        ("centre distance", f"{s['center_distance_in']:.3f} in"),
        ("belt pitch length", f"{s['belt_pitch_length_in']:.3f} in"),
        ("pitch radii, low", f"primary {s['low_primary_radius_in']:.3f} in, secondary "
                             f"{s['low_secondary_radius_in']:.3f} in"),
        ("pitch radii, high", f"primary {s['high_primary_radius_in']:.3f} in, secondary "
                              f"{s['high_secondary_radius_in']:.3f} in"),
        ("wrap angles, low", f"primary {s['low_wrap_primary_deg']:.1f} deg, secondary "
                             f"{s['low_wrap_secondary_deg']:.1f} deg"),
        ("wrap angles, high", f"primary {s['high_wrap_primary_deg']:.1f} deg, secondary "
                              f"{s['high_wrap_secondary_deg']:.1f} deg"),
        ("belt speed at governed speed", f"{s['belt_speed_at_governed_low_mps']:.1f} m/s (low) "
                                         f"-> {s['belt_speed_at_governed_high_mps']:.1f} m/s "
                                         f"(high) at {s['governed_speed_rpm']:.0f} rpm"),
        ("power peak", f"{s['power_peak_hp']:.2f} hp at {s['power_peak_speed_rpm']:.0f} rpm"),
        ("power band", f"{s['power_band_low_rpm']:.0f} - {s['power_band_high_rpm']:.0f} rpm "
                       "(power >= 95 % of peak)"),
        ("estimated values", ", ".join(s["estimated_values"]) or "none"),
    ]
    for row in rows:
        table.add_row(*row)
    console.print(table)
    _print_checks(found)
    return 0


def _print_checks(found) -> None:
    """The tuner's checks (:func:`cvtlab.checks`); one row per label, its units side by
    side (``67.5 lbf = 300.3 N``)."""
    table = new_table(title="before you buy: springs, over-rev, launch slip, air")
    for name in ("check", "value", "ok", "note"):
        table.add_column(name, justify="right" if name == "value" else "left",
                         overflow="fold")
    columns = found.columns
    grouped: dict = {}
    for label, value, unit, ok, note in zip(columns["label"], columns["value"],
                                            columns["unit"], columns["ok"], columns["note"],
                                            strict=True):
        row = grouped.setdefault(label, {"values": [], "ok": ok, "notes": []})
        row["values"].append("-" if value is None else f"{value:.4g} {unit}".strip())
        if note:
            row["notes"].append(note)
    for label, row in grouped.items():
        values = " = ".join(dict.fromkeys(row["values"]))
        table.add_row(label, values, {True: "yes", False: "NO"}.get(row["ok"], ""),
                      "; ".join(row["notes"]))
    console.print(table)


def run_fixed_ratio(args) -> int:
    from cvtlab.api import fixed_ratio

    setup = load(args.setup, args.overrides, args.catalogues)
    torque = optional_condition("torque", args.torque, option="--torque")
    duration = optional_condition("duration", args.duration, option="--duration")
    damping = optional_condition("driven_damping", args.driven_damping,
                                 option="--driven-damping")
    equilibrium = optional_condition("engine_speed", args.equilibrium_speed,
                                     option="--equilibrium-speed")
    if equilibrium is not None and damping is not None:
        raise SetupError("give --driven-damping or --equilibrium-speed, not both",
                         file="command line", key="--equilibrium-speed")
    if equilibrium is not None and torque is None:
        raise SetupError("an equilibrium speed needs a constant engine torque: add --torque, "
                         'e.g. --torque "100 lbf*ft"', file="command line",
                         key="--equilibrium-speed", value=args.equilibrium_speed)
    check_output(args.plot, (".png", ".html"), "--plot")
    check_output(args.csv, (".csv",), "--csv")
    try:
        result = fixed_ratio(setup, args.ratio, torque=torque, duration=duration,
                             driven_damping=damping or 0.0, equilibrium_speed=equilibrium,
                             include_vehicle=not args.no_vehicle)
    except SetupError as exc:
        if exc.key != "ratio":
            raise
        raise SetupError(exc.detail, file="command line", key="--ratio",
                         value=args.ratio) from None
    if args.csv:
        result.to_csv(args.csv)
    if args.plot:
        result.plot(args.plot)
    if args.json:
        print(result.to_json())
        return 0
    from cvtlab.cli.display import print_summary
    from cvtlab.summary_text import FIXED_RATIO_GROUPS

    print_summary(console, f"fixed ratio {result.meta.get('model', '')} on {setup.name}",
                  result.summary, FIXED_RATIO_GROUPS)
    for path in (args.csv, args.plot):
        if path:
            console.print(f"wrote {path}")
    return 0


def run_demo(args) -> int:
    from cvtlab.atomic import atomic_folder
    from cvtlab.examples import example

    setup = example(args.example)
    target = Path(args.output)
    # everything is written into a staging folder and moved into place at the end: a full
    # disk or an interrupt leaves the target as it was
    with atomic_folder(target, "-o") as staging:
        _write_demo(setup, staging)
    console.print(f"wrote {target}/ (check.json, fixed-ratio-*, shift-curve.*, force-map.png, "
                  "belt.png, launch.*)")
    return 0


def _write_demo(setup, folder: Path) -> None:
    from cvtlab.api import fixed_ratio
    from cvtlab.atomic import write_text

    summary = check_summary(setup)

    write_text(folder / "check.json", json.dumps(summary, indent=2) + "\n")
    console.print(f"[bold]{setup.name}[/]: ratio {summary['low_ratio']:.3f} -> "
                  f"{summary['high_ratio']:.3f}, power peak {summary['power_peak_hp']:.1f} hp "
                  f"at {summary['power_peak_speed_rpm']:.0f} rpm")
    thesis_torque = 100 * 1.3558179483314004  # 100 lbf*ft, thesis section 4.2.2
    for ratio in ("low", "mid", "high"):
        # The thesis's Adams runs: constant 100 lbf*ft, bare pulleys, a resistance
        # that settles the low model at 153 rpm (the same damper at every ratio).
        kwargs = dict(torque=thesis_torque, include_vehicle=False)
        if ratio == "low":
            low = fixed_ratio(setup, "low", equilibrium_speed=153 * RPM, **kwargs)
            damping = low.meta["driven_damping_n_m_s_per_rad"]
            result = low
        else:
            result = fixed_ratio(setup, ratio, driven_damping=damping, **kwargs)
        stem = folder / f"fixed-ratio-{ratio}"
        result.to_csv(stem.with_suffix(".csv"))
        result.plot(stem.with_suffix(".png"))
        result.to_json(stem.with_suffix(".json"), include_columns=False)
        s = result.summary
        console.print(f"fixed ratio {ratio:>4} ({s['ratio']:.3f}:1): driver "
                      f"{s['equilibrium_driver_speed_rpm']:.2f} rpm, driven "
                      f"{s['equilibrium_driven_speed_rpm']:.2f} rpm, torque x"
                      f"{s['torque_multiplication']:.3f}, time constant "
                      f"{s['time_constant_s'] * 1000:.2f} ms")
    from cvtlab.api import force_map, shift_curve
    from cvtlab.plotting.shift_curve import plot_belt, plot_force_map

    curve = shift_curve(setup)
    backshift = shift_curve(setup, direction="down")
    curve.to_csv(folder / "shift-curve.csv")
    curve.to_json(folder / "shift-curve.json", include_columns=False)
    curve.plot(folder / "shift-curve.png", overlays=[backshift], labels=["backshift"])
    curve.plot(folder / "shift-curve.html", overlays=[backshift], labels=["backshift"])
    plot_force_map(force_map(setup), folder / "force-map.png")
    plot_belt(curve, folder / "belt.png")
    s = curve.summary

    def rpm(key):
        return "—" if s[key] is None else f"{s[key]:.0f} rpm"

    console.print(f"shift curve: engages {rpm('engagement_speed_rpm')}, launches "
                  f"{rpm('launch_speed_rpm')}, shifts out {rpm('shift_out_speed_rpm')}, holds "
                  f"{rpm('held_shift_speed_rpm')}, top speed {s['top_vehicle_speed_mph']:.1f} "
                  f"mph at {rpm('top_speed_engine_rpm')}")
    from cvtlab.api import simulate
    from cvtlab.solvers.simulate import SolverOptions

    # the reference path, as every command runs it (never numba's import and first compile)
    launch = simulate(setup, "launch", solver_options=SolverOptions(compiled="reference"))
    launch.to_csv(folder / "launch.csv")
    launch.to_json(folder / "launch.json", include_columns=False)
    launch.plot(folder / "launch.png", shift_curve=curve)
    launch.plot(folder / "launch.html", shift_curve=curve)
    ls = launch.summary

    def value(key, scale=1.0, unit="rpm", digits=0):
        return "—" if ls.get(key) is None else f"{ls[key] * scale:.{digits}f} {unit}"

    console.print(f"30 s launch: engages {value('engagement_speed_rpm')}, belt locks at "
                  f"{value('lock_up_time_s', unit='s', digits=2)}, holds "
                  f"{value('held_shift_speed_rpm')}, 0-10 m/s in "
                  f"{value('time_to_10_mps_s', unit='s', digits=2)}, "
                  f"{value('distance_at_10_s_m', unit='m', digits=1)} in 10 s (energy balance "
                  f"{ls['energy_balance_residual']:.1e}, {ls['wall_time_s'] * 1e3:.0f} ms)")


def register(sub) -> None:
    """Add this module's commands to the ``cvtlab`` parser."""
    p = sub.add_parser("examples", help="list the bundled example setups")
    p.set_defaults(func=run_examples)

    p = sub.add_parser("example", help="write a bundled example setup to a file")
    p.add_argument("name")
    p.add_argument("-o", "--output", help="file to write (default: print to the terminal)")
    p.set_defaults(func=run_example)

    p = sub.add_parser("check", help="validate a setup; print its geometry and engine summary and "
                                     "the checks before buying (springs, over-rev, launch slip)")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    add_set(p)
    p.add_argument("--no-launch", action="store_true",
                   help="skip the launch run (its belt slip energy)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run_check)

    p = sub.add_parser("fixed-ratio", help="the thesis's fixed-ratio model: RPM vs time")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    add_set(p)
    p.add_argument("--ratio", default="low", help="low, mid (1:1), high or a number (default low)")
    p.add_argument("--torque", help='constant engine torque, e.g. "100 lbf*ft" '
                                    "(default: the setup's torque curve)")
    p.add_argument("--duration", help='run time, e.g. "2 s" (default: 8 time constants)')
    p.add_argument("--driven-damping", help='viscous resistance on the driven shaft, '
                                            'e.g. "135 N*m*s/rad"')
    p.add_argument("--equilibrium-speed", help='driver speed to settle at, e.g. "153 rpm": '
                                               "sets the driven damping (needs --torque)")
    p.add_argument("--no-vehicle", action="store_true",
                   help="pulleys only, as the thesis's Adams model (no vehicle inertia/road load)")
    p.add_argument("--csv", help="write the time series to this CSV file")
    p.add_argument("--plot", help="write the RPM-vs-time plot (.png or .html)")
    p.add_argument("--json", action="store_true", help="print summary and series as JSON")
    p.set_defaults(func=run_fixed_ratio)

    p = sub.add_parser("demo", help="run the main job on a bundled example into a folder")
    p.add_argument("-o", "--output", default="cvtlab-demo", help="folder (default cvtlab-demo)")
    p.add_argument("--example", default="thesis-arctic-cat-2004", help="bundled example")
    p.set_defaults(func=run_demo)
