"""The engine torque-curve CSV (the thesis's "spline file"): a header with units.

Accepted headers: ``speed_rpm,torque_lbf_ft`` (unit after the first ``_``,
further ``_`` read as ``*``), ``speed [rpm],torque [N*m]`` or
``speed (rpm),torque (lbf*ft)``.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

from cvtlab.errors import SetupError, UnitError
from cvtlab.units import to_si

_BRACKETED = re.compile(r"^\s*(\w+)\s*[\[(]\s*(.+?)\s*[\])]\s*$")
_ALIASES = {"nm": "N*m", "n_m": "N*m", "lbf_ft": "lbf*ft", "ft_lbf": "ft*lbf", "lb_ft": "lbf*ft",
            "ft_lb": "ft*lbf", "lbf_in": "lbf*in"}


def _column_unit(header: str) -> tuple[str, str]:
    match = _BRACKETED.match(header)
    if match:
        return match.group(1).lower(), match.group(2)
    name, _, unit = header.strip().partition("_")
    unit = _ALIASES.get(unit.lower(), unit.replace("_", "*"))
    return name.lower(), unit


def read_torque_csv(path: Path, *, file: str, key: str) -> tuple[list[float], list[float]]:
    """Return (speeds rad/s, torques N*m) from a torque-curve CSV."""
    shown = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        where = Path(path).resolve()
        hint = "" if str(where) == shown else f" (looked for {where}: a relative name is " \
            "read beside the setup file)"
        raise SetupError(f"torque curve file {shown} not found{hint}", file=file,
                         key=key) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SetupError(f"cannot read torque curve file {shown} ({exc})", file=file,
                         key=key) from None
    # (file line number, cells) of the rows that hold something: comments and blanks skipped,
    # so that a message names the line as an editor shows it
    rows = [(number, row) for number, line in enumerate(text.splitlines(), start=1)
            for row in csv.reader([line]) if row and any(c.strip() for c in row)
            and not row[0].lstrip().startswith("#")]
    if len(rows) < 3:
        raise SetupError("a torque curve CSV needs a header and at least two rows",
                         file=shown, key="header")
    header_line, header = rows[0]
    columns = [_column_unit(h) for h in header]
    names = [name for name, _ in columns]
    if "speed" not in names or "torque" not in names:
        raise SetupError(f"header must name a speed and a torque column with units, e.g. "
                         f"speed_rpm,torque_lbf_ft (got {','.join(header)})", file=shown,
                         key=f"line {header_line} (header)")
    speed_col, torque_col = names.index("speed"), names.index("torque")
    speed_unit, torque_unit = columns[speed_col][1], columns[torque_col][1]
    if not speed_unit or not torque_unit:
        raise SetupError("header columns need units, e.g. speed_rpm,torque_lbf_ft", file=shown,
                         key=f"line {header_line} (header)", value=",".join(header))
    for unit, dimension in ((speed_unit, "angular_speed"), (torque_unit, "torque")):
        try:
            to_si(f"1 {unit}", dimension)
        except UnitError as exc:
            raise UnitError(exc.detail, file=shown, key=f"line {header_line} (header)",
                            value=",".join(header)) from None
    speeds, torques = [], []
    for line, row in rows[1:]:
        try:
            speed_text, torque_text = row[speed_col].strip(), row[torque_col].strip()
            numbers = float(speed_text), float(torque_text)
        except (IndexError, ValueError):
            raise SetupError("expected two numbers", file=shown, key=f"line {line}",
                             value=",".join(row)) from None
        if not all(math.isfinite(x) for x in numbers):
            raise SetupError("expected finite numbers (no nan or inf)", file=shown,
                             key=f"line {line}", value=",".join(row))
        speeds.append(to_si(f"{speed_text} {speed_unit}", "angular_speed"))
        torques.append(to_si(f"{torque_text} {torque_unit}", "torque"))
    return speeds, torques
