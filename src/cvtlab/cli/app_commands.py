"""``cvtlab app``: the tuner's web app in a browser. Public API only; the app is
:mod:`cvtlab.app` (the ``app`` extra)."""

from __future__ import annotations

import importlib.util

from cvtlab.cli.common import load
from cvtlab.cli.options import add_set
from cvtlab.cli.terminal import console
from cvtlab.errors import CvtError

LOOPBACK = ("127.0.0.1", "localhost", "::1")
DEFAULT_SETUP = "baja-gx9-ch440"


def _check_port(text: str) -> int:
    import argparse

    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port from 1 to 65535, got {port}")
    return port


def run_app(args) -> int:
    missing = [name for name in ("dash", "plotly") if importlib.util.find_spec(name) is None]
    if missing:
        raise CvtError(f"the web app needs {' and '.join(missing)}: pip install 'cvtlab[app]'")
    from cvtlab.app import create_app

    spec = args.setup or DEFAULT_SETUP
    app = create_app(load(spec, args.overrides), label=spec, db=args.db)
    if args.host not in LOOPBACK:
        console.print(f"[bold yellow]warning:[/] listening on {args.host}: anyone who can "
                      "reach this computer can use the app (it has no login)")
    console.print(f"cvtlab app on http://{args.host}:{args.port}/ (Ctrl-C to stop)")
    try:
        app.run(host=args.host, port=args.port, debug=False)
    except OSError as exc:
        raise CvtError(f"--port {args.port}: cannot listen on {args.host}:{args.port} "
                       f"({exc.strerror or exc}); try another --port") from None
    return 0


def register(sub) -> None:
    """Add ``cvtlab app`` to the ``cvtlab`` parser."""
    p = sub.add_parser("app", help="the tuner's web app: setup, shift curve with sliders, "
                                   "launch/drag/hill, logs, A/B, logbook, tune sheet")
    p.add_argument("setup", nargs="?", help="setup TOML file or the name of a bundled example "
                                            "(default: baja-gx9-ch440)")
    add_set(p)
    p.add_argument("--port", type=_check_port, default=8050, help="port (default 8050)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this computer only)")
    p.add_argument("--db", metavar="PATH|URL",
                   help="logbook: an SQLite file or a postgresql:// URL (default: the "
                        "cvtlab log default file)")
    p.set_defaults(func=run_app)
