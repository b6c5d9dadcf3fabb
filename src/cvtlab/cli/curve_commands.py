"""``cvtlab shift-curve``, ``compare`` and ``gearbox``: the quasi-static commands. Public API
only; no physics."""

from __future__ import annotations

import json

from cvtlab.atomic import check_output
from cvtlab.cli.common import compare_runs, load, load_options
from cvtlab.cli.options import add_load_options, add_set
from cvtlab.cli.terminal import console, escape, new_table
from cvtlab.conditions import condition, optional_condition
from cvtlab.errors import SetupError


def _points(result) -> list[dict]:
    names = result.column_names
    out = []
    for row in zip(*(result[n] for n in names), strict=True):
        out.append({n: (v.item() if hasattr(v, "item") else v) for n, v in zip(names, row,
                                                                               strict=True)})
    return out


def run_shift_curve(args) -> int:
    from cvtlab.api import force_map, shift_curve

    setup = load(args.setup, args.overrides, args.catalogues)
    options = load_options(args)
    for path, option in ((args.plot, "--plot"), (args.force_map, "--force-map"),
                         (args.belt_plot, "--belt-plot")):
        check_output(path, (".png", ".html"), option)
    check_output(args.csv, (".csv",), "--csv")
    curve = shift_curve(setup, **options)
    bands = None
    if args.bands:
        from cvtlab.api import prediction_bands

        bands = prediction_bands(setup, "shift_curve", **options)
    if args.csv:
        curve.to_csv(args.csv)
    if args.plot:
        curve.plot(args.plot)
    if args.force_map:
        from cvtlab.plotting.shift_curve import plot_force_map

        plot_force_map(force_map(setup, throttle=options["throttle"]), args.force_map)
    if args.belt_plot:
        from cvtlab.plotting.shift_curve import plot_belt

        plot_belt(curve, args.belt_plot)
    if args.json:
        from cvtlab.results import jsonable

        document = {"summary": jsonable(curve.summary), "meta": jsonable(curve.meta),
                    "points": jsonable(_points(curve))}
        if bands is not None:
            document["bands"] = {k: {"value": b.value, "standard_error": b.standard_error}
                                 for k, b in bands.items()}
        print(json.dumps(document, indent=1))
        return 0
    from cvtlab.cli.display import print_summary
    from cvtlab.summary_text import SHIFT_CURVE_GROUPS

    print_summary(console, f"shift curve of {setup.name or args.setup} ({options['mode']}, "
                  f"{options['direction']}shift)", curve.summary, SHIFT_CURVE_GROUPS, bands)
    for path in (args.csv, args.plot, args.force_map, args.belt_plot):
        if path:
            console.print(f"wrote {path}")
    return 0


COMPARE_METRICS = ("engagement_speed_rpm", "launch_speed_rpm", "shift_out_speed_rpm",
                   "shift_out_vehicle_speed_mps", "held_shift_speed_rpm",
                   "held_shift_spread_rpm", "shift_end_vehicle_speed_mps",
                   "top_vehicle_speed_mps", "top_speed_engine_rpm", "overrev_at_top_speed_rpm",
                   "power_band_share")


def _compare_curves(args, specs):
    from cvtlab.api import shift_curve

    options = load_options(args)
    curves, labels, rows = compare_runs(args, specs, lambda setup: shift_curve(setup, **options),
                                        COMPARE_METRICS)
    if args.plot:
        curves[0].plot(args.plot, overlays=curves[1:], labels=labels[1:],
                       title="compare: " + " vs ".join(labels))
    return rows, labels


def _difference(key: str, value) -> str:
    """A difference of two summary values in the key's unit, with its sign."""
    from cvtlab.summary_text import format_cell

    if ("share" in key) and value is not None:
        return f"{value * 100:+.0f} points"
    text = format_cell(key, value)
    return text if value is None or value < 0 or key.endswith("residual") else "+" + text


def run_compare(args) -> int:
    if len(args.setups) == 1 and not args.overrides_b:
        raise SetupError("compare needs two setups, or one setup and --set-b overrides",
                         file="command line", key="setups", value=args.setups)
    specs = list(args.setups) if len(args.setups) > 1 else args.setups * 2
    check_output(args.plot, (".png", ".html"), "--plot")
    if args.scenario:
        from cvtlab.cli.sim_commands import compare_scenario

        rows, labels = compare_scenario(args, specs)
    else:
        rows, labels = _compare_curves(args, specs)
    if args.json:
        from cvtlab.results import jsonable

        print(json.dumps({"setups": labels, "metrics": jsonable(rows)}, indent=1))
        return 0
    names = [chr(ord("A") + i) for i in range(len(labels))]
    for name, label in zip(names, labels, strict=True):
        console.print(f"[bold]{name}[/]: {escape(label)}")
    table = new_table(title="compare (differences against A)")
    table.add_column("metric")
    for name in names:
        table.add_column(name, justify="right")
    for name in names[1:]:
        table.add_column(f"{name} - A", justify="right")

    from cvtlab.summary_text import format_cell, label_of

    for row in rows:
        key = row["metric"]
        table.add_row(label_of(key), *(format_cell(key, v) for v in row["values"]),
                      *(_difference(key, d) for d in row["differences"]))
    console.print(table)
    if args.plot:
        console.print(f"wrote {args.plot}")
    return 0


