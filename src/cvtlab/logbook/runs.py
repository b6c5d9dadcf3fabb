"""Runs before they are stored: logged files read and measured, simulated results serialised.

Everything here happens *before* the database transaction opens, so a malformed file
stops an add before a single row is written, and the write lock is held only for the
inserts. A logged file is read with the same readers and rules as ``cvtlab log-metrics``
(:func:`~cvtlab.io.logs.read_terps_log`, :func:`~cvtlab.io.logs.read_csv_log`, the window
and channels of its row in a ``tunes.csv`` beside it) and stored byte for byte.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tempfile
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path

from cvtlab.errors import CvtError, SetupError
from cvtlab.logbook.errors import LogbookError
from cvtlab.logbook.hashing import sha256_hex

TERPS_FORMAT = "terps logger CSV"
SIMULATION_FORMAT = "simulation CSV"


@dataclasses.dataclass(frozen=True)
class LogInput:
    """A logged file to store, and how to read it.

    Attributes
    ----------
    path : pathlib.Path or None
        The file on disk (``None`` with ``content``).
    content : bytes or None
        The file's bytes when it is not on disk (an upload); see :meth:`from_bytes`.
    name : str or None
        Name to store it under (default: the file name).
    engine, wheel : str
        Terps channels of engine and wheel speed.
    window : tuple of float or None
        ``(t_start, t_end)`` in the log's time units; default: the file's row in a
        ``tunes.csv`` beside it, else the whole log.
    mapping : dict or None
        Generic CSV: ``{"time": "t_ms", "engine_speed": "rpm", "wheel_speed": "w"}``
        (read with :func:`~cvtlab.io.logs.read_csv_log`); None: Terps format.
    idle_rpm : float or None
        Terps format: the engine's idle for the drop-out and launch rules; default: the
        file's row in a ``tunes.csv`` beside it, else its most frequent reading (give it
        for an upload, which has no ``tunes.csv`` beside it).
    """

    path: Path | None = None
    content: bytes | None = None
    name: str | None = None
    engine: str = "RPM3"
    wheel: str = "RPM2"
    window: tuple[float, float] | None = None
    mapping: Mapping[str, str] | None = None
    idle_rpm: float | None = None

    @classmethod
    def from_bytes(cls, name: str, content: bytes, **options) -> LogInput:
        """A log that is not on disk (a web upload): its name, its bytes, read options."""
        return cls(content=bytes(content), name=name, **options)

    @property
    def display_name(self) -> str:
        """The name the run is stored under."""
        return self.name or (self.path.name if self.path is not None else "log")


@dataclasses.dataclass(frozen=True)
class RunPayload:
    """One run ready to insert: bytes, checksum, how it was read, its metrics."""

    kind: str
    name: str
    format: str
    content: bytes
    read_options: dict
    metrics: dict
    summary: dict

    @property
    def sha256(self) -> str:
        return sha256_hex(self.content)


def jsonable(value):
    """``value`` with numpy scalars as floats, tuples as lists and NaN/inf as None.

    JSON has no NaN and PostgreSQL's JSON type refuses it, so an unreached metric
    (``time_to_400_wheel_rpm_s``: NaN) is stored as null.

    Examples
    --------
    >>> jsonable({"a": float("nan"), "b": (1.5, 2)})
    {'a': None, 'b': [1.5, 2]}
    """
    if hasattr(value, "tolist") and not isinstance(value, str | bytes):
        value = value.tolist()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


def safe_name(name: str, what: str = "run") -> str:
    """A stored run name that is a plain file name (export writes a file of that name)."""
    text = str(name).strip()
    if not text or text in (".", "..") or Path(text).name != text or "\\" in text \
            or text in ("setup.toml", "entry.json"):
        raise LogbookError(f"{what} name {name!r} is not a plain file name (or is reserved: "
                           f"setup.toml, entry.json)")
    return text


def _as_log_input(item) -> LogInput:
    if isinstance(item, LogInput):
        return item
    if isinstance(item, str | Path):
        return LogInput(path=Path(item))
    raise TypeError(f"logs: expected a path or a LogInput, got {type(item).__name__}")


def _tunes_row(path: Path) -> dict | None:
    """The row naming ``path`` in a ``tunes.csv`` beside it, as ``cvtlab log-metrics`` reads."""
    from cvtlab.io.logs import read_tunes

    tunes = path.parent / "tunes.csv"
    if not tunes.is_file():
        return None
    return next((row for row in read_tunes(tunes) if Path(row["path"]).name == path.name), None)


def _read(log: LogInput, path: Path):
    """``(LogRun, read_options)`` of the file at ``path`` (the original or a copy)."""
    from cvtlab.io.logs import read_csv_log, read_terps_log

    window = tuple(float(w) for w in log.window) if log.window is not None else None
    if log.mapping is not None:
        run = read_csv_log(path, dict(log.mapping), window=window)
        return run, {"reader": "csv", "mapping": dict(log.mapping),
                     "window": list(window) if window else None,
                     "window_source": "given" if window else "whole log"}
    engine, wheel, source = log.engine, log.wheel, "given" if window else "whole log"
    row = _tunes_row(path) if window is None and log.content is None else None
    if row is not None:
        window, engine, wheel = row["window_ms"], row["engine_rpm_header"], row["wheel_rpm_header"]
        source = "tunes.csv"
    run = read_terps_log(path, engine=engine, wheel=wheel, window=window, idle_rpm=log.idle_rpm)
    return run, {"reader": "terps", "engine": engine, "wheel": wheel,
                 "window": list(window) if window else None, "window_source": source,
                 "idle_rpm": run.meta.get("idle_rpm"), "idle_source": run.meta.get("idle_source")}


def _renamed(exc: SetupError, temporary: Path, name: str) -> SetupError:
    """The reader's error about a temporary copy, told about the upload's name instead."""
    file = exc.file if exc.file != str(temporary) else name
    return SetupError(exc.detail, file=file, key=exc.key, value=exc.value)


def metrics_of(run, setup) -> dict:
    """:func:`~cvtlab.metrics.run_metrics` with the setup's reduction and ratio range (JSON).

    A run without a wheel speed has no launch metrics: ``{}``.
    """
    from cvtlab.metrics import run_metrics

    columns = getattr(run, "columns", {})
    if not all(name in columns for name in ("time_s", "engine_speed_rpm", "wheel_speed_rpm")):
        return {}
    ratio_range = (setup.ratio_range.low_ratio, setup.ratio_range.high_ratio)
    return jsonable(run_metrics(run, reduction=setup.driveline.reduction,
                                ratio_range=ratio_range))


def log_payload(item, setup) -> RunPayload:
    """Read, check and measure one logged file.

    Raises
    ------
    SetupError
        The file is missing, unreadable or malformed (names the file and what is wrong).
    """
    log = _as_log_input(item)
    name = safe_name(log.display_name, "log")
    if log.content is not None:
        content = log.content
        with tempfile.TemporaryDirectory(prefix="cvtlab-log-") as folder:
            temporary = Path(folder) / name
            temporary.write_bytes(content)
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    run, options = _read(log, temporary)
            except SetupError as exc:
                raise _renamed(exc, temporary, name) from None
        for warning in caught:  # told about the upload's name, not the temporary copy
            warnings.warn(str(warning.message).replace(str(temporary), name),
                          warning.category, stacklevel=3)
    else:
        path = Path(log.path)
        if not path.is_file():
            raise SetupError("log file not found", file=str(path))
        try:
            content = path.read_bytes()
        except OSError as exc:
            raise SetupError(f"cannot read the log file ({exc.strerror})", file=str(path)) \
                from None
        run, options = _read(log, path)
    fmt = "CSV" if log.mapping is not None else TERPS_FORMAT
    return RunPayload(kind="log", name=name, format=fmt, content=content,
                      read_options=jsonable(options), metrics=metrics_of(run, setup),
                      summary=jsonable(run.summary))


def simulation_payload(result, name: str, setup) -> RunPayload:
    """A simulated result: its CSV text, summary and launch metrics.

    ``result`` needs ``.summary`` (dict) and ``.to_csv_text()``; with ``.columns`` it gets
    the same launch metrics as a logged run, so the two compare in ``log diff``.
    """
    if not (hasattr(result, "summary") and callable(getattr(result, "to_csv_text", None))):
        raise LogbookError(f"simulation {name!r}: expected a result with .summary and "
                           f".to_csv_text() (a cvtlab simulation result), got "
                           f"{type(result).__name__}")
    try:
        metrics = metrics_of(result, setup)
    except CvtError:
        metrics = {}  # a sweep or a fixed-ratio run has no launch to measure
    meta = getattr(result, "meta", {}) or {}
    options = {"scenario": meta.get("scenario") or meta.get("name"), "solver": meta.get("solver")}
    summary = jsonable(dict(result.summary))
    json.dumps(summary)  # refuses early what the database would refuse mid-transaction
    return RunPayload(kind="simulation", name=name, format=SIMULATION_FORMAT,
                      content=result.to_csv_text().encode("utf-8"),
                      read_options=jsonable(options), metrics=metrics, summary=summary)


def simulation_names(simulations) -> list[tuple[str, object]]:
    """``(name, result)`` pairs: a mapping's keys, else each result's scenario, made unique."""
    if isinstance(simulations, Mapping):
        pairs = [(str(k), v) for k, v in simulations.items()]
    else:
        pairs = []
        for result in simulations:
            meta = getattr(result, "meta", {}) or {}
            pairs.append((str(meta.get("scenario") or meta.get("name") or "simulation"), result))
    out, seen = [], {}
    for base, result in pairs:
        base = base[:-4] if base.endswith(".csv") else base
        seen[base] = seen.get(base, 0) + 1
        stem = base if seen[base] == 1 else f"{base}-{seen[base]}"
        out.append((f"{stem}.csv", result))
    return out


def prepare_runs(setup, logs: Iterable = (), simulations=()) -> list[RunPayload]:
    """All runs of an add, read and checked; raises before anything is written.

    Raises
    ------
    SetupError
        A malformed log (naming the file).
    LogbookError
        Two runs with the same name, or a simulation that is not a result.
    """
    payloads = [log_payload(item, setup) for item in logs]
    payloads += [simulation_payload(result, name, setup)
                 for name, result in simulation_names(simulations)]
    names = [p.name for p in payloads]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise LogbookError(f"two runs named {twice[0]!r} in one entry; rename one (runs are "
                           f"exported as files of their name)")
    return payloads


__all__ = ["LogInput", "RunPayload", "jsonable", "log_payload", "metrics_of", "prepare_runs",
           "safe_name", "simulation_names", "simulation_payload"]
