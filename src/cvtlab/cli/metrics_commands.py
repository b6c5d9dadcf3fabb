"""``cvtlab log-metrics``: the launch metrics and the shift's shape of logged runs, optionally
beside the model's runs of the same tunes, and engine rpm against CVT ratio as a plot. The
public API only; no physics."""

from __future__ import annotations

import json
from pathlib import Path

from cvtlab.atomic import check_output
from cvtlab.cli.common import load, numbers, read_log
from cvtlab.cli.options import add_log_options, add_set
from cvtlab.cli.terminal import console, new_table


def _tune_row(path: Path):
    """The row of a ``tunes.csv`` beside ``path`` that names it, or None."""
    from cvtlab.io.logs import read_tunes

    tunes = path.parent / "tunes.csv"
    if not tunes.is_file():
        return None
    return next((row for row in read_tunes(tunes) if Path(row["path"]).name == path.name),
                None)


def _model_runs(setup, logs: dict, tunes: dict) -> dict:
    """A launch of the model at each log's tune and idle, as long as the log."""
    import numpy as np

    from cvtlab.api import simulate
    from cvtlab.io.overrides import override_setup
    from cvtlab.tuning.calibrate import tune_overrides

    runs = {}
    for path, log in logs.items():
        row = tunes.get(path)
        tuned = override_setup(setup, tune_overrides(row, setup), option="tunes.csv") \
            if row else setup
        runs[path] = simulate(tuned, "launch", duration=float(np.nanmax(log["time_s"])))
    return runs


def _short_names(paths) -> dict:
    """File names without the prefix they all share (``tune1-2`` for ``8-6-24-tune1-2.log``)."""
    import os

    names = [Path(p).stem for p in paths]
    prefix = os.path.commonprefix(names) if len(names) > 1 else ""
    cut = prefix.rfind("-") + 1 if "-" in prefix else len(prefix)
    return {p: (n[cut:] or n) for p, n in zip(paths, names, strict=True)}


def _shape_table(title: str, rows: list) -> None:
    """One row per run: the ratio bins, the held shift (1-3), t300 from movement, launch."""
    from rich import box

    from cvtlab.metrics import RATIO_BIN_EDGES, ratio_bin_keys

    table = new_table(title=title, box=box.SIMPLE_HEAD, padding=(0, 1), pad_edge=False)
    table.add_column("run", no_wrap=True)
    edges = RATIO_BIN_EDGES
    for high, low in zip(edges[:-1], edges[1:], strict=True):
        table.add_column(f"{high:.1f}-\n{low:.1f}", justify="right", no_wrap=True)
    for heading in ("held\n1-3", "t300\ns", "launch\nrpm"):
        table.add_column(heading, justify="right", no_wrap=True, min_width=6)
    for label, metrics in rows:
        cells = [_cell(metrics.get(k), "{:.0f}") for k in ratio_bin_keys()]
        cells += [_cell(metrics.get("held_shift_1_3_speed_rpm"), "{:.0f}"),
                  _cell(metrics.get("time_to_300_wheel_rpm_from_move_s"), "{:.2f}"),
                  _cell(metrics.get("launch_speed_rpm"), "{:.0f}")]
        table.add_row(label, *cells)
    console.print(table)
    console.print("  columns 3.0-2.5 ... 1.0-0.9: median engine rpm with the CVT ratio in that bin "
                  "(engine / (wheel x reduction), wheels above 20 rpm); held 1-3: median "
                  "engine rpm over ratio 1 to 3; t300: seconds from the wheels' first "
                  "movement to 300 wheel rpm; launch: engine rpm when the wheels start to "
                  "turn")


def _cell(value, form: str) -> str:
    import math

    return "-" if value is None or not math.isfinite(value) else form.format(value)


def run_log_metrics(args) -> int:
    from cvtlab.metrics import format_metrics, run_metrics

    reduction = numbers(args.reduction, "--reduction", 1)[0]
    ratio_range = tuple(numbers(args.ratio_range, "--ratio-range", 2)) \
        if args.ratio_range else None
    check_output(args.plot, (".png", ".html"), "--plot")
    setup = load(args.model, args.overrides) if args.model else None
    logs = {path: read_log(path, args) for path in args.logs}
    results = {path: run_metrics(run, reduction=reduction, ratio_range=ratio_range)
               for path, run in logs.items()}
    tunes = {path: _tune_row(Path(path)) for path in args.logs}
    models = _model_runs(setup, logs, tunes) if setup is not None else {}
    model_metrics = {path: run_metrics(run, reduction=reduction, ratio_range=ratio_range)
                     for path, run in models.items()}
    if args.plot:
        _plot(args.plot, logs, models, tunes, reduction)
    if args.json:
        from cvtlab.results import jsonable

        document = {"logs": results, **({"model": model_metrics} if models else {})}
        print(json.dumps(jsonable(document if models else results), indent=1))
        return 0
    if len(logs) == 1 and not models:
        for path, metrics in results.items():
            table = new_table(title=f"log metrics: {path}", show_header=False)
            table.add_column("metric")
            table.add_column("value", justify="right")
            for label, text in format_metrics(metrics):
                table.add_row(label, text)
            console.print(table)
    else:
        names = _short_names(list(logs))
        rows = []
        for path in logs:
            rows.append((names[path], results[path]))
            if path in model_metrics:
                rows.append(("  model", model_metrics[path]))
        model = f", model {setup.name or args.model}" if setup is not None else ""
        _shape_table(f"shift shape of {len(logs)} logged runs{model}", rows)
    if args.plot:
        console.print(f"wrote {args.plot}")
    return 0


def _plot(path, logs, models, tunes, reduction) -> None:
    from cvtlab.plotting.ratio import plot_rpm_vs_ratio
    from cvtlab.tuning.calibrate import tune_label

    groups: dict = {}
    for log_path, log in logs.items():
        row = tunes.get(log_path)
        name = (tune_label(row) if row else None) or "logged runs"
        group = groups.setdefault(name, {"logs": [], "model": []})
        group["logs"].append((Path(log_path).name, log))
        if log_path in models and not group["model"]:
            group["model"].append(("model", models[log_path]))
    plot_rpm_vs_ratio(groups, path, reduction=reduction)


def register(sub) -> None:
    """Add this module's commands to the ``cvtlab`` parser."""
    p = sub.add_parser("log-metrics", help="launch metrics and the shift's shape of logged "
                                           "runs (the same ones as a simulation's)")
    p.add_argument("logs", nargs="+", help="logger files (Terps format, or CSV with --map)")
    add_log_options(p)
    p.add_argument("--reduction", default="8.32", help="secondary-to-wheel reduction "
                                                       "(for the CVT ratio)")
    p.add_argument("--ratio-range", default=None,
                   help="CVT ratio range for the shifting band, e.g. 3.9,0.9")
    p.add_argument("--model", metavar="SETUP",
                   help="also simulate this setup at each log's tune and idle (a tunes.csv "
                        "beside the logs) and show it beside them")
    add_set(p)
    p.add_argument("--plot", help="engine rpm against CVT ratio, runs overlaid (.png/.html)")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=run_log_metrics)
