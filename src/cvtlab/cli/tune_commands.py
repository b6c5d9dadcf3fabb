"""``cvtlab calibrate`` and ``cvtlab example-logs``. Public API only."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np

from cvtlab.atomic import check_output
from cvtlab.cli.common import load, read_log
from cvtlab.cli.options import add_log_options, add_set, positive_int
from cvtlab.cli.terminal import console, escape, new_table
from cvtlab.errors import SetupError


def _tune_row(path: Path):
    """The row of a ``tunes.csv`` beside ``path`` that names it, or None."""
    from cvtlab.io.logs import read_tunes

    tunes = path.parent / "tunes.csv"
    if not tunes.is_file():
        return None
    return next((row for row in read_tunes(tunes) if Path(row["path"]).name == path.name),
                None)


def _parameter_pairs(items, option: str, separator: str, form: str, example: str) -> dict:
    """``KEY=A<separator>B`` (quantities in the fitted parameter's dimension) ->
    {key: (a, b)} in SI; ``option``, ``form`` and ``example`` name them in the errors."""
    from cvtlab.cli.common import parse_option
    from cvtlab.tuning.parameters import parameter

    found = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        first_text, between, second_text = text.partition(separator)
        if not sep or not between:
            raise SetupError(f"expected {form}, e.g. '{example}'",
                             file="command line", key=option, value=item)
        p = parameter(key)
        values = []
        for part in (first_text, second_text):
            part = part.strip()
            if p.dimension == "dimensionless":
                try:
                    values.append(float(part))
                except ValueError:
                    raise SetupError("expected a number", file="command line",
                                     key=f"{option} {key}", value=part) from None
            else:
                values.append(parse_option(part, p.dimension, f"{option} {key}"))
        found[key] = tuple(values)
    return found


def _bounds(items) -> dict:
    """``KEY=LOW,HIGH`` -> {key: (low, high)} SI."""
    return _parameter_pairs(items, "--bounds", ",", "KEY=LOW,HIGH",
                            "primary.deadzone=0 mm,6 mm")


def _priors(items) -> dict:
    """``KEY=MEAN+-SIGMA`` -> {key: (mean, sigma)} SI."""
    return _parameter_pairs(items, "--prior", "+-", "KEY=MEAN+-SIGMA",
                            "secondary.torsion_hole_pitch=24 deg+-6 deg")


def run_calibrate(args) -> int:
    from cvtlab.io.toml_writer import setup_to_toml
    from cvtlab.tuning.calibrate import (
        LoggedRun,
        calibrate,
        calibrated_setup,
        residual_lines,
        tune_label,
        tune_overrides,
    )

    setup = load(args.setup, args.overrides, args.catalogues)
    keys = [k.strip() for k in args.fit.split(",") if k.strip()]
    bounds = _bounds(args.bounds)
    priors = _priors(args.prior)
    residuals = [r.strip() for r in args.residuals.split(",") if r.strip()]
    check_output(args.output, (".toml",), "--output")
    check_output(args.plot, (".png", ".html"), "--plot")
    runs = []
    for spec in args.logs:
        path = Path(spec)
        if not path.is_file():
            raise SetupError("log file not found", file=spec)
        row = None if args.no_tunes or args.map else _tune_row(path)
        overrides = tune_overrides(row, setup) if row else []
        runs.append(LoggedRun(read_log(spec, args), path.name, overrides,
                              tune_label(row) if row else None))
        if overrides and not args.json:
            console.print(f"{path.name}: tune from tunes.csv ({'; '.join(overrides)})")
    result = calibrate(setup, runs, keys, bounds=bounds, priors=priors, residuals=residuals,
                       progress=not args.json, max_evaluations=args.max_evaluations)
    record = calibrated_setup(result)
    from cvtlab.atomic import write_text

    write_text(args.output, setup_to_toml(record, Path(args.output).parent))
    if args.plot:
        result.plot(args.plot)
    if args.json:
        from cvtlab.results import jsonable

        print(json.dumps(jsonable({"summary": result.summary, "meta": result.meta,
                                    "calibration": record.calibration}), indent=1))
        return 0
    table = new_table(title=f"calibration of {setup.name or args.setup} on {len(runs)} logs")
    for column in ("parameter", "start", "fitted", "std error", "status", "bounds"):
        table.add_column(column, justify="left" if column in ("parameter", "status")
                         else "right", no_wrap=column in ("parameter", "fitted"))
    from cvtlab.tuning.parameters import parameter

    for k, key in enumerate(result.meta["keys"]):
        p = parameter(key)
        low, high = result["low_bound"][k], result["high_bound"][k]
        error = result["std_error"][k]
        table.add_row(key, p.text(result["initial"][k]), p.text(result["fitted"][k]),
                      p.text(error, 2) if np.isfinite(error) else "-",
                      result.summary[f"{key}_status"], f"{p.text(low, 3)} .. {p.text(high, 3)}")
    console.print(table)
    _print_correlations(result)
    for line in residual_lines(result):
        console.print("  " + escape(line))
    console.print(f"residual rms {result.summary['residual_rms']:.4g} after "
                  f"{result.summary['evaluations']} evaluations "
                  f"({result.summary['optimizer_message']})")
    for path in (args.output, args.plot):
        if path:
            console.print(f"wrote {path}")
    return 0


def _print_correlations(result, threshold: float = 0.5) -> None:
    keys, corr = result.meta["keys"], np.asarray(result.meta["correlation"])
    strong = [(abs(corr[i, j]), keys[i], keys[j], corr[i, j]) for i in range(len(keys))
              for j in range(i + 1, len(keys)) if abs(corr[i, j]) >= threshold]
    if strong:
        console.print("strong correlations: " + "; ".join(
            f"{a} ~ {b} {c:+.2f}" for _, a, b, c in sorted(strong, reverse=True)))


def run_example_logs(args) -> int:
    from cvtlab.examples import example_logs

    folder = example_logs()
    files = sorted(p for p in folder.iterdir() if p.is_file())
    if not args.output:
        for path in files:
            console.print(str(path))
        return 0
    from cvtlab.atomic import atomic_folder

    target = Path(args.output)
    with atomic_folder(target, "-o") as staging:
        for path in files:
            shutil.copyfile(path, staging / path.name)
    console.print(f"wrote {len(files)} files to {target}/ ({', '.join(p.name for p in files)})")
    return 0


def register(sub) -> None:
    """Add this module's commands to the ``cvtlab`` parser."""
    p = sub.add_parser("calibrate", help="fit uncertain physical parameters to logged "
                                         "launches and write the calibrated setup")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("logs", nargs="+", help="logged runs (Terps format, or CSV with --map); a "
                                           "tunes.csv beside them gives each its window and "
                                           "tune")
    p.add_argument("--fit", required=True, metavar="KEY[,KEY...]",
                   help="parameters to fit, e.g. belt.friction,primary.deadzone "
                        "(the list: docs/calibration.md, or an unknown key lists them)")
    p.add_argument("--bounds", action="append", default=[], metavar="KEY=LOW,HIGH",
                   help='bounds with units, e.g. "primary.deadzone=0 mm,6 mm" (repeatable)')
    p.add_argument("-o", "--output", required=True, help="calibrated setup to write (.toml)")
    p.add_argument("--plot", help="measured vs simulated runs (.png or .html)")
    p.add_argument("--json", action="store_true", help="print the fit as JSON")
    p.add_argument("--prior", action="append", default=[], metavar="KEY=MEAN+-SIGMA",
                   help='a fitted parameter known roughly, e.g. '
                        '"secondary.torsion_hole_pitch=24 deg+-6 deg" (repeatable)')
    p.add_argument("--residuals", default="bins,held,t300,launch",
                   help="misfit terms: bins (shift shape per tune), held, t300, launch, "
                        "traces (default bins,held,t300,launch)")
    p.add_argument("--max-evaluations", type=positive_int, default=200,
                   help="limit on model evaluations (default 200)")
    p.add_argument("--no-tunes", action="store_true",
                   help="ignore a tunes.csv beside the logs (all runs use the setup as given)")
    add_set(p)
    add_log_options(p)
    p.set_defaults(func=run_calibrate)

    p = sub.add_parser("example-logs", help="the bundled calibration logs (Terps Racing 2024): "
                                            "list them, or copy them to a folder")
    p.add_argument("-o", "--output", help="folder to copy them to")
    p.set_defaults(func=run_example_logs)
