"""``cvtlab simulate`` and the time-domain side of ``cvtlab compare``. Public API only."""

from __future__ import annotations

import json

from cvtlab.atomic import check_output
from cvtlab.cli.common import compare_runs, load, read_log
from cvtlab.cli.options import add_log_options, add_set
from cvtlab.cli.terminal import console, escape, new_table
from cvtlab.conditions import condition
from cvtlab.errors import SetupError

SCENARIO_NAMES = ("launch", "drag", "hill", "load-step", "throttle", "cruise")
from cvtlab.model import SHIFT_MODELS  # noqa: E402

#: Summary keys of a run, in the order ``simulate`` prints them first and ``compare
#: --scenario`` tabulates them.
SIMULATION_METRICS = (
    "engagement_speed_rpm", "vehicle_start_time_s", "lock_up_time_s", "shift_out_time_s",
    "held_shift_speed_rpm", "held_shift_spread_rpm", "shift_end_time_s", "time_to_5_mps_s",
    "time_to_10_mps_s", "time_to_15_mps_s", "distance_at_1_s_m", "distance_at_2_s_m",
    "distance_at_5_s_m", "distance_at_10_s_m", "elapsed_time_s", "trap_speed_mps",
    "max_vehicle_speed_mps", "max_slip_speed_mps", "slip_energy_j",
    "energy_balance_residual")


def add_scenario_options(parser, *, default=None, load_options=True):
    """The options that choose and shape a time-domain scenario (``load_options``: also
    ``--grade``, ``--throttle`` and ``--payload``, which ``compare`` has already)."""
    parser.add_argument("--scenario", choices=SCENARIO_NAMES, default=default,
                        help="time-domain scenario" + (f" (default {default})" if default
                                                       else ": compare runs instead of shift "
                                                            "curves"))
    parser.add_argument("--duration", help='run time, e.g. "30 s" (default: per scenario)')
    parser.add_argument("--distance", help='drag: distance, e.g. "500 ft" (default 500 ft)')
    if load_options:
        parser.add_argument("--grade", help='hill: grade, e.g. "15 %%" or "8 deg" (default '
                                            "15 %%); other scenarios: the road grade")
        parser.add_argument("--throttle", default="1",
                            help='constant throttle, e.g. 0.8 or "80 %%" (default 1)')
        parser.add_argument("--extra-mass", help='payload on the vehicle, e.g. "200 lb"')
        parser.add_argument("--snow", choices=("none", "groomed", "packed", "powder"),
                            help="snowmobiles: snow condition (default: setup)")
    parser.add_argument("--speed", help='cruise (and load-step under cruise): target speed, '
                                        'e.g. "20 mph"')
    parser.add_argument("--step-time", help='load-step: when the step comes (default 10 s)')
    parser.add_argument("--step-grade", help='load-step: extra grade (default 20 %%)')
    parser.add_argument("--step-force", help='load-step: extra resistance, e.g. "300 N"')
    parser.add_argument("--step-snow", choices=("none", "groomed", "packed", "powder"),
                        help="load-step: the snow the sled runs into (snowmobiles)")
    parser.add_argument("--throttle-table", help="throttle: TIME:THROTTLE pairs, e.g. "
                                                 '"0 s:1,3 s:0.4,6 s:1"')
    parser.add_argument("--shift-model", choices=SHIFT_MODELS, default="force",
                        help="shift dynamics (default force: the force-driven sheave)")
    parser.add_argument("--shift-time-constant", help='lag model: time constant, e.g. "0.1 s"')


def _throttle_table(text):
    table = []
    for item in text.split(","):
        when, sep, value = item.rpartition(":")
        if not sep:
            raise SetupError("expected TIME:THROTTLE pairs, e.g. '0 s:1,3 s:0.4'",
                             file="command line", key="--throttle-table", value=text)
        table.append((condition("time_point", when.strip(), option="--throttle-table"),
                      condition("throttle_point", value.strip(), option="--throttle-table")))
    return table


#: option -> (the experiments that take it, its run condition or None for text)
_PER_SCENARIO = {
    "distance": (("drag",), "distance"),
    "speed": (("cruise", "load_step"), "speed"),
    "step_time": (("load_step",), "step_time"),
    "step_grade": (("load_step",), "step_grade"),
    "step_force": (("load_step",), "step_force"),
    "step_snow": (("load_step",), None),
    "throttle_table": (("throttle",), None),
}

#: the option a scenario cannot run without
_REQUIRED = {"cruise": "speed", "throttle": "throttle_table"}


