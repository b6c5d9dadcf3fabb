"""Sweeps: metrics over a grid or a Latin hypercube of setup values, resumable.

Each row is a tune of the setup (the values of the varied keys), keyed by a *setup hash*:
SHA-256 of the setup's whole document (:func:`cvtlab.io.toml_writer.setup_to_toml`), the
kind of metrics and the row's values. Rows run in chunks (sized so that one chunk takes about
a second: thousands of quasi-static tunes, a dozen time-domain launches), here or on Dask
(:mod:`cvtlab.tuning.distributed`). With an output file, every finished chunk is appended to
a sidecar ``OUTPUT.rows.jsonl`` (one JSON line per row, flushed and fsynced), so an
interrupted sweep run again skips the hashes already done; the output is written atomically
at the end and the sidecar removed.

>>> import cvtlab
>>> result = cvtlab.sweep("baja-gx9-ch440", ["secondary.helix_angle=30..42 deg step 4"])
>>> result["secondary.helix_angle_deg"].tolist()
[30.0, 34.0, 38.0, 42.0]
>>> bool(np.all(np.diff(result["held_shift_speed_rpm"]) < 0))
True
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import math
import os
import re
from pathlib import Path

import numpy as np

from cvtlab.errors import CvtError, OutputError, SetupError
from cvtlab.results import Result
from cvtlab.tuning.evaluate import BATCH_METRICS, launch_metrics, quasi_static
from cvtlab.tuning.knobs import check_keys, parse_axis, tuned_setup

#: rows per chunk: about a second of work each
CHUNK_ROWS = {"quasi_static": 2500, "time_domain": 12}
TIME_DOMAIN_METRICS = ("time_to_300_wheel_rpm_s", "time_domain_held_shift_speed_rpm",
                       "time_domain_launch_speed_rpm", "time_domain_lock_up_time_s",
                       "time_domain_max_engine_speed_rpm")
OUTPUT_SUFFIXES = (".csv", ".parquet")


class SweepResult(Result):
    """One row per tune: ``setup_hash``, each varied key in its unit, the metrics.

    ``summary``: rows, rows resumed from a sidecar, the varied keys and ranges, the
    metrics' minimum and maximum. :meth:`plot` draws a heatmap or contour of a metric over
    two varied keys.
    """

    def plot(self, path=None, **kwargs):
        """A metric over two varied keys (:func:`cvtlab.plotting.sweep.plot_sweep`)."""
        from cvtlab.plotting.sweep import plot_sweep

        return plot_sweep(self, path, **kwargs)


def setup_hash(setup) -> str:
    """SHA-256 of the setup's document (values and provenance), hex."""
    from cvtlab.io.toml_writer import setup_to_toml

    return hashlib.sha256(setup_to_toml(setup).encode("utf-8")).hexdigest()


def row_hashes(base_hash: str, mode: str, keys, values: np.ndarray) -> list[str]:
    """The setup hash of each row: the base setup's, the metrics kind, the row's values."""
    head = f"{base_hash}|{mode}|" + ",".join(keys)
    return [hashlib.sha256(f"{head}|{','.join(repr(float(v)) for v in row)}".encode())
            .hexdigest()[:24] for row in values]


def points(axes, sample=None, seed: int = 0) -> np.ndarray:
    """Rows x axes of SI values: the full grid (``sample`` None or ``"grid"``) or a Latin
    hypercube of ``"lhs:N"`` points between each axis's bounds."""
    if sample in (None, "grid"):
        grids = [a.grid() for a in axes]
        return np.array(list(itertools.product(*grids)), float).reshape(-1, len(axes))
    match = re.fullmatch(r"\s*lhs\s*:\s*(\d+)\s*", str(sample))
    if match is None or int(match.group(1)) < 1:
        raise SetupError("expected 'grid' or 'lhs:N' (N >= 1 points)", file="command line",
                         key="--sample", value=sample)
    unit = latin_hypercube(int(match.group(1)), len(axes), seed)
    low = np.array([a.low for a in axes])
    found = low + unit * np.array([a.high - a.low for a in axes])
    for j, axis in enumerate(axes):
        if getattr(axis, "integer", False):  # a hole: the nearest whole one
            found[:, j] = np.clip(np.round(found[:, j]), math.ceil(axis.low - 1e-9),
                                  math.floor(axis.high + 1e-9))
    return found