def run_gearbox(args) -> int:
    from cvtlab.api import gearbox_comparison

    setup = load(args.setup, args.overrides, args.catalogues)
    ratios = None
    if args.ratios:
        try:
            ratios = [float(r) for r in args.ratios.split(",")]
        except ValueError:
            raise SetupError("expected comma-separated numbers, e.g. 3.9,2.4,1.5,0.9",
                             file="command line", key="--ratios", value=args.ratios) from None
    shift_speed = optional_condition("shift_speed", args.shift_speed, option="--shift-speed")
    shift_time = condition("shift_time", args.shift_time, option="--shift-time")
    duration = condition("duration", args.duration, option="--duration")
    check_output(args.plot, (".png", ".html"), "--plot")
    check_output(args.csv, (".csv",), "--csv")
    try:
        run, curve, comparison = gearbox_comparison(setup, ratios, shift_speed=shift_speed,
                                                    shift_time=shift_time, duration=duration)
    except SetupError as exc:
        if exc.key != "shift_speed" or args.shift_speed is None:
            raise
        raise SetupError(exc.detail, file="command line", key="--shift-speed",
                         value=args.shift_speed) from None
    if args.csv:
        run.to_csv(args.csv)
    if args.plot:
        run.plot(args.plot, curve=curve)
    if args.json:
        from cvtlab.results import jsonable

        print(json.dumps({"gearbox": jsonable(run.summary), "cvt": jsonable(curve.summary),
                          "comparison": jsonable(comparison)}, indent=1))
        return 0
    from cvtlab.cli.display import print_summary
    from cvtlab.summary_text import GEARBOX_GROUPS

    g = run.summary
    shown = {**comparison, "gearbox_launch_speed_rpm": g["launch_speed_rpm"],
             "gearbox_shift_speed_rpm": g["shift_speed_rpm"],
             "gearbox_time_to_10_mps_s": g["time_to_10_mps_s"]}
    print_summary(console, f"gearbox vs CVT on {setup.name or args.setup}", shown,
                  GEARBOX_GROUPS)
    for path in (args.csv, args.plot):
        if path:
            console.print(f"wrote {path}")
    return 0


def register(sub) -> None:
    """Add this module's commands to the ``cvtlab`` parser."""
    from cvtlab.cli.sim_commands import add_scenario_options

    p = sub.add_parser("shift-curve", help="quasi-static shift curve: engine rpm vs vehicle "
                                          "speed from the clutch hardware")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    add_set(p)
    add_load_options(p)
    p.add_argument("--csv", help="write the curve's points to this CSV file")
    p.add_argument("--plot", help="write the thesis-style plot (.png or .html)")
    p.add_argument("--force-map", help="write the clutch force map plot (.png or .html)")
    p.add_argument("--belt-plot", help="write belt tension / slip margin vs speed (.png/.html)")
    p.add_argument("--json", action="store_true", help="print summary and points as JSON")
    p.add_argument("--bands", action="store_true",
                   help="each metric with its band (1 standard error) from the setup's "
                        "calibration: 2n + 1 curves for n fitted parameters")
    p.set_defaults(func=run_shift_curve)

    p = sub.add_parser("compare", help="compare setups: overlaid shift curves and a table of "
                                       "metric differences")
    p.add_argument("setups", nargs="+", help="setup files or bundled example names; with one "
                                             "setup, --set-b makes the second")
    add_set(p)
    p.add_argument("--set-b", dest="overrides_b", action="append", default=[],
                   metavar="KEY=VALUE", help="override applied to the second (and later) setups")
    add_load_options(p)
    add_scenario_options(p, load_options=False)
    p.add_argument("--plot", help="write the overlaid shift curves, or with --scenario the "
                                  "overlaid runs (.png or .html)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    p.set_defaults(func=run_compare)

    p = sub.add_parser("gearbox", help="the same engine and vehicle with an N-speed gearbox, "
                                       "against the CVT (thesis section 2.1.2)")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    add_set(p)
    p.add_argument("--ratios", help="gear ratios, comma-separated, e.g. 3.9,2.4,1.5,0.9 "
                                    "(default: 4 gears spanning the CVT's range)")
    p.add_argument("--shift-speed", help='upshift engine speed, e.g. "3600 rpm"')
    p.add_argument("--shift-time", default="0.3 s", help='time with no drive per shift')
    p.add_argument("--duration", default="30 s", help="length of the acceleration run")
    p.add_argument("--csv", help="write the gearbox run to this CSV file")
    p.add_argument("--plot", help="write the gearbox-vs-CVT plot (.png or .html)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")
    p.set_defaults(func=run_gearbox)
