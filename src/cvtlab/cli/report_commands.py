"""``cvtlab report``: the tune sheet of a setup, as self-contained HTML or PDF. Public API
only; the content is :mod:`cvtlab.report`."""

from __future__ import annotations

from pathlib import Path

from cvtlab.atomic import check_output
from cvtlab.cli.common import load, read_log
from cvtlab.cli.options import add_log_options, add_set
from cvtlab.cli.terminal import console
from cvtlab.errors import OutputError


def run_report(args) -> int:
    import importlib.util

    from cvtlab.report import SUFFIXES, build_sheet, write_sheet

    check_output(args.output, SUFFIXES, "-o")
    if importlib.util.find_spec("matplotlib") is None:
        raise OutputError(f"-o {args.output}: the tune sheet's plots need matplotlib: "
                          "pip install 'cvtlab[plot]'")
    setup = load(args.setup, args.overrides)
    previous = load(args.previous) if args.previous else None
    logs = [read_log(path, args) for path in args.logs]
    sheet = build_sheet(setup, logs=logs, log_labels=[Path(p).name for p in args.logs],
                        previous=previous,
                        previous_label=Path(args.previous).name if args.previous else "previous")
    write_sheet(sheet, args.output)
    console.print(f"wrote {args.output}")
    return 0


def register(sub) -> None:
    """Add ``cvtlab report`` to the ``cvtlab`` parser."""
    p = sub.add_parser("report", help="the tune sheet: the tune, predicted engagement, shift "
                                      "and top speed, the shift curve and launch with logs "
                                      "laid over them, calibration, changes (HTML or PDF)")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    add_set(p)
    p.add_argument("-o", "--output", required=True, metavar="SHEET.html|SHEET.pdf",
                   help="the sheet to write (.html: one self-contained page; .pdf)")
    p.add_argument("--log", dest="logs", action="append", default=[], metavar="RUN",
                   help="a logged run laid over the launch and measured (repeatable)")
    p.add_argument("--previous", metavar="OLD.toml",
                   help="the tune before this one (a setup file or a bundled example): the "
                        "sheet lists the changed fields and predictions")
    add_log_options(p)
    p.set_defaults(func=run_report)
