"""``cvtlab`` entry point: argument parsing, exit codes, error reporting.

Exit codes: 0 success, 2 user error (a message, no traceback), 1 internal error.
"""

from __future__ import annotations

import argparse
import contextlib
import sys

EXIT_OK, EXIT_INTERNAL, EXIT_USER = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that exits 2 with a one-line message (its default too, kept explicit)."""

    def error(self, message):
        self.print_usage(sys.stderr)
        sys.stderr.write(f"cvtlab: error: {message}\n")
        raise SystemExit(EXIT_USER)


def _positive_int(text: str) -> int:
    """argparse type: a whole number >= 1 (argparse names the option in its message)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") \
            from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value}")
    return value


def _add_set(parser):
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help='override a setup value, e.g. --set "secondary.helix_angle=28 deg" '
                             "(repeatable; validated like the file)")


def _add_load_options(parser):
    parser.add_argument("--throttle", default="1", help='throttle fraction, e.g. 0.8 or "80 %%"')
    parser.add_argument("--grade", help='road grade, e.g. "5 deg" or "10 %%" (default: setup)')
    parser.add_argument("--extra-mass", help='payload added to the vehicle, e.g. "200 lb"')
    parser.add_argument("--snow", choices=("none", "groomed", "packed", "powder"),
                        help="snowmobiles: snow condition (default: setup)")
    parser.add_argument("--mode", choices=("accelerate", "steady"), default="accelerate",
                        help="full-throttle acceleration (default) or steady speed under the "
                             "road load")
    parser.add_argument("--direction", choices=("up", "down"), default="up",
                        help="upshift (default) or backshift (helix friction hysteresis)")


def _add_log_options(parser):
    parser.add_argument("--window", help="start,end in the log's time units (default: the log's "
                                         "row in a tunes.csv beside it, else the whole log)")
    parser.add_argument("--engine", help="engine speed channel (Terps format; default: the "
                                         "tunes.csv beside the log, else RPM3)")
    parser.add_argument("--wheel", help="wheel speed channel (Terps format; default: the "
                                        "tunes.csv beside the log, else RPM2)")
    parser.add_argument("--map", help="generic CSV: column mapping, e.g. "
                                      "time=t_ms,engine_speed=rpm,wheel_speed=wheel_rpm")
    parser.add_argument("--units", help="generic CSV: units of columns whose header has none, "
                                        "e.g. time=ms,engine_speed=rpm")