def experiment_from_options(args):
    """The :class:`~cvtlab.experiments.Experiment` the options describe, and the model
    options (shift model, lag time constant). Every quantity is read by
    :func:`cvtlab.conditions.condition` with its option's name, so a bad one names it and
    shows the value as typed."""
    import dataclasses

    from cvtlab.experiments import named_experiment
    from cvtlab.model import ModelOptions

    name = args.scenario.replace("-", "_")
    arguments = {}
    if args.duration is not None:
        arguments["duration"] = condition("duration", args.duration, option="--duration")
    for key, (scenarios, quantity) in _PER_SCENARIO.items():
        value = getattr(args, key)
        if value is None:
            continue
        option = "--" + key.replace("_", "-")
        if name not in scenarios:
            raise SetupError(f"the {args.scenario} scenario takes no {option}",
                             file="command line", key=option, value=value)
        if key == "throttle_table":
            value = _throttle_table(value)
        elif quantity is not None:
            value = condition(quantity, value, option=option)
        arguments[key] = value
    if args.grade is not None:
        arguments["grade"] = condition("grade", args.grade, option="--grade")
    if args.extra_mass is not None:
        arguments["extra_mass"] = condition("extra_mass", args.extra_mass,
                                            option="--extra-mass")
    throttle = condition("throttle", args.throttle, option="--throttle")
    if throttle != 1.0 and name in ("throttle", "cruise"):
        raise SetupError(f"the {args.scenario} scenario sets its own throttle",
                         file="command line", key="--throttle", value=args.throttle)
    needed = _REQUIRED.get(name)
    if needed and needed not in arguments:
        option = "--" + needed.replace("_", "-")
        raise SetupError(f"the {args.scenario} scenario needs {option}", file="command line",
                         key="--scenario", value=args.scenario)
    experiment = named_experiment(name, **arguments)
    if throttle != 1.0 or args.snow is not None:
        steps = [dataclasses.replace(step, throttle=throttle if step.hold_speed is None
                                     else step.throttle) for step in experiment.steps]
        if args.snow is not None:
            steps[0] = dataclasses.replace(steps[0], snow_condition=args.snow)
        experiment = dataclasses.replace(experiment, steps=tuple(steps))
    options = {"shift_model": args.shift_model}
    if args.shift_time_constant is not None:
        options["shift_time_constant"] = condition(
            "shift_time_constant", args.shift_time_constant, option="--shift-time-constant")
    return experiment, ModelOptions(**options)


#: keys an experiment or the simulation names in its errors -> the option they came from
_OPTION_OF = {"speed": "speed", "distance": "distance", "duration": "duration",
              "step_time": "step_time", "grade": "grade", "extra_mass": "extra_mass"}


def run_scenario_for(setup, args):
    """Run the experiment the options describe on ``setup``; an error about one of the
    run's quantities names its option and shows the value as it was typed."""
    from cvtlab import SolverOptions
    from cvtlab.api import simulate

    experiment, options = experiment_from_options(args)
    # one run in a fresh process: the compiled kernels' load (numba's import, the cache)
    # costs ~0.5 s against the ~20 ms it saves, so the command runs the reference path
    # unless asked (docs/benchmarks.md)
    solver = SolverOptions(compiled=getattr(args, "compiled", "reference"))
    try:
        return simulate(setup, experiment, model_options=options, solver_options=solver)
    except SetupError as exc:
        attribute = _OPTION_OF.get(exc.key or "")
        typed = getattr(args, attribute, None) if attribute else None
        if typed is None:
            raise
        raise SetupError(exc.detail, file="command line",
                         key="--" + attribute.replace("_", "-"), value=typed) from None


def _bands_for(setup, args):
    """The run's metrics with their bands from the setup's calibration (2n + 1 runs)."""
    from cvtlab.api import prediction_bands

    experiment, options = experiment_from_options(args)
    if options is not None and options != type(options)():
        raise SetupError("bands come from the calibrated model as it is: leave out the model "
                         "options", file="command line", key="--bands")
    return prediction_bands(setup, experiment)


def _curve_for(setup, result):
    """The quasi-static curve under the run's grade and payload, for its plot (or None)."""
    from cvtlab.api import shift_curve
    from cvtlab.errors import CvtError

    try:
        return shift_curve(setup, grade=result.meta.get("grade_rad"),
                           extra_mass=result.meta.get("extra_mass_kg") or 0.0)
    except CvtError:  # e.g. a grade the engine cannot climb at a steady full throttle
        return None


def _log_label(path):
    from pathlib import Path

    return "measured " + Path(path).stem


