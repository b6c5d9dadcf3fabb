"""``cvtlab log add|list|show|diff|export``: the tuner's logbook on the command line.

:func:`register` adds the ``log`` command to the ``cvtlab`` parser; each sub-command sets
``func`` to its handler (``handler(args) -> int``). Handlers raise
:class:`~cvtlab.errors.CvtError` for user mistakes, which ``cvtlab``'s ``main`` turns into
exit code 2 and a one-line message. This module imports neither SQLAlchemy nor Alembic:
they load when a ``log`` command runs, so the rest of the CLI starts without them.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from cvtlab.cli.terminal import console, escape, new_table
from cvtlab.errors import SetupError

# soft_wrap: a message line stays one line (the terminal wraps it), so it can be grepped;
# tables are laid out to the console's width regardless

SNOW_CHOICES = ("none", "groomed", "packed", "powder")
#: (metric key, column heading) of the run metrics that ``show`` and ``add`` print.
SHOWN_METRICS = (("launch_speed_rpm", "launch"), ("held_shift_speed_rpm", "held shift"),
                 ("time_to_300_wheel_rpm_s", "300 wheel rpm at"),
                 ("max_engine_speed_rpm", "max engine"))


def register(subparsers) -> argparse.ArgumentParser:
    """Add ``log`` and its sub-commands to ``cvtlab``'s sub-parsers; return the ``log`` parser.

    Examples
    --------
    >>> parser = argparse.ArgumentParser(prog="cvtlab")
    >>> _ = register(parser.add_subparsers(dest="command"))
    >>> args = parser.parse_args(["log", "show", "3", "--db", "team.db"])
    >>> args.func.__name__, args.entry_id, args.db
    ('run_log_show', 3, 'team.db')
    """
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--db", metavar="PATH|URL",
                        help="logbook: an SQLite file or a postgresql:// URL (default: "
                             "$XDG_DATA_HOME/cvtlab/logbook.db, ~/.local/share/cvtlab/logbook.db)")
    common.add_argument("--json", action="store_true", help="print the result as JSON")

    log = subparsers.add_parser("log", help="the tuner's logbook: setups, logged and "
                                            "simulated runs, conditions (add, list, show, "
                                            "diff, export)",
                                description="The tuner's logbook: what was run on which setup, "
                                            "when, where and with what result.")
    log.set_defaults(func=_print_help(log))
    sub = log.add_subparsers(dest="log_command", metavar="LOG_COMMAND")

    p = sub.add_parser("add", parents=[common], help="log a setup with its runs and conditions")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help='override a setup value first, e.g. --set "secondary.helix_angle=34 deg"')
    p.add_argument("--run", dest="runs", action="extend", nargs="+", default=[],
                   metavar="RUN.log", help="logged runs (Terps format, or CSV with --map); "
                                           "stored byte for byte")
    p.add_argument("--note", default="", help="what was tried and why")
    p.add_argument("--when", help="date or date-time of the session, ISO: 2024-08-06 or "
                                  "2024-08-06T14:30 (default: now)")
    p.add_argument("--tag", dest="tags", action="append", default=[], help="label (repeatable)")
    p.add_argument("--place", help="where, e.g. 'Maine test track'")
    p.add_argument("--altitude", help='altitude with its unit, e.g. "2000 ft" or "610 m"')
    p.add_argument("--air-temperature", help='e.g. "-5 degC" or "23 degF"')
    p.add_argument("--surface", help="e.g. 'packed dirt', 'asphalt', 'snow'")
    p.add_argument("--snow", choices=SNOW_CHOICES, help="snow condition")
    p.add_argument("--driver", help="who drove")
    p.add_argument("--conditions-note", help="anything else about the conditions")
    p.add_argument("--window", help="start,end in the logs' time units (default: each log's "
                                    "row in a tunes.csv beside it, else the whole log)")
    p.add_argument("--engine", default="RPM3", help="engine speed channel (Terps format)")
    p.add_argument("--wheel", default="RPM2", help="wheel speed channel (Terps format)")
    p.add_argument("--map", help="generic CSV: column mapping, e.g. "
                                 "time=t_ms,engine_speed=rpm,wheel_speed=wheel_rpm")
    p.set_defaults(func=run_log_add)

    p = sub.add_parser("list", parents=[common], help="one line per entry, with its note")
    p.set_defaults(func=run_log_list)

    p = sub.add_parser("show", parents=[common], help="an entry: setup, conditions, runs")
    p.add_argument("entry_id", type=int, metavar="ID")
    p.add_argument("--toml", action="store_true", help="also print the setup's TOML")
    p.set_defaults(func=run_log_show)

    p = sub.add_parser("diff", parents=[common],
                       help="what changed between two entries: setup, conditions, results")
    p.add_argument("old_id", type=int, metavar="ID")
    p.add_argument("new_id", type=int, metavar="ID")
    p.set_defaults(func=run_log_diff)

    p = sub.add_parser("export", parents=[common],
                       help="write an entry's setup.toml, run files and entry.json")
    p.add_argument("entry_id", type=int, metavar="ID")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="folder to write")
    p.set_defaults(func=run_log_export)
    return log


def _print_help(parser):
    def run_log_help(args) -> int:
        parser.print_help()
        return 2

    return run_log_help


def _open(args):
    from cvtlab.logbook import Logbook

    return Logbook(args.db)


def _load_setup(spec: str, overrides):
    """A setup file, or the name of a bundled example (as the other commands take it)."""
    from cvtlab.examples import example, list_examples
    from cvtlab.io.setup_file import load_setup

    if not Path(spec).exists() and spec in list_examples():
        return example(spec, overrides)
    return load_setup(spec, overrides)


def _window(text: str | None):
    if not text:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 2:
        raise SetupError("expected start,end (two numbers)", file="command line", key="--window",
                         value=text)
    return tuple(values)


def _mapping(text: str | None):
    if not text:
        return None
    mapping = {}
    for item in text.split(","):
        key, _, column = item.partition("=")
        if not column.strip():
            raise SetupError("expected NAME=COLUMN pairs", file="command line", key="--map",
                             value=text)
        mapping[key.strip()] = column.strip()
    return mapping


def _number(value, key: str, unit: bool = True) -> str:
    """A metric as ``cvtlab log-metrics`` prints it (``unit=False``: the unit is in the
    column heading)."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "not reached" if key.startswith(("time_to", "move")) else "-"
    if key.endswith("_rpm"):
        return f"{value:.0f}" + (" rpm" if unit else "")
    if key.endswith("_s"):
        return f"{value:.2f}" + (" s" if unit else "")
    return f"{value:.3f}"