def build_parser() -> argparse.ArgumentParser:
    from cvtlab import __version__
    from cvtlab.cli.sim_commands import add_scenario_options

    parser = _Parser(prog="cvtlab", description="Model, simulate and tune rubber V-belt CVTs.")
    parser.add_argument("--version", action="version", version=f"cvtlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    sub.add_parser("examples", help="list the bundled example setups")

    p = sub.add_parser("example", help="write a bundled example setup to a file")
    p.add_argument("name")
    p.add_argument("-o", "--output", help="file to write (default: print to the terminal)")

    p = sub.add_parser("check", help="validate a setup and print its geometry and engine summary")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    _add_set(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")

    p = sub.add_parser("fixed-ratio", help="the thesis's fixed-ratio model: RPM vs time")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    _add_set(p)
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

    p = sub.add_parser("shift-curve", help="quasi-static shift curve: engine rpm vs vehicle "
                                          "speed from the clutch hardware")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    _add_set(p)
    _add_load_options(p)
    p.add_argument("--csv", help="write the curve's points to this CSV file")
    p.add_argument("--plot", help="write the thesis-style plot (.png or .html)")
    p.add_argument("--force-map", help="write the clutch force map plot (.png or .html)")
    p.add_argument("--belt-plot", help="write belt tension / slip margin vs speed (.png/.html)")
    p.add_argument("--json", action="store_true", help="print summary and points as JSON")

    p = sub.add_parser("compare", help="compare setups: overlaid shift curves and a table of "
                                       "metric differences")
    p.add_argument("setups", nargs="+", help="setup files or bundled example names; with one "
                                             "setup, --set-b makes the second")
    _add_set(p)
    p.add_argument("--set-b", dest="overrides_b", action="append", default=[],
                   metavar="KEY=VALUE", help="override applied to the second (and later) setups")
    _add_load_options(p)
    add_scenario_options(p, load_options=False)
    p.add_argument("--plot", help="write the overlaid shift curves, or with --scenario the "
                                  "overlaid runs (.png or .html)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")

    p = sub.add_parser("simulate", help="time-domain run: launch, drag race, hill, load step, "
                                        "throttle table or cruise, with a shifting, slipping "
                                        "CVT")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    _add_set(p)
    add_scenario_options(p, default="launch")
    p.add_argument("--csv", help="write the time series (10 ms) to this CSV file")
    p.add_argument("--plot", help="write the 2x2 run plot (.png or .html)")
    p.add_argument("--json", action="store_true", help="print summary and metadata as JSON")
    p.add_argument("--compare-log", action="append", default=[], metavar="LOG",
                   help="overlay a logged run and compare its metrics (repeatable)")
    _add_log_options(p)

    p = sub.add_parser("gearbox", help="the same engine and vehicle with an N-speed gearbox, "
                                       "against the CVT (thesis section 2.1.2)")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    _add_set(p)
    p.add_argument("--ratios", help="gear ratios, comma-separated, e.g. 3.9,2.4,1.5,0.9 "
                                    "(default: 4 gears spanning the CVT's range)")
    p.add_argument("--shift-speed", help='upshift engine speed, e.g. "3600 rpm"')
    p.add_argument("--shift-time", default="0.3 s", help='time with no drive per shift')
    p.add_argument("--duration", default="30 s", help="length of the acceleration run")
    p.add_argument("--csv", help="write the gearbox run to this CSV file")
    p.add_argument("--plot", help="write the gearbox-vs-CVT plot (.png or .html)")
    p.add_argument("--json", action="store_true", help="print the comparison as JSON")

    p = sub.add_parser("log-metrics", help="launch metrics of a logged run (the same ones as "
                                           "a simulation's)")
    p.add_argument("logs", nargs="+", help="logger files (Terps format, or CSV with --map)")
    _add_log_options(p)
    p.add_argument("--reduction", default="8.32", help="secondary-to-wheel reduction "
                                                       "(for the CVT ratio)")
    p.add_argument("--ratio-range", default=None,
                   help="CVT ratio range for the shifting band, e.g. 3.9,0.9")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")

    p = sub.add_parser("calibrate", help="fit uncertain physical parameters to logged "
                                         "launches and write the calibrated setup")
    p.add_argument("setup", help="setup TOML file or the name of a bundled example")
    p.add_argument("logs", nargs="+", help="logged runs (Terps format, or CSV with --map); a "
                                           "tunes.csv beside them gives each its window and "
                                           "tune")
    p.add_argument("--fit", required=True, metavar="KEY[,KEY...]",
                   help="parameters to fit, e.g. belt.friction,primary.deadzone "
                        "(see the README for the list)")
    p.add_argument("--bounds", action="append", default=[], metavar="KEY=LOW,HIGH",
                   help='bounds with units, e.g. "primary.deadzone=0 mm,6 mm" (repeatable)')
    p.add_argument("-o", "--output", required=True, help="calibrated setup to write (.toml)")
    p.add_argument("--plot", help="measured vs simulated runs (.png or .html)")
    p.add_argument("--json", action="store_true", help="print the fit as JSON")
    p.add_argument("--max-evaluations", type=_positive_int, default=200,
                   help="limit on model evaluations (default 200)")
    p.add_argument("--no-tunes", action="store_true",
                   help="ignore a tunes.csv beside the logs (all runs use the setup as given)")
    _add_set(p)
    _add_log_options(p)

    p = sub.add_parser("example-logs", help="the bundled calibration logs (Terps Racing 2024): "
                                            "list them, or copy them to a folder")
    p.add_argument("-o", "--output", help="folder to copy them to")

    from cvtlab.cli import log_commands, parts_commands

    log_commands.register(sub)
    parts_commands.register(sub)

    p = sub.add_parser("demo", help="run the main job on a bundled example into a folder")
    p.add_argument("-o", "--output", default="cvtlab-demo", help="folder (default cvtlab-demo)")
    p.add_argument("--example", default="thesis-arctic-cat-2004", help="bundled example")
    return parser


def _exit_on_sigterm() -> None:
    """SIGTERM ends the command like Ctrl-C does: unwinding, so that atomic writers remove
    their temporary files (exit status 143 = 128 + SIGTERM)."""
    import signal

    def handler(signum, frame):
        raise SystemExit(128 + signum)

    try:
        signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (embedded use): leave signals alone
        pass


def main(argv=None) -> int:
    _exit_on_sigterm()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error (exit 2)
        return exc.code if isinstance(exc.code, int) else EXIT_USER
    if args.command is None:
        parser.print_help()
        return EXIT_USER
    from cvtlab.errors import CvtError

    try:
        from cvtlab.cli import commands, sim_commands, tune_commands

        if getattr(args, "func", None) is not None:  # registered by the module that owns it
            with _warnings_as_lines():
                return args.func(args) or EXIT_OK
        name = "run_" + args.command.replace("-", "_")
        handler = next(getattr(module, name) for module in (sim_commands, tune_commands,
                                                            commands) if hasattr(module, name))
        with _warnings_as_lines():
            return handler(args) or EXIT_OK
    except CvtError as exc:
        _print_error(str(exc))
        return EXIT_USER
    except KeyboardInterrupt:
        _print_error("interrupted")
        return EXIT_INTERNAL
    except BrokenPipeError:
        return EXIT_OK
    except Exception:
        import traceback

        traceback.print_exc()
        _print_error("internal error: this is a bug in cvtlab; please report it with the "
                     "traceback above")
        return EXIT_INTERNAL


@contextlib.contextmanager
def _warnings_as_lines():
    """Print cvtlab's warnings as ``warning: ...`` lines on stderr (no source path)."""
    import warnings

    from cvtlab.errors import CvtWarning

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always", CvtWarning)
        try:
            yield
        finally:
            others = []
            for item in seen:
                if issubclass(item.category, CvtWarning):
                    _print_warning(str(item.message))
                else:
                    others.append(item)
    for item in others:
        warnings.warn_explicit(item.message, item.category, item.filename, item.lineno)


def _print_warning(message: str) -> None:
    from rich.console import Console
    from rich.markup import escape

    Console(stderr=True, highlight=False, soft_wrap=True).print(
        f"[bold yellow]warning:[/] {escape(message)}")


def _print_error(message: str) -> None:
    from rich.console import Console
    from rich.markup import escape

    Console(stderr=True, highlight=False, soft_wrap=True).print(
        f"[bold red]error:[/] {escape(message)}")


if __name__ == "__main__":
    raise SystemExit(main())
