"""What several ``cvtlab`` commands share: loading a setup or a log from the command line,
the load options of a run, and comparing several setups."""

from __future__ import annotations

from pathlib import Path

from cvtlab.cli.terminal import console, new_table
from cvtlab.conditions import condition, optional_condition
from cvtlab.errors import SetupError


def load(spec: str, overrides=(), catalogues=()):
    """A setup file path, or the name of a bundled example; ``catalogues``: the
    ``--catalogue`` files part names are also looked up in."""
    from cvtlab.examples import example, list_examples
    from cvtlab.io.setup_file import load_setup

    path = Path(spec)
    if not path.exists() and spec in list_examples():
        return example(spec, overrides, catalogues)
    return load_setup(path, overrides, catalogues)


def parse_option(text: str | None, dimension: str, option: str) -> float | None:
    """A command-line quantity (``"100 lbf*ft"``) -> SI float, with a named error."""
    from cvtlab.errors import UnitError
    from cvtlab.units import to_si

    if text is None:
        return None
    try:
        return to_si(text, dimension)
    except UnitError as exc:
        raise UnitError(exc.detail, file="command line", key=option, value=text) from None


def load_options(args) -> dict:
    """Throttle, grade, payload, snow, mode and direction of a quasi-static run."""
    return dict(throttle=condition("throttle", args.throttle, option="--throttle"),
                grade=optional_condition("grade", args.grade, option="--grade"),
                extra_mass=optional_condition("extra_mass", args.extra_mass,
                                              option="--extra-mass") or 0.0,
                snow_condition=args.snow, mode=args.mode, direction=args.direction)


def compare_runs(args, specs, run, metrics, *, skip_empty=False):
    """Load every setup (``--set`` on all, ``--set-b`` on the second and later), ``run``
    each, and tabulate ``metrics`` of their summaries against the first."""
    results, labels = [], []
    from cvtlab.io.overrides import override_setup

    for index, spec in enumerate(specs):
        setup = load(spec, args.overrides, args.catalogues)
        if index > 0 and args.overrides_b:
            setup = override_setup(setup, args.overrides_b, option="--set-b")
        results.append(run(setup))
        label = setup.name or spec
        if index > 0 and args.overrides_b:
            label += " + " + ", ".join(args.overrides_b)
        labels.append(label)
    rows = []
    for metric in metrics:
        values = [result.summary.get(metric) for result in results]
        if skip_empty and all(v is None for v in values):
            continue
        base = values[0]
        deltas = [None if v is None or base is None else v - base for v in values[1:]]
        rows.append({"metric": metric, "values": values, "differences": deltas})
    return results, labels, rows


def numbers(text: str, option: str, count: int | None = None) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise SetupError("expected comma-separated numbers", file="command line", key=option,
                         value=text) from None
    if count is not None and len(values) != count:
        raise SetupError(f"expected {count} numbers", file="command line", key=option,
                         value=text)
    return values


def pairs(text: str, option: str) -> dict[str, str]:
    """``"a=x,b=y"`` -> {"a": "x", "b": "y"}."""
    found = {}
    for item in text.split(","):
        key, _, value = item.partition("=")
        if not value.strip() or not key.strip():
            raise SetupError("expected NAME=VALUE pairs separated by commas", file="command line",
                             key=option, value=text)
        found[key.strip()] = value.strip()
    return found


def read_log(path: str, args):
    """A log file as a LogRun (:func:`cvtlab.io.logs.read_log`) from the log options."""
    from cvtlab.io.logs import read_log as read

    window = tuple(numbers(args.window, "--window", 2)) if args.window else None
    mapping = pairs(args.map, "--map") if args.map else None
    units = pairs(args.units, "--units") if getattr(args, "units", None) else None
    return read(path, engine=args.engine, wheel=args.wheel, window=window, mapping=mapping,
                units=units)


def print_table(title: str, summary: dict) -> None:
    table = new_table(title=title, show_header=False)
    table.add_column("metric")
    table.add_column("value", justify="right")
    for key, value in summary.items():
        if isinstance(value, float):
            value = f"{value:.6g}"
        table.add_row(key, str(value))
    console.print(table)
