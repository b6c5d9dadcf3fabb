"""Result objects: named arrays with units in their names, plus summary metrics.

Every solver returns a subclass of :class:`Result`. Column names carry their
unit (``engine_speed_rpm``, ``time_s``); ``summary`` holds scalar metrics with
the unit in the key as well. ``plot()`` only forwards to :mod:`cvtlab.plotting`.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from cvtlab.atomic import write_text


def jsonable(value):
    """``value`` with numpy arrays and scalars as lists and floats, NaN/inf as None."""
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


@dataclass
class Result:
    """Named arrays (all the same length) and summary metrics.

    Attributes
    ----------
    columns : dict of str to numpy.ndarray
        Time series or sweep columns; each name ends with its unit.
    summary : dict of str to float or str
        Scalar metrics; numeric keys end with their unit.
    meta : dict
        Provenance: setup name, solver, options.
    """

    columns: dict[str, np.ndarray]
    summary: dict[str, object] = field(default_factory=dict)
    meta: dict[str, object] = field(default_factory=dict)

    def __post_init__(self):
        lengths = {name: len(values) for name, values in self.columns.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"columns differ in length: {lengths}")
        self.columns = {name: np.asarray(values) for name, values in self.columns.items()}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0

    @property
    def column_names(self) -> list[str]:
        return list(self.columns)

    def to_dataframe(self):
        """Return the columns as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.columns)

    def to_csv_text(self) -> str:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        names = self.column_names
        writer.writerow(names)
        for row in zip(*(self.columns[n] for n in names), strict=True):
            writer.writerow([f"{v:.10g}" if isinstance(v, float | np.floating) else v
                             for v in row])
        return buffer.getvalue()

    def to_csv(self, path) -> None:
        """Write the columns to ``path`` as CSV, atomically."""
        write_text(path, self.to_csv_text())

    def to_dict(self, include_columns: bool = True) -> dict:
        out = {"summary": jsonable(self.summary), "meta": jsonable(self.meta)}
        if include_columns:
            out["columns"] = {k: jsonable(v) for k, v in self.columns.items()}
        return out

    def to_json(self, path=None, include_columns: bool = True) -> str:
        """Return (and optionally write atomically) the result as JSON."""
        text = json.dumps(self.to_dict(include_columns), indent=2)
        if path is not None:
            write_text(path, text + "\n")
        return text
