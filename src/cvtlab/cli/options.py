"""Options shared by several commands (``--set``, the load, the log channels)."""

from __future__ import annotations

import argparse


def positive_int(text: str) -> int:
    """argparse type: a whole number >= 1 (argparse names the option in its message)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") \
            from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {value}")
    return value


def add_set(parser):
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help='override a setup value, e.g. --set "secondary.helix_angle=28 deg" '
                             "or a catalogue part, --set primary.spring=gaged-purple "
                             "(repeatable; validated like the file)")
    parser.add_argument("--catalogue", dest="catalogues", action="append", default=[],
                        metavar="FILE",
                        help="a parts catalogue of your own (.csv with units in the column "
                             "names, or .toml) for part names in the setup or in --set; "
                             "repeatable")


def add_load_options(parser):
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


def add_log_options(parser):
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
