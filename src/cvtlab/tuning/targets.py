"""Tuning targets: which metric, which relation, which value (``"held_shift=3100 rpm"``).

A metric is computed on one of four tiers, cheapest first:

``batch``   the quasi-static batch (:func:`cvtlab.api.shift_metrics`, thousands of tunes a
            second): engagement, shift-out, held shift and its spread, shift end, rise
``curve``   one quasi-static shift curve per tune (:func:`cvtlab.api.shift_curve`): top
            speed, over-rev at top speed, power-band share, lock-up speed, launch rpm
``launch``  a time-domain full-throttle launch (:func:`cvtlab.api.simulate`) measured by
            :func:`cvtlab.metrics.run_metrics` as a log is: time to 300 wheel rpm
``drag``    a time-domain drag run over a distance: elapsed time

A target reads ``NAME=VALUE UNIT`` (within its tolerance: ``+- TOL UNIT``, default 10 rpm,
0.02 s, 0.05 m/s, 0.005), ``NAME<=VALUE UNIT`` or ``NAME>=VALUE UNIT``; the unit must have
the metric's dimension.

>>> target = parse_target("held_shift=3100 rpm")
>>> target.metric.name, target.relation, round(target.value), target.tolerance
('held_shift_speed_rpm', '=', 3100, 10.0)
>>> parse_target("t300<=2.1 s").metric.name
'time_to_300_wheel_rpm_s'
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from cvtlab.constants import MPH, RPM
from cvtlab.errors import SetupError

TIERS = ("batch", "curve", "launch", "drag")


@dataclass(frozen=True)
class Metric:
    """A metric a target or a sensitivity names: column name (with its unit), the aliases
    a user may type, its dimension, the SI value of one column unit, its tier."""

    name: str
    aliases: tuple
    dimension: str
    per_unit: float  #: SI value of one unit of the column (rpm: pi/30 rad/s)
    tier: str
    tolerance: float  #: default tolerance of an equality target, column units
    meaning: str

    def text(self, value, digits: int | None = None) -> str:
        """``"3100 rpm"``, ``"38.2 mph"``, ``"2.10 s"``, ``"0.62"`` (column units in)."""
        if value is None or not np.isfinite(value):
            return "n/a"
        if self.name.endswith("_rpm"):
            return f"{value:.{0 if digits is None else digits}f} rpm"
        if self.name.endswith("_mps"):
            return f"{value / MPH:.{1 if digits is None else digits}f} mph"
        if self.name.endswith("_s"):
            return f"{value:.{2 if digits is None else digits}f} s"
        return f"{value:.{3 if digits is None else digits}f}"


METRICS = {m.name: m for m in (
    Metric("engagement_speed_rpm", ("engagement", "engage"), "angular_speed", RPM, "batch",
           10.0, "engine speed where the clutch engages (thesis Fig. 13, C)"),
    Metric("shift_out_speed_rpm", ("shift_out", "shiftout"), "angular_speed", RPM, "batch",
           10.0, "engine speed where the ratio leaves the low line (Fig. 13, E)"),
    Metric("held_shift_speed_rpm", ("held_shift", "held", "shift_speed"), "angular_speed", RPM,
           "batch", 10.0, "engine speed held across the shift (median over time, F)"),
    Metric("held_shift_spread_rpm", ("spread", "held_shift_spread"), "angular_speed", RPM,
           "batch", 10.0, "90-10 percentile range of the engine speed across the shift"),
    Metric("shift_end_speed_rpm", ("shift_end",), "angular_speed", RPM, "batch", 10.0,
           "engine speed where the shift reaches the high stop"),
    Metric("shift_rise_rpm", ("shift_rise", "rise"), "angular_speed", RPM, "batch", 10.0,
           "shift-end minus shift-out engine speed: > 0 the shift rises, < 0 it falls"),
    Metric("top_vehicle_speed_mps", ("top_speed", "top"), "speed", 1.0, "curve", 0.05,
           "quasi-static top speed (tractive force = road load)"),
    Metric("overrev_at_top_speed_rpm", ("overrev", "over_rev"), "angular_speed", RPM,
           "curve", 10.0, "engine speed above the power peak at top speed"),
    Metric("power_band_share", ("power_band", "band_share"), "dimensionless", 1.0, "curve",
           0.005, "share of 0..top speed with the engine in its power band"),
    Metric("lock_up_vehicle_speed_mps", ("lock_up", "slip_to"), "speed", 1.0, "curve", 0.05,
           "vehicle speed where the launch slip ends (belt locks on the low line)"),
    Metric("launch_speed_rpm", ("launch",), "angular_speed", RPM, "curve", 10.0,
           "quasi-static launch speed (engine rpm while the belt slips at standstill)"),
    Metric("time_to_300_wheel_rpm_s", ("t300", "time_to_300"), "time", 1.0, "launch", 0.02,
           "time from the throttle opening to 300 wheel rpm (time domain)"),
    Metric("time_domain_lock_up_time_s", ("lock_up_time", "slip_time"), "time", 1.0,
           "launch", 0.02, "time from the throttle opening until the launch slip ends (the "
           "belt locks; time domain)"),
    Metric("drag_time_s", ("drag", "elapsed", "drag_time"), "time", 1.0, "drag", 0.02,
           "elapsed time over the drag distance (time domain)"),
)}

_ALIASES = {alias: m for m in METRICS.values() for alias in (m.name, *m.aliases)}


def metric(name: str, option: str = "--target") -> Metric:
    """The metric called ``name`` (a column name or an alias), else SetupError."""
    from cvtlab.io.fields import unknown_key

    found = _ALIASES.get(name.strip().lower().replace("-", "_"))
    if found is None:
        raise unknown_key("command line", f"{option} {name}", name,
                          sorted({a for m in METRICS.values() for a in m.aliases}))
    return found


@dataclass(frozen=True)
class Target:
    """``metric relation value`` with a tolerance (column units: rpm, m/s, s)."""

    metric: Metric
    relation: str  #: "=", "<=" or ">="
    value: float
    tolerance: float
    text_given: str = ""

    def residual(self, values):
        """Miss in tolerances: 0 inside, signed (value - target) / tolerance outside for
        ``=`` (within +-1 counts as met), the violation for ``<=``/``>=``; NaN stays NaN."""
        values = np.asarray(values, float)
        gap = (values - self.value) / self.tolerance
        if self.relation == "=":
            return gap
        if self.relation == "<=":
            return np.where(np.isnan(gap), np.nan, np.maximum(gap, 0.0))
        return np.where(np.isnan(gap), np.nan, np.minimum(gap, 0.0))

    def met(self, values):
        """Whether each value meets the target (within its tolerance for ``=``)."""
        miss = np.abs(self.residual(values))
        return np.where(np.isnan(miss), False, miss <= (1.0 + 1e-9 if self.relation == "="
                                                         else 1e-12))

    def describe(self) -> str:
        """``"held_shift_speed_rpm = 3100 rpm +- 10 rpm"``."""
        tolerance = f" +- {self.metric.text(self.tolerance)}" if self.relation == "=" else ""
        if self.metric.name.endswith("_mps"):
            tolerance = f" +- {self.tolerance / MPH:.2f} mph" if self.relation == "=" else ""
        return f"{self.metric.name} {self.relation} {self.metric.text(self.value)}{tolerance}"


_TARGET = re.compile(r"^\s*(?P<name>[A-Za-z_][\w-]*)\s*(?P<relation><=|>=|==|=)\s*"
                     r"(?P<value>.+?)(?:\s*(?:\+-|±|\+/-)\s*(?P<tolerance>.+))?\s*$")


def _in_column_units(text: str, found: Metric, option: str) -> float:
    from cvtlab.errors import UnitError
    from cvtlab.units import to_si

    if found.dimension == "dimensionless":
        try:
            return float(text.strip().rstrip("%")) / (100.0 if text.strip().endswith("%")
                                                       else 1.0)
        except ValueError:
            raise SetupError("expected a number (or a percentage)", file="command line",
                             key=option, value=text) from None
    try:
        return to_si(text.strip(), found.dimension) / found.per_unit
    except UnitError as exc:
        raise UnitError(f"{exc.detail} (the {found.name} target needs a unit of "
                        f"{found.dimension.replace('_', ' ')}, e.g. "
                        f"{_example(found)})", file="command line", key=option,
                        value=text.strip()) from None


def _example(found: Metric) -> str:
    return {"angular_speed": "'3100 rpm'", "speed": "'40 mph'", "time": "'2.1 s'"}.get(
        found.dimension, "'0.8'")


def parse_target(text: str, option: str = "--target") -> Target:
    """A :class:`Target` from ``NAME=VALUE UNIT [+- TOL UNIT]``, ``NAME<=VALUE UNIT`` or
    ``NAME>=VALUE UNIT``.

    Raises
    ------
    SetupError
        Naming the option and the text: no relation, an unknown metric (with the known
        names), a value without a unit or of the wrong dimension, a tolerance <= 0.
    """
    match = _TARGET.match(str(text))
    if match is None:
        raise SetupError("expected NAME=VALUE UNIT, NAME<=VALUE UNIT or NAME>=VALUE UNIT, e.g. "
                         "'held_shift=3100 rpm' or 't300<=2.1 s'", file="command line",
                         key=option, value=text)
    found = metric(match.group("name"), option)
    where = f"{option} {found.name}"
    value = _in_column_units(match.group("value"), found, where)
    tolerance = found.tolerance
    if match.group("tolerance"):
        tolerance = _in_column_units(match.group("tolerance"), found, where)
        if not tolerance > 0:
            raise SetupError("expected a tolerance > 0", file="command line", key=where,
                             value=match.group("tolerance"))
    if not math.isfinite(value):
        raise SetupError("expected a finite value", file="command line", key=where,
                         value=text)
    relation = "=" if match.group("relation") in ("=", "==") else match.group("relation")
    return Target(found, relation, float(value), float(tolerance), str(text))


def tiers_of(names) -> list[str]:
    """The tiers needed for these metric names, cheapest first."""
    needed = {METRICS[n].tier for n in names}
    return [t for t in TIERS if t in needed]