def _signed(value, key: str) -> str:
    if value is None:
        return "-"
    text = _number(abs(value), key)
    return ("+" if value >= 0 else "-") + text


def _print_json(data) -> int:
    print(json.dumps(data, indent=1))
    return 0


def run_log_add(args) -> int:
    from cvtlab.logbook import Conditions, LogInput

    setup = _load_setup(args.setup, args.overrides)
    window, mapping = _window(args.window), _mapping(args.map)
    logs = [LogInput(path=Path(run), engine=args.engine, wheel=args.wheel, window=window,
                     mapping=mapping) for run in args.runs]
    conditions = Conditions.parse(place=args.place, altitude=args.altitude,
                                  air_temperature=args.air_temperature, surface=args.surface,
                                  snow=args.snow, driver=args.driver,
                                  notes=args.conditions_note)
    with _open(args) as book:
        entry = book.add_entry(setup, logs=logs, note=args.note, when=args.when,
                               conditions=conditions, tags=args.tags)
    # add_entry stamps a new setup row and its entry with one clock reading
    new_setup = entry.setup.created == entry.created
    if args.json:
        return _print_json({"logbook": book.location, "new_setup": new_setup,
                            **entry.to_dict()})
    known = "new" if new_setup else "already in the logbook"
    console.print(f"added entry {entry.id} to {escape(book.location)}: setup "
                  f"{escape(entry.setup.name or '(unnamed)')} {entry.setup.short_hash} ({known}), "
                  f"{len(entry.runs)} run{'s' if len(entry.runs) != 1 else ''}")
    for run in entry.runs:
        shown = ", ".join(f"{label} {_number(run.metrics.get(key), key)}"
                          for key, label in SHOWN_METRICS if key in run.metrics)
        console.print(f"  {escape(run.name)}: {shown or 'no launch metrics'}")
    return 0


def run_log_list(args) -> int:
    with _open(args) as book:
        entries = book.entries()
    if args.json:
        return _print_json({"logbook": book.location,
                            "entries": [entry.to_dict() for entry in entries]})
    if not entries:
        console.print(f"{escape(book.location)}: no entries yet ('cvtlab log add SETUP --run "
                      f"RUN.log' adds one)")
        return 0
    # One line per entry: nothing wraps. In a terminal the note (with the tags) is cut last,
    # with an ellipsis; rich squeezes every no-wrap column alike when a table is too wide, so
    # the note gets a fixed width: what the other columns leave. Piped, notes stay whole.
    rows = [(str(entry.id), entry.when_text, entry.setup_name, entry.setup_hash[:8],
             str(entry.run_count),
             (entry.note.replace("\n", " ") + "".join(f" #{t}" for t in entry.tags)).strip())
            for entry in entries]
    columns = (("ID", "right"), ("when", "left"), ("setup", "left"), ("hash", "left"),
               ("runs", "right"), ("note", "left"))
    widths = [max(len(heading), *(len(row[i]) for row in rows))
              for i, (heading, _) in enumerate(columns)]
    # each cell has one space of padding on either side (none at the table's edges) and one
    # between columns
    others = sum(widths[:-1]) + 3 * (len(columns) - 1)
    full_width = others + widths[-1] + 1
    if console.is_terminal:
        widths[-1] = max(12, min(widths[-1], console.width - others - 1))
    table = new_table(title=f"logbook {escape(book.location)}", title_justify="left",
                  box=_box().SIMPLE_HEAD, pad_edge=False, show_edge=False)
    for (heading, justify), width in zip(columns, widths, strict=True):
        table.add_column(heading, justify=justify, no_wrap=True, width=width,
                         overflow="ellipsis")
    for row in rows:
        table.add_row(*(escape(cell) for cell in row))
    from rich.console import Console

    out = console if console.is_terminal else Console(
        highlight=False, width=max(console.width, full_width))
    out.print(table)
    return 0


