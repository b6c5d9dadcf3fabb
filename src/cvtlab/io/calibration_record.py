"""The covariance of a calibration, as a ``[calibration]`` record holds it.

``cvtlab calibrate`` writes the fitted parameters (setup fields), their standard errors (text
with units, like every number in a setup) and their correlation matrix::

    parameters = ["primary.deadzone", "engine.torque_scale"]
    standard_errors = ["0.04 mm", "0.0047"]
    correlation = [[1.0, -0.31], [-0.31, 1.0]]

Read here when the setup is loaded, so that a malformed record is an error naming the file
and the key, and used by :mod:`cvtlab.tuning.bands` to put a band on any prediction.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from cvtlab.errors import SetupError, UnitError
from cvtlab.units import to_si


@dataclass(frozen=True)
class Covariance:
    """Fitted parameters' covariance: ``keys``, SI ``standard_errors``, ``correlation``."""

    keys: tuple[str, ...]
    standard_errors: np.ndarray
    correlation: np.ndarray

    @property
    def matrix(self) -> np.ndarray:
        """The covariance matrix (SI units of the parameters)."""
        s = self.standard_errors
        return self.correlation * np.outer(s, s)


def _matrix(raw, size: int, file: str) -> np.ndarray:
    try:
        matrix = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        raise SetupError("expected a square list of lists of numbers", file=file,
                         key="calibration.correlation", value=raw) from None
    if matrix.shape != (size, size) or not np.all(np.isfinite(matrix)):
        raise SetupError(f"expected a finite {size} x {size} matrix (one row per parameter)",
                         file=file, key="calibration.correlation", value=raw)
    if (not np.allclose(matrix, matrix.T, atol=1e-9)
            or np.any(np.abs(np.diag(matrix) - 1) > 1e-9)
            or np.linalg.eigvalsh((matrix + matrix.T) / 2).min() < -1e-6):
        raise SetupError("a correlation matrix is symmetric, positive semi-definite, with "
                         "ones on its diagonal", file=file, key="calibration.correlation",
                         value=raw)
    return matrix


def read_covariance(record: Mapping, file: str = "<setup>") -> Covariance | None:
    """The :class:`Covariance` of a ``[calibration]`` record, or None if it has none."""
    if "parameters" not in record:
        return None
    keys = record["parameters"]
    errors = record.get("standard_errors")
    if not isinstance(keys, list) or not isinstance(errors, list) or len(errors) != len(keys):
        raise SetupError("calibration.parameters and calibration.standard_errors are lists "
                         "of the same length", file=file, key="calibration.standard_errors",
                         value=errors)
    values = [_read_error(key, text, file) for key, text in zip(keys, errors, strict=True)]
    correlation = _matrix(record.get("correlation", np.eye(len(keys)).tolist()), len(keys),
                          file)
    return Covariance(tuple(keys), np.array(values), correlation)


def _dimension(key, file: str) -> str:
    from cvtlab.io.fields import unknown_key
    from cvtlab.io.overrides import table_entry
    from cvtlab.parts import SECTIONS
    from cvtlab.parts.spec import part_fields

    entry = table_entry(str(key))
    section, _, name = str(key).partition(".")
    if entry:
        section, name = entry[0], entry[1]
    if section not in SECTIONS:
        raise unknown_key(file, "calibration.parameters", key, SECTIONS)
    kinds = ("table_list",) if entry else ("quantity",)
    fields = {f.name: f for f in part_fields(SECTIONS[section]) if f.metadata["kind"] in kinds}
    if name not in fields:
        raise unknown_key(file, "calibration.parameters", key, fields)
    if entry:
        keys = fields[name].metadata["keys"]
        if keys.get(entry[3]) in (None, "text", "flag"):
            raise unknown_key(file, "calibration.parameters", key, keys)
        return keys[entry[3]]
    return fields[name].metadata["dimension"]


def _read_error(key, text, file: str) -> float:
    where = f"calibration.standard_errors ({key})"
    dimension = _dimension(key, file)
    try:
        value = to_si(text, dimension)
    except UnitError as exc:
        raise SetupError(str(exc), file=file, key=where, value=text) from None
    if not (math.isfinite(value) and value >= 0):
        raise SetupError("expected a finite standard error >= 0", file=file, key=where,
                         value=text)
    return value