def latin_hypercube(count: int, dimensions: int, seed: int = 0) -> np.ndarray:
    """``count`` x ``dimensions`` points in the unit cube, one in each of ``count`` equal
    slices of every axis (M. D. McKay, R. J. Beckman and W. J. Conover, *Technometrics* 21,
    1979): the draws of :class:`scipy.stats.qmc.LatinHypercube` (``scramble=True``,
    strength 1) for the same seed, without importing :mod:`scipy.stats` (a third of a
    second of a sweep's start).

    >>> np.round(latin_hypercube(3, 2, seed=1), 3).tolist()
    [[0.829, 0.35], [0.619, 0.017], [0.229, 0.859]]
    """
    rng = np.random.default_rng(seed)
    jitter = rng.uniform(size=(count, dimensions))
    slices = np.tile(np.arange(1, count + 1), (dimensions, 1))
    for axis in range(dimensions):
        rng.shuffle(slices[axis, :])
    return (slices.T - jitter) / count


def run_chunk(setup, chunk) -> list[dict]:
    """Metrics of one chunk ``(keys, mode, grade, hashes, values)``: a list of row dicts.
    Module-level, so that Dask can send it to workers."""
    keys, mode, grade, hashes, values = chunk
    found = quasi_static(setup, {k: values[:, j] for j, k in enumerate(keys)}, grade=grade)
    rows = []
    for i, digest in enumerate(hashes):
        row = {"setup_hash": digest, **{k: float(found[k][i]) for k in BATCH_METRICS}}
        if mode == "time_domain":
            try:
                tuned = tuned_setup(setup, dict(zip(keys, values[i], strict=True)))
                row.update(launch_metrics(tuned))
            except CvtError:
                row.update({k: float("nan") for k in TIME_DOMAIN_METRICS})
        rows.append(row)
    return rows


def sidecar_path(output) -> Path:
    """Where a sweep writing ``output`` keeps its finished rows."""
    output = Path(output)
    return output.with_name(output.name + ".rows.jsonl")


def read_sidecar(path: Path) -> dict[str, dict]:
    """Finished rows by hash (a half-written last line, from a crash, is skipped)."""
    done = {}
    if not path.is_file():
        return done
    with path.open(encoding="utf-8") as handle:
        for line in handle:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(row, dict) and "setup_hash" in row:
                done[row["setup_hash"]] = row
    return done


def _append(path: Path, rows) -> None:
    """Append rows as JSON lines in one write, flushed and fsynced."""
    text = "".join(json.dumps(row) + "\n" for row in rows)
    with path.open("a", encoding="utf-8") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())


