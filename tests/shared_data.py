"""Where the tests find reference data: one rule, relative to the repository.

The project's read-only reference folder ``shared/`` (the thesis, the validation cases, the
Terps 2024 logs) sits beside the checkout, ``<repo>/../shared``. Where it is absent (a clone
elsewhere) the tests that need the *full* logger files skip; the launch windows of the nine
calibration runs ship with the package (``cvtlab.examples.example_logs()``), so every test of
the measured runs still runs on those.
"""

from __future__ import annotations

from pathlib import Path

from cvtlab.examples import example_logs

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
#: The whole logger files with their tunes.csv, if the shared folder is present.
TERPS_FULL = SHARED / "validation" / "terps-2024"
HAS_TERPS_FULL = (TERPS_FULL / "tunes.csv").is_file()
#: The bundled launch windows (always present).
TERPS_BUNDLED = example_logs()
#: The full files where present, else the bundled windows.
TERPS = TERPS_FULL if HAS_TERPS_FULL else TERPS_BUNDLED
