"""``cvtlab tune``, ``sweep``, ``sensitivity``, ``advise`` and ``procedure``: from targets to a
tune. Public API only; no physics."""

from __future__ import annotations

import json
import shlex
import sys

import numpy as np

from cvtlab.atomic import check_output
from cvtlab.cli.common import load
from cvtlab.cli.options import add_log_options, add_set, positive_int
from cvtlab.cli.terminal import console, escape, new_table


def _dump(payload) -> None:
    from cvtlab.results import jsonable

    print(json.dumps(jsonable(payload), indent=1))


def _command_line(args) -> str:
    return "cvtlab " + " ".join(shlex.quote(a) for a in getattr(args, "argv", sys.argv[1:]))


def _dask_options(args) -> dict:
    from cvtlab.tuning.distributed import worker_count

    return {"workers": worker_count(args.workers, args.parallel), "scheduler": args.scheduler}


def run_tune(args) -> int:
    from cvtlab.api import tune
    from cvtlab.atomic import write_text
    from cvtlab.io.toml_writer import setup_to_toml
    from cvtlab.tuning.targets import METRICS

    setup = load(args.setup, args.overrides)
    check_output(args.output, (".toml",), "--output")
    check_output(args.plot, (".png", ".html"), "--plot")
    result = tune(setup, args.targets, vary=args.vary or None, parts=args.parts,
                  verify=args.verify, distance=args.distance, command=_command_line(args),
                  progress=not args.json)
    if args.output and result.setup is not None:
        write_text(args.output, setup_to_toml(result.setup))
    if args.plot and result.setup is not None:
        result.plot(args.plot)
    if args.json:
        _dump({"summary": result.summary, "candidates": [
            {"rank": c["rank"], "overrides": c["overrides"], "parts": c["parts"],
             "targets_met": c["targets_met"], "worst_miss": c["worst_miss"],
             "change": c["change"], "metrics": c["metrics"],
             "bands": {k: [b.value, b.standard_error] for k, b in c["bands"].items()}}
            for c in result.candidates]})
        return 0
    s = result.summary
    console.print(f"tune of {escape(setup.name or args.setup)}: "
                  + "; ".join(escape(t) for t in s["targets"]))
    console.print(f"varied {', '.join(s['varied'])} (bounds "
                  + "; ".join(f"{k} {lo}..{hi}" for k, (lo, hi) in s["bounds"].items()) + ")")
    console.print("snapped to: " + "; ".join(f"{k}: {v}" for k, v in s["snapped_to"].items()))
    table = new_table(title="ranked tunes (quasi-static metrics; t300 and 'time-domain held' "
                            "from a 10 s launch)")
    table.add_column("#", justify="right")
    shown = result.meta["shown_metrics"]
    for name in shown:
        table.add_column(HEADERS.get(name, name), justify="right")
    table.add_column("held in time", justify="right")
    table.add_column("targets", justify="right")
    table.add_column("change", justify="right")
    for c in result.candidates:
        cells = [str(c["rank"])]
        for name in shown:
            value = c["metrics"].get(name, np.nan)
            text = METRICS[name].text(value) if name in METRICS else f"{value:.4g}"
            if name in c["bands"]:
                text += f" ± {METRICS[name].text(c['bands'][name].standard_error)}"
            cells.append(text)
        cells.append(METRICS["held_shift_speed_rpm"].text(
            c["metrics"].get("time_domain_held_shift_speed_rpm", np.nan)))
        cells.append("met" if c["targets_met"] else f"miss {c['worst_miss']:.1f} tol")
        cells.append(f"{c['change']:.1f}")
        table.add_row(*cells)
    console.print(table)
    for c in result.candidates:
        console.print(f"#{c['rank']}: " + escape("; ".join(c["overrides"]) or "(as set up)"))
    console.print("[dim]change: size of the change in tuner units (grams, 2 deg, holes, "
                  "10 lbf/in, 0.06 in of shims)[/]")
    if not any(c["bands"] for c in result.candidates):
        console.print("[dim]no bands: the setup carries no calibration covariance "
                      "(cvtlab calibrate writes one)[/]")
    for line in s["blocked"]:
        console.print(f"[bold yellow]blocked:[/] {escape(line)}")
    if result.candidates:
        best = result.candidates[0]
        console.print("chosen: " + escape("; ".join(f"{k} = {v}" for k, v
                                                    in best["parts"].items())))
    for path in (args.output, args.plot):
        if path and result.setup is not None:
            console.print(f"wrote {path}")
    return 0


