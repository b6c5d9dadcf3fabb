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


def build_parser() -> argparse.ArgumentParser:
    """The ``cvtlab`` parser: each command module registers its own subcommands, with
    ``set_defaults(func=handler)``."""
    from cvtlab import __version__
    from cvtlab.cli import (
        app_commands,
        commands,
        curve_commands,
        log_commands,
        metrics_commands,
        parts_commands,
        report_commands,
        sim_commands,
        tune_commands,
        tuning_commands,
    )

    parser = _Parser(prog="cvtlab", description="Model, simulate and tune rubber V-belt CVTs.")
    parser.add_argument("--version", action="version", version=f"cvtlab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for module in (commands, curve_commands, sim_commands, metrics_commands, tune_commands,
                   tuning_commands, log_commands, parts_commands, report_commands,
                   app_commands):
        module.register(sub)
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
    args.argv = list(sys.argv[1:] if argv is None else argv)  # provenance of outputs
    from cvtlab.errors import CvtError

    try:
        with _warnings_as_lines():
            return args.func(args) or EXIT_OK
    except CvtError as exc:
        _print_error(str(_as_typed(exc, args)))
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


def _as_typed(exc, args):
    """A setup error about a field the command line set shows the value as typed and names
    the option; one whose value is an SI float shows it in its field's unit."""
    from cvtlab.errors import SetupError

    if not isinstance(exc, SetupError) or not exc.key:
        return exc
    from cvtlab.io.fields import as_typed

    for option, attribute in (("--set", "overrides"), ("--set-b", "overrides_b")):
        for item in getattr(args, attribute, None) or ():
            key, _, value = str(item).partition("=")
            if key.strip() == exc.key:
                return as_typed(exc, exc.file or option, {exc.key: value.strip()})
    return as_typed(exc, exc.file) if isinstance(exc.value, float) else exc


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
            others, printed = [], set()
            for item in seen:
                if not issubclass(item.category, CvtWarning):
                    others.append(item)
                elif str(item.message) not in printed:  # check runs a curve and a launch
                    printed.add(str(item.message))
                    _print_warning(str(item.message))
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