def run_log_show(args) -> int:
    with _open(args) as book:
        entry = book.entry(args.entry_id)
    if args.json:
        data = entry.to_dict()
        data["setup"] = entry.setup.to_dict(include_toml=True)
        return _print_json({"logbook": book.location, **data})
    table = new_table(title=f"entry {entry.id} ({escape(book.location)})", show_header=False,
                  title_justify="left")
    table.add_column("field")
    table.add_column("value")
    table.add_row("when", entry.when_text)
    table.add_row("note", escape(entry.note))
    table.add_row("setup", f"{escape(entry.setup.name)} (sha256 {entry.setup.short_hash}...)")
    if entry.tags:
        table.add_row("tags", escape(", ".join(entry.tags)))
    for key, value in entry.conditions.display().items():
        table.add_row(key.replace("_", " "), escape(value))
    table.add_row("added", f"{entry.created.isoformat(sep=' ', timespec='seconds')} UTC")
    console.print(table)
    if entry.runs:
        runs = new_table(title="runs", title_justify="left", box=_box().SIMPLE_HEAD, pad_edge=False)
        for heading in ("ID", "kind", "name", "kB"):
            runs.add_column(heading, justify="left" if heading in ("kind", "name") else "right",
                            no_wrap=heading != "name",
                            min_width=max(len(run.name) for run in entry.runs)
                            if heading == "name" else None)
        for key, label in SHOWN_METRICS:
            runs.add_column(f"{label} ({'s' if key.endswith('_s') else 'rpm'})", justify="right")
        for run in entry.runs:
            runs.add_row(str(run.id), run.kind, escape(run.name), f"{run.size_bytes / 1000:.0f}",
                         *(_number(run.metrics.get(key), key, unit=False)
                           for key, _ in SHOWN_METRICS))
        console.print(runs)
    if args.toml:
        console.print(escape(entry.setup.toml), end="")
    return 0


def run_log_diff(args) -> int:
    from cvtlab.logbook.diff import KEY_METRICS

    with _open(args) as book:
        diff = book.diff(args.old_id, args.new_id)
    if args.json:
        return _print_json({"logbook": book.location, **diff.to_dict()})
    old, new = diff.old_id, diff.new_id
    if diff.same_setup:
        console.print(f"setup: the same in entries {old} and {new}")
    else:
        table = new_table(title=f"setup changes, entry {old} -> {new}", title_justify="left")
        for heading in ("field", f"entry {old}", f"entry {new}", "change"):
            table.add_column(heading)
        for change in diff.setup_changes:
            table.add_row(change.key, escape(change.old or "-"), escape(change.new or "-"),
                          escape(change.delta or ""))
        console.print(table)
    if diff.condition_changes:
        table = new_table(title="condition changes", title_justify="left")
        for heading in ("condition", f"entry {old}", f"entry {new}", "change"):
            table.add_column(heading)
        for change in diff.condition_changes:
            table.add_row(change.key.replace("_", " "), escape(change.old or "-"),
                          escape(change.new or "-"), escape(change.delta or ""))
        console.print(table)
    for comparison in diff.runs:
        table = new_table(title=f"results: {escape(comparison.old_name)} -> "
                            f"{escape(comparison.new_name)} ({comparison.kind}s paired by "
                            f"{comparison.paired_by})", title_justify="left")
        for heading in ("metric", f"entry {old}", f"entry {new}", "change"):
            table.add_column(heading, justify="left" if heading == "metric" else "right")
        shown = {m.metric: m for m in comparison.metrics}
        for key in KEY_METRICS:
            if key in shown:
                metric = shown[key]
                table.add_row(key, _number(metric.old, key), _number(metric.new, key),
                              _signed(metric.delta, key))
        console.print(table)
    if not diff.runs:
        console.print("results: no runs to compare")
    for name in diff.unpaired_runs:
        console.print(f"not compared: {escape(name)}")
    return 0


def run_log_export(args) -> int:
    with _open(args) as book:
        files = book.export(args.entry_id, args.output)
    if args.json:
        return _print_json({"logbook": book.location, "entry": args.entry_id,
                            "files": [str(path) for path in files]})
    console.print(f"entry {args.entry_id} written to {escape(str(args.output))}:")
    for path in files:
        console.print(f"  {escape(path.name)}")
    return 0


__all__ = ["register", "run_log_add", "run_log_diff", "run_log_export", "run_log_list",
           "run_log_show"]


def _box():
    from rich import box

    return box