def run_sweep(args) -> int:
    from cvtlab.api import sweep
    from cvtlab.plotting.output import check_path

    setup = load(args.setup, args.overrides)
    check_output(args.output, (".csv", ".parquet"), "--output")
    if args.plot:
        check_path(args.plot)
        check_output(args.plot, (".png", ".html"), "--plot")
    result = sweep(setup, args.vary, sample=args.sample, time_domain=args.time_domain,
                   output=args.output, seed=args.seed, progress=not args.json,
                   **_dask_options(args))
    if args.plot:
        result.plot(args.plot, metric=args.metric)
    if args.json:
        _dump({"summary": result.summary, "meta": result.meta})
        return 0
    s = result.summary
    console.print(f"sweep of {escape(setup.name or args.setup)}: {s['rows']} tunes "
                  f"({s['mode'].replace('_', '-')}, {s['sample']}), {s['resumed_rows']} "
                  "resumed from an earlier run")
    table = new_table(title="metric ranges over the sweep")
    table.add_column("metric")
    table.add_column("min", justify="right")
    table.add_column("max", justify="right")
    for key, span in s.items():
        if key.endswith("_range") and span:
            table.add_row(key[:-6], f"{span[0]:.6g}", f"{span[1]:.6g}")
    console.print(table)
    for path in (args.output, args.plot):
        if path:
            console.print(f"wrote {path}")
    return 0


def run_sensitivity(args) -> int:
    from cvtlab.api import sensitivity
    from cvtlab.tuning.sensitivity import TABLE_METRICS
    from cvtlab.tuning.targets import METRICS

    setup = load(args.setup, args.overrides)
    result = sensitivity(setup, parts=args.parts, distance=args.distance,
                         time_domain=not args.quasi_static, bands=not args.no_bands,
                         progress=not args.json)
    if args.json:
        rows = []
        for i, knob in enumerate(result["knob"]):
            rows.append({"knob": knob, "per": result["unit"][i], **{
                f"d_{m}": result[f"d_{m}"][i] for m in TABLE_METRICS},
                **{f"d_{m}_band": result[f"d_{m}_band"][i] for m in TABLE_METRICS}})
        _dump({"summary": result.summary, "rows": rows})
        return 0
    table = new_table(title=f"sensitivity of {escape(setup.name or args.setup)} (change per "
                            "tuner unit; central differences of full runs)")
    table.add_column("knob")
    table.add_column("per")
    names = [m for m in TABLE_METRICS if np.isfinite(result[f"d_{m}"]).any()]
    for name in names:
        table.add_column(HEADERS.get(name, name), justify="right")
    for i, knob in enumerate(result["knob"]):
        cells = [knob, result["unit"][i]]
        for name in names:
            value = result[f"d_{name}"][i]
            band = result[f"d_{name}_band"][i]
            text = _signed(METRICS[name], value)
            if np.isfinite(band):
                text += f" ± {abs(float(METRICS[name].text(band).split()[0])):g}"
            cells.append(text)
        table.add_row(*cells)
    console.print(table)
    base = result.summary["base"]
    console.print("at: " + ", ".join(f"{k} {METRICS[k].text(v)}" for k, v in base.items()
                                     if v is not None and np.isfinite(v)))
    console.print(f"bands: {result.summary['bands']}")
    for line in result.summary["left_out"]:
        console.print(f"[dim]left out: {escape(line)}[/]")
    return 0


HEADERS = {"engagement_speed_rpm": "engagement rpm", "held_shift_speed_rpm": "held rpm",
           "shift_out_speed_rpm": "shift-out rpm", "shift_rise_rpm": "rise rpm",
           "top_vehicle_speed_mps": "top mph", "time_to_300_wheel_rpm_s": "t300 s",
           "drag_time_s": "drag s", "power_band_share": "band share",
           "lock_up_vehicle_speed_mps": "lock-up mph", "overrev_at_top_speed_rpm": "over-rev",
           "launch_speed_rpm": "launch rpm"}


def _signed(metric, value) -> str:
    if not np.isfinite(value):
        return "n/a"
    text = metric.text(abs(value), 2 if metric.name.endswith(("_mps", "_s")) else 1)
    return ("+" if value >= 0 else "-") + text.split()[0]


def run_advise(args) -> int:
    from cvtlab.api import advise
    from cvtlab.cli.common import read_log

    setup = load(args.setup, args.overrides)
    log = read_log(args.log, args) if args.log else None
    result = advise(setup, log=log, engagement=args.engagement, grade=args.grade)
    if args.json:
        _dump({"summary": result.summary, "findings": [f.__dict__ for f in result.findings]})
        return 0
    console.print(f"advice for {escape(setup.name or args.setup)} from the "
                  f"{escape(result.summary['run'])}:")
    if not result.findings:
        console.print("nothing to change: engagement, held shift, shift slope, top speed, "
                      "load and slip are all inside their limits")
    for number, finding in enumerate(result.findings, 1):
        console.print(f"[bold]{number}. {escape(finding.issue)}[/]: {escape(finding.observed)} "
                      f"({escape(finding.reference)})")
        console.print(f"   change [cyan]{escape(finding.part)}[/]: {escape(finding.change)}")
        console.print(f"   rule: {escape(finding.rule)}")
        if finding.model_note:
            console.print(f"   model: {escape(finding.model_note)}")
    return 0


