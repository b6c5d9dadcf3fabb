"""Make the bundled copy of the Terps Racing 2024 calibration logs.

The calibration logs in ``shared/validation/terps-2024`` (MIT licence, copyright 2024 Yehoshua
Halle) are 1-1.4 MB each; the package ships only their launch windows: every row whose
``Interval`` (ms) lies within ``t_start - 2000 .. t_end + 1000`` of ``tunes.csv``, the
header line unchanged, byte for byte. ``tunes.csv`` and ``LICENSE`` are copied as they are
(the windows keep their ``Interval`` values, so the table still applies).

Usage: ``python scripts/trim_terps_logs.py SOURCE_FOLDER TARGET_FOLDER``
"""

from __future__ import annotations

import csv
import shutil
import sys
from pathlib import Path

BEFORE_MS, AFTER_MS = 2000, 1000


def trim(source: Path, target: Path) -> None:
    target.mkdir(parents=True, exist_ok=True)
    with (source / "tunes.csv").open(newline="") as handle:
        tunes = list(csv.DictReader(handle))
    for row in tunes:
        start, end = float(row["t_start"]) - BEFORE_MS, float(row["t_end"]) + AFTER_MS
        lines = (source / row["logfile"]).read_text(encoding="utf-8").splitlines(keepends=True)
        kept = [lines[0]] + [line for line in lines[1:]
                             if start <= float(line.split(",", 1)[0]) <= end]
        (target / row["logfile"]).write_text("".join(kept), encoding="utf-8")
    for name in ("tunes.csv", "LICENSE"):
        shutil.copyfile(source / name, target / name)


if __name__ == "__main__":
    trim(Path(sys.argv[1]), Path(sys.argv[2]))