def sweep(setup, vary, *, sample=None, time_domain: bool = False, output=None,
          workers: int | None = None, scheduler: str | None = None, processes: bool = True,
          chunk_rows: int | None = None, seed: int = 0, grade=None,
          progress: bool = False) -> SweepResult:
    """Metrics over the varied setup keys.

    Parameters
    ----------
    setup : Setup or str
    vary : sequence of str or Axis
        ``"secondary.helix_angle=24..42 deg step 2"``, ``"primary.flyweight_mass=130,134 g"``
        (any float-valued setup key; :func:`cvtlab.tuning.knobs.parse_axis`).
    sample : str, optional
        ``"grid"`` (default: every combination) or ``"lhs:N"``.
    time_domain : bool
        Also run a 10 s time-domain launch per row (time to 300 wheel rpm, held shift in
        time, ...).
    output : path, optional
        ``.csv`` or ``.parquet`` (pandas and pyarrow: the ``sweep`` extra), written
        atomically at the end; its sidecar makes the sweep resumable.
    workers, scheduler, processes
        Dask: a local cluster of ``workers`` processes, or a scheduler address.
    chunk_rows : int, optional
        Rows per chunk (default :data:`CHUNK_ROWS`).
    seed : int
        Of the Latin hypercube.
    progress : bool or callable
        A rich progress bar, or ``progress(done, total, description)`` called after every
        chunk with the rows done (:mod:`cvtlab.tuning.progress`; what it raises stops the
        sweep, the finished chunks kept in the sidecar).

    Returns
    -------
    SweepResult
    """
    from cvtlab.atomic import check_output
    from cvtlab.tuning.distributed import map_chunks
    from cvtlab.tuning.progress import Progress

    if isinstance(setup, str):
        from cvtlab.examples import example

        setup = example(setup)
    if isinstance(vary, str):
        vary = [vary]
    axes = [a if hasattr(a, "key") else parse_axis(a, setup) for a in vary]
    if not axes:
        raise SetupError("give at least one --vary KEY=LOW..HIGH UNIT step STEP",
                         file="command line", key="--vary")
    check_keys(axes)
    if output is not None:
        check_output(output, OUTPUT_SUFFIXES, "--output")
    mode = "time_domain" if time_domain else "quasi_static"
    keys = [a.key for a in axes]
    values = points(axes, sample, seed)
    hashes = row_hashes(setup_hash(setup), mode, keys, values)
    sidecar = sidecar_path(output) if output is not None else None
    done = read_sidecar(sidecar) if sidecar is not None else {}
    resumed = sum(1 for h in hashes if h in done)
    first = {h: i for i, h in reversed(list(enumerate(hashes)))}
    todo = [first[h] for h in dict.fromkeys(hashes) if h not in done]
    size = chunk_rows or CHUNK_ROWS[mode]
    chunks = [(keys, mode, grade, [hashes[i] for i in todo[k:k + size]],
               values[todo[k:k + size]]) for k in range(0, len(todo), size)]
    with Progress(progress, len(todo), f"sweep of {len(values)} tunes ({mode})") as bar, \
            contextlib.closing(map_chunks(run_chunk, chunks, shared=setup, workers=workers,
                                          scheduler=scheduler, processes=processes)) as runs:
        for _, rows in runs:
            if sidecar is not None:
                _append(sidecar, rows)
            done.update({row["setup_hash"]: row for row in rows})
            bar.advance(len(rows))
    result = _result(setup, axes, values, hashes, done, mode, resumed, sample)
    if output is not None:
        write_sweep(result, output)
        sidecar.unlink(missing_ok=True)
    return result


def _result(setup, axes, values, hashes, done, mode, resumed, sample) -> SweepResult:
    names = list(BATCH_METRICS) + (list(TIME_DOMAIN_METRICS) if mode == "time_domain" else [])
    columns = {"setup_hash": np.array(hashes, dtype=object)}
    for j, axis in enumerate(axes):
        columns[axis.column] = np.asarray(axis.display(values[:, j]), float)
    for name in names:
        columns[name] = np.array([_float(done[h].get(name)) for h in hashes], float)
    summary = {"setup": setup.name, "rows": len(hashes), "resumed_rows": resumed,
               "mode": mode, "sample": sample or "grid",
               "varied": {a.key: [a.text(a.low, 6), a.text(a.high, 6)] for a in axes}}
    for name in names:
        finite = columns[name][np.isfinite(columns[name])]
        summary[f"{name}_range"] = ([float(finite.min()), float(finite.max())]
                                    if finite.size else None)
    meta = {"solver": "sweep", "setup": setup.name, "axes": [a.column for a in axes],
            "keys": [a.key for a in axes], "units": [a.unit for a in axes]}
    return SweepResult(columns=columns, summary=summary, meta=meta)


def _float(value) -> float:
    return float("nan") if value is None else float(value)


def write_sweep(result: SweepResult, path) -> Path:
    """Write the sweep as CSV (always available) or Parquet (pandas + pyarrow), atomically."""
    from cvtlab.atomic import atomic_path, write_text

    path = Path(path)
    if path.suffix.lower() == ".csv":
        return write_text(path, result.to_csv_text())
    try:
        import pandas  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError:
        raise OutputError(f"--output {path}: Parquet needs pandas and pyarrow "
                          "(pip install 'cvtlab[sweep]'); or write .csv") from None
    frame = result.to_dataframe()
    with atomic_path(path) as tmp:
        frame.to_parquet(tmp, index=False)
    return path