def run_procedure(args) -> int:
    from cvtlab.api import procedure

    setup = load(args.setup, args.overrides)
    result = procedure(setup, torque=args.torque)
    if args.json:
        _dump({"summary": result.summary, "steps": [
            {"step": int(i), "title": result["title"][i - 1], "findings": result.findings(i)}
            for i in result["step"]]})
        return 0
    console.print(f"the thesis's ten-step tuning procedure (section 3.4) on "
                  f"{escape(setup.name or args.setup)}")
    for i in result["step"]:
        console.print(f"[bold]step {i}: {result['title'][i - 1]}[/]")
        for line in result.findings(int(i)):
            console.print(f"   {escape(line)}")
    return 0


def _add_dask(p) -> None:
    p.add_argument("--workers", type=positive_int, help="run on a local Dask cluster of N "
                                                        "worker processes")
    p.add_argument("--parallel", action="store_true", help="a local Dask cluster on all cores")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. "
                                                          "tcp://10.0.0.5:8786")


def register(sub) -> None:
    """Add this module's commands to the ``cvtlab`` parser."""
    p = sub.add_parser("tune", help="find the tunes that meet targets, on real parts, "
                                    "verified in the time domain")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("--target", dest="targets", action="append", default=[], required=True,
                   metavar="NAME=VALUE", help='e.g. "engagement=2600 rpm", '
                   '"held_shift=3100 rpm +- 20 rpm", "t300<=2.1 s" (repeatable)')
    p.add_argument("--vary", action="append", default=[], metavar="KEY[=LO..HI UNIT]",
                   help="a knob to vary (default: flyweight mass, spring rate and installed "
                        'length), optionally with bounds: "secondary.helix_angle=30..44 deg"')
    p.add_argument("--parts", metavar="CATALOGUE", help="snap springs and helices to a "
                   "catalogue family (e.g. gx9) or a catalogue file")
    p.add_argument("--verify", type=positive_int, default=5,
                   help="snapped tunes to run in full (default 5)")
    p.add_argument("--distance", default="500 ft", help="drag distance of a drag target")
    p.add_argument("-o", "--output", help="write the chosen tune as a setup (.toml)")
    p.add_argument("--plot", help="shift curve of the chosen tune vs the setup (.png/.html)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_set(p)
    p.set_defaults(func=run_tune)

    p = sub.add_parser("sweep", help="metrics over a grid or Latin hypercube of setup values")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("--vary", action="append", default=[], required=True,
                   metavar="KEY=LO..HI UNIT step S", help='e.g. "secondary.helix_angle=24..42 '
                   'deg step 2" or "primary.flyweight_mass=130,134,138 g" (repeatable)')
    p.add_argument("--sample", default="grid", help="grid (default) or lhs:N")
    p.add_argument("--seed", type=int, default=0, help="Latin hypercube seed")
    p.add_argument("--time-domain", action="store_true",
                   help="also a 10 s time-domain launch per tune")
    p.add_argument("-o", "--output", required=True, help="results (.csv, or .parquet with the "
                                                         "sweep extra); resumable")
    p.add_argument("--plot", help="heatmap/contour of --metric over the first two keys "
                                  "(.png, or .html: interactive with plotly)")
    p.add_argument("--metric", default="held_shift_speed_rpm", help="the metric to plot")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    _add_dask(p)
    add_set(p)
    p.set_defaults(func=run_sweep)

    p = sub.add_parser("sensitivity", help="change of each metric per gram, 2 deg of helix, "
                                           "preload hole, spring step")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("--parts", metavar="CATALOGUE", help="catalogue family or file for the "
                                                        "spring step")
    p.add_argument("--distance", default="500 ft", help="drag distance (default 500 ft)")
    p.add_argument("--quasi-static", action="store_true",
                   help="quasi-static metrics only (no time-domain launch or drag)")
    p.add_argument("--no-bands", action="store_true",
                   help="no bands from the calibration (the table once, not once per "
                        "calibrated parameter either side)")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    add_set(p)
    p.set_defaults(func=run_sensitivity)

    p = sub.add_parser("advise", help="what is wrong with a logged or simulated run and what "
                                      "to change, in the thesis's terms")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("--log", help="a logged launch (default: the setup's simulated launch)")
    p.add_argument("--engagement", help='engagement target, e.g. "2600 rpm"')
    p.add_argument("--grade", default="15 %", help='load of the backshift check (default '
                                                   '"15 %%")')
    p.add_argument("--json", action="store_true", help="print the findings as JSON")
    add_set(p)
    add_log_options(p)
    p.set_defaults(func=run_advise)

    p = sub.add_parser("procedure", help="the thesis's ten-step tuning procedure, run on a "
                                         "setup")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("--torque", default="100 lbf*ft", help="constant torque of the fixed-ratio "
                                                          "runs (step 3)")
    p.add_argument("--json", action="store_true", help="print the steps as JSON")
    add_set(p)
    p.set_defaults(func=run_procedure)