def run_simulate(args) -> int:
    from cvtlab.metrics import format_metrics, run_metrics

    setup = load(args.setup, args.overrides, args.catalogues)
    check_output(args.plot, (".png", ".html"), "--plot")
    check_output(args.csv, (".csv",), "--csv")
    logs = [read_log(path, args) for path in args.compare_log]
    if logs and args.duration is None:
        # compare like with like: the run lasts as long as the longest log
        import numpy as np

        args.duration = f"{max(float(np.nanmax(log['time_s'])) for log in logs):.6g} s"
    result = run_scenario_for(setup, args)
    bands = _bands_for(setup, args) if args.bands else None
    if args.csv:
        result.to_csv(args.csv)
    if args.plot:
        result.plot(args.plot, overlays=logs, labels=[_log_label(p) for p in args.compare_log],
                    shift_curve=_curve_for(setup, result))
    ratio_range = (setup.ratio_range.low_ratio, setup.ratio_range.high_ratio)
    reduction = setup.driveline.reduction
    measured = {path: run_metrics(log, reduction=reduction, ratio_range=ratio_range)
                for path, log in zip(args.compare_log, logs, strict=True)}
    if args.json:
        from cvtlab.results import jsonable

        document = result.to_dict(include_columns=False)
        if bands is not None:
            document["bands"] = {k: {"value": b.value, "standard_error": b.standard_error}
                                 for k, b in bands.items()}
        if measured:
            document["simulated_metrics"] = run_metrics(result, reduction=reduction,
                                                        ratio_range=ratio_range)
            document["measured_metrics"] = measured
        print(json.dumps(jsonable(document), indent=1))
        return 0
    from cvtlab.cli.display import print_summary
    from cvtlab.summary_text import SIMULATION_GROUPS

    shape = run_metrics(result, reduction=reduction, ratio_range=ratio_range)
    shown = {**{k: v for k, v in shape.items() if k.startswith(("ratio_bin_", "held_shift_1_3",
                                                                 "time_to_300_wheel_rpm_from"))},
             **result.summary}
    print_summary(console, f"{args.scenario} on {setup.name or args.setup} "
                  f"({args.shift_model} shift model)", shown, SIMULATION_GROUPS, bands)
    if measured:
        simulated = run_metrics(result, reduction=reduction, ratio_range=ratio_range)
        table = new_table(title="simulated vs measured (same metrics, cvtlab.metrics)")
        table.add_column("metric")
        table.add_column("simulated", justify="right")
        for path in measured:
            table.add_column(escape(_log_label(path)), justify="right")
        sim_rows = format_metrics(simulated)
        log_rows = [dict(format_metrics(m)) for m in measured.values()]
        for label, text in sim_rows:
            table.add_row(label, text, *(rows.get(label, "—") for rows in log_rows))
        console.print(table)
    for path in (args.csv, args.plot):
        if path:
            console.print(f"wrote {path}")
    return 0


def compare_scenario(args, specs):
    """``cvtlab compare --scenario``: the same run on every setup, a table of differences."""
    runs, labels, rows = compare_runs(args, specs, lambda setup: run_scenario_for(setup, args),
                                      SIMULATION_METRICS, skip_empty=True)
    if args.plot:
        first = load(specs[0], args.overrides, args.catalogues)
        runs[0].plot(args.plot, overlays=runs[1:], labels=labels[1:],
                     shift_curve=_curve_for(first, runs[0]),
                     title=f"compare ({args.scenario}): " + " vs ".join(labels))
    return rows, labels


def register(sub) -> None:
    """Add this module's commands to the ``cvtlab`` parser."""
    p = sub.add_parser("simulate", help="time-domain run: launch, drag race, hill, load step, "
                                        "throttle table or cruise, with a shifting, slipping "
                                        "CVT")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    add_set(p)
    add_scenario_options(p, default="launch")
    p.add_argument("--csv", help="write the time series (10 ms) to this CSV file")
    p.add_argument("--plot", help="write the 2x2 run plot (.png or .html)")
    p.add_argument("--json", action="store_true", help="print summary and metadata as JSON")
    p.add_argument("--bands", action="store_true",
                   help="each metric with its band (1 standard error) from the setup's "
                        "calibration: 2n + 1 runs for n fitted parameters")
    p.add_argument("--compare-log", action="append", default=[], metavar="LOG",
                   help="overlay a logged run and compare its metrics (repeatable)")
    p.add_argument("--compiled", choices=("reference", "auto", "compiled"),
                   default="reference",
                   help="the time-domain path: reference (Python; the default, fastest for one "
                        "run in a fresh process), auto (the numba kernels where they cover "
                        "the run), compiled (the kernels, or an error)")
    add_log_options(p)
    p.set_defaults(func=run_simulate)
