"""cinder-cvt 1.2.0 on its reference case as one whole process: the peer side of the
whole-process comparison in ``bench_peer.py``.

cinder-cvt is CC BY-NC 4.0: it is installed in a separate benchmark environment and only
called through its documented API (``peers/cinder-cvt/README.md`` in the shared reference
folder); none of its code is copied here and it is never a cvtlab dependency.

The run does what cinder needs to produce its full result table: import, validate and
decode the case document (this compiles its flyweight map), ``case.system.run(...)`` and
``project_simulation_result`` (the 10 ms report table). It prints one JSON document: the
phase timings, the size of the report table and cinder's own metrics and summary (the
table itself is not printed, just as ``cvtlab simulate --json`` prints no columns).

    python benchmarks/peer_cinder_process.py [--case PATH]

``bench_peer.py`` imports :func:`load_case`, :func:`run_case` and :func:`trajectory` for its
in-process (warm) comparison, so both comparisons run cinder the same way.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: The shared reference case, beside the repository: ``<repo>/../shared/peers/cinder-cvt/``.
DEFAULT_CASE = REPO.parent / "shared" / "peers" / "cinder-cvt" / "reference_b.json"
RPM = 30 / math.pi


def load_case(path: Path):
    """Validate and decode cinder's composed case document (the first decode in a process
    compiles its flyweight map)."""
    from cinder.contracts import decode_simulation_case_document, validate_simulation_case_document

    document = json.loads(Path(path).read_text())
    report = validate_simulation_case_document(document)
    if not report.is_valid:
        raise SystemExit(f"cinder rejects {path}: {report}")
    return decode_simulation_case_document(document)


def run_case(case) -> dict:
    """cinder's transient run and its projection to the report table (its full output)."""
    from cinder.contracts import project_simulation_result

    result = case.system.run(time_span=case.time_span, initial_state=case.initial_state,
                             initial_mode=case.initial_mode, settings=case.integrator_settings,
                             reporting_settings=case.reporting_settings)
    return project_simulation_result(result)


def trajectory(projected: dict) -> dict:
    """The report-table columns the comparison uses, named as cvtlab names them."""
    import numpy as np

    columns = {c["key"]: np.asarray(c["values"], dtype=float)
               for c in projected["report_table"]["columns"]}
    return {
        "time_s": columns["time_s"],
        "engine_speed_rpm": columns["state.primary_angular_speed"] * RPM,
        "vehicle_speed_mps": columns["vehicle.speed"],
        "cvt_ratio": columns["geometry.effective_ratio_secondary_over_primary"],
        "distance_m": columns["vehicle.distance"],
        # contact slip at the primary (NaN before the belt is in contact)
        "slip_speed_mps": np.abs(columns["contact.primary_relative_speed"]),
    }


def _plain(value):
    """JSON fallback for numpy scalars/arrays and other odd values in cinder's dicts."""
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", type=Path, default=DEFAULT_CASE,
                        help="cinder's reference_b.json (default: %(default)s)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    import cinder.contracts  # noqa: F401  (timed apart from the decode)

    imported = time.perf_counter()
    case = load_case(args.case)
    decoded = time.perf_counter()
    projected = run_case(case)
    done = time.perf_counter()
    table = projected["report_table"]["columns"]
    document = {
        "tool": "cinder-cvt",
        "case": str(args.case),
        "timings_s": {"import": imported - start, "validate_decode": decoded - imported,
                      "run_and_project": done - decoded, "total_in_process": done - start},
        "report_table": {"columns": len(table), "rows": len(table[0]["values"])},
        "metrics": projected.get("metrics"),
        "summary": projected.get("summary"),
    }
    json.dump(document, sys.stdout, indent=1, default=_plain)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
