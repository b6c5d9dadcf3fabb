"""Prediction bands: the calibration's uncertainty carried to any predicted metric.

A calibrated setup's ``[calibration]`` record lists the fitted parameters with their
standard errors and correlations (written by ``cvtlab calibrate``)::

    parameters = ["primary.deadzone", "engine.torque_scale"]
    standard_errors = ["0.04 mm", "0.0047"]
    correlation = [[1.0, -0.31], [-0.31, 1.0]]

A metric ``m(p)`` predicted by the model is linearised about the fitted parameters ``p``:
``var(m) = J C Jᵀ`` with ``J = ∂m/∂p`` by central differences of whole model runs (one
standard error either side, so the step is on the scale the data pinned the parameter to,
but at most a twentieth of the parameter's physical range and within its bounds: an
error larger than that belongs to a parameter the data do not pin, and a step of a whole
error would leave the range where the model is linear in it)
and ``C`` the fit's covariance. This is first-order (delta-method) propagation, the same
linearisation the fit's standard errors come from (Bates and Watts, *Nonlinear Regression
Analysis*, 1988, section 2.3); it says how far the calibration alone leaves a prediction
uncertain, not how far the model's physics is from the car.

>>> import cvtlab
>>> from cvtlab.io.calibration_record import Covariance
>>> setup = cvtlab.example("baja-gx9-ch440")
>>> covariance = Covariance(("engine.torque_scale",), np.array([0.01]), np.eye(1))
>>> def held(setup):
...     return {"held_shift_speed_rpm": cvtlab.shift_curve(setup).summary[
...         "held_shift_speed_rpm"]}
>>> band = prediction_bands(setup, held, covariance=covariance)["held_shift_speed_rpm"]
>>> 0 < band.standard_error < 100
True
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cvtlab.errors import SetupError
from cvtlab.io.calibration_record import Covariance, read_covariance

#: the longest difference step, as a fraction of the parameter's physical range
STEP_OF_RANGE = 0.05


@dataclass(frozen=True)
class Band:
    """A predicted value with its one-standard-error band (same unit as the metric)."""

    value: float
    standard_error: float

    def text(self, unit: str = "", digits: int = 0) -> str:
        """``"3210 +- 30 rpm"``."""
        unit_text = f" {unit}" if unit else ""
        return f"{self.value:.{digits}f} +- {self.standard_error:.{digits}f}{unit_text}"


def _unit_of(name: str) -> tuple[str, int]:
    """Display unit and digits from a metric name's unit suffix (``_rpm``, ``_s``)."""
    for suffix, unit, digits in (("_rpm", "rpm", 0), ("_mph", "mph", 1), ("_s", "s", 2),
                                 ("_m", "m", 1), ("_lbf", "lbf", 0), ("_n", "N", 0)):
        if name.endswith(suffix):
            return unit, digits
    return "", 3


def band_text(name: str, band: Band) -> str:
    """The band as text with the unit its metric name carries."""
    unit, digits = _unit_of(name)
    return band.text(unit, digits)


def covariance_record(keys, standard_errors, correlation) -> dict:
    """The ``[calibration]`` entries for a covariance (SI errors -> text with units)."""
    from cvtlab.tuning.parameters import parameter

    return {
        "parameters": list(keys),
        "standard_errors": [parameter(k).text(e, 3) if parameter(k).unit else f"{e:.3g}"
                            for k, e in zip(keys, standard_errors, strict=True)],
        "correlation": [[round(float(c), 4) for c in row] for row in np.asarray(correlation)],
    }


def calibration_covariance(setup) -> Covariance | None:
    """The covariance a calibrated setup carries, or None (not calibrated, or calibrated
    before covariances were recorded)."""
    file = str(setup.path) if getattr(setup, "path", None) is not None else "<setup>"
    return read_covariance(setup.calibration or {}, file)


def prediction_bands(setup, evaluate: Callable, *, covariance: Covariance | None = None
                     ) -> dict[str, Band]:
    """Each metric of ``evaluate(setup)`` with its band from the calibration's covariance.

    Parameters
    ----------
    setup : Setup
        A calibrated setup (its ``[calibration]`` record has ``parameters``,
        ``standard_errors`` and ``correlation``), or any setup with ``covariance`` given.
    evaluate : callable
        ``evaluate(setup) -> {metric name: float}``; called ``2 n + 1`` times for ``n``
        parameters. Metrics that are None or not finite at any step get no band (NaN
        standard error is never returned: such metrics are left out).
    covariance : Covariance, optional
        Instead of the setup's own.

    Returns
    -------
    dict of str to Band

    Raises
    ------
    SetupError
        If the setup carries no covariance and none is given.
    """
    from cvtlab.io.overrides import with_values
    from cvtlab.tuning.parameters import parameter, value_of

    covariance = covariance or calibration_covariance(setup)
    if covariance is None:
        raise SetupError("this setup has no calibration covariance: bands come from "
                         "'cvtlab calibrate' (its [calibration] record lists parameters, "
                         "standard_errors and correlation)", key="calibration.parameters")
    centre = evaluate(setup)
    names = [n for n, v in centre.items() if _finite(v)]
    jacobian = np.zeros((len(names), len(covariance.keys)))
    usable = np.ones(len(names), dtype=bool)
    for j, (key, error) in enumerate(zip(covariance.keys, covariance.standard_errors,
                                         strict=True)):
        if error == 0:
            continue
        value = value_of(setup, key)
        # one standard error either side, kept inside the parameter's physical bounds; a
        # parameter the data do not pin has an error on the scale of its whole range, and
        # a step that long leaves the linear range: at most STEP_OF_RANGE of the range
        bound = parameter(key)
        step = min(error, STEP_OF_RANGE * (bound.high - bound.low))
        up, down = min(value + step, bound.high), max(value - step, bound.low)
        if not up > down:
            continue
        sides = [evaluate(with_values(setup, {key: x})) for x in (up, down)]
        for i, name in enumerate(names):
            high, low = sides[0].get(name), sides[1].get(name)
            if _finite(high) and _finite(low):
                jacobian[i, j] = (high - low) / (up - down)
            else:
                usable[i] = False
    variance = np.einsum("ij,jk,ik->i", jacobian, covariance.matrix, jacobian)
    return {name: Band(float(centre[name]), float(math.sqrt(max(var, 0.0))))
            for name, var, ok in zip(names, variance, usable, strict=True) if ok}


def _finite(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and \
        math.isfinite(value)
