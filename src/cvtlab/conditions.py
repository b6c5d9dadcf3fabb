"""Run conditions: the quantities a run is asked for, one validation each, used everywhere.

A grade, a payload, a duration, a target speed or distance... can come from a setup file,
a Python call or a command-line option; each has one entry in :data:`CONDITIONS` with its
dimension and its physical range, and :func:`condition` is the only reader. So ``--grade
"-500 %"`` is refused by ``simulate`` exactly as by ``shift-curve`` and as
``vehicle.grade`` is in a setup file, and the message shows the value as it was written.

Values are SI floats or strings with units (``"30 s"``, ``"500 ft"``, ``"200 lb"``);
grades also as a percentage (``"10 %"`` = 10 m rise per 100 m run) and fractions such as a
throttle as ``0.8`` or ``"80 %"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from cvtlab.constants import DEG
from cvtlab.errors import SetupError, UnitError
from cvtlab.parts.spec import in_range, range_text

#: The longest run the time-domain solver accepts, s (1 h of simulated time: a long cruise
#: or an endurance loop; the output grid coarsens so that memory stays bounded).
MAX_DURATION = 3600.0


@dataclass(frozen=True)
class Condition:
    """One run condition: its dimension, range (SI) and the unit it is shown in."""

    name: str
    dimension: str
    doc: str
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    exclusive_maximum: bool = False
    unit: str | None = None

    @property
    def meta(self) -> dict:
        return {"dimension": self.dimension, "minimum": self.minimum, "maximum": self.maximum,
                "exclusive_minimum": self.exclusive_minimum,
                "exclusive_maximum": self.exclusive_maximum, "unit": self.unit}


def _grade_condition() -> Condition:
    """The grade of a run: the same range as ``vehicle.grade`` in a setup file."""
    from cvtlab.parts.driveline import Vehicle
    from cvtlab.parts.spec import part_fields

    meta = next(f.metadata for f in part_fields(Vehicle) if f.name == "grade")
    return Condition("grade", "angle", "road grade (uphill positive)", meta["minimum"],
                     meta["maximum"], unit="deg")


CONDITIONS: dict[str, Condition] = {c.name: c for c in (
    _grade_condition(),
    Condition("extra_mass", "mass", "payload added to the vehicle", 0.0, unit="lb"),
    Condition("extra_force", "force", "extra resistance on the vehicle (negative: a push)",
              unit="lbf"),
    Condition("extra_inertia", "inertia", "inertia added at the wheel axle", 0.0,
              unit="kg*m^2"),
    Condition("duration", "time", "length of the run", 0.0, MAX_DURATION,
              exclusive_minimum=True, unit="s"),
    Condition("output_step", "time", "spacing of the output grid", 0.0, 60.0,
              exclusive_minimum=True, unit="s"),
    Condition("distance", "length", "distance to run (drag race)", 0.0,
              exclusive_minimum=True, unit="ft"),
    Condition("speed", "speed", "vehicle speed to hold", 0.0, exclusive_minimum=True,
              unit="mph"),
    Condition("step_time", "time", "time of the load step", 0.0, MAX_DURATION,
              exclusive_minimum=True, unit="s"),
    Condition("step_grade", "angle", "grade added at the load step", -90 * DEG, 90 * DEG,
              exclusive_minimum=True, exclusive_maximum=True, unit="deg"),
    Condition("step_force", "force", "resistance added at the load step", unit="lbf"),
    Condition("throttle", "dimensionless", "throttle opening", 0.0, 1.0,
              exclusive_minimum=True),
    Condition("throttle_point", "dimensionless", "throttle in a table", 0.0, 1.0),
    Condition("time_point", "time", "a time in a table", 0.0, MAX_DURATION, unit="s"),
    Condition("torque", "torque", "constant engine torque", 0.0, exclusive_minimum=True,
              unit="lbf*ft"),
    Condition("engine_speed", "angular_speed", "engine speed", 0.0, exclusive_minimum=True,
              unit="rpm"),
    Condition("shift_speed", "angular_speed", "engine speed at which a gearbox upshifts",
              0.0, exclusive_minimum=True, unit="rpm"),
    Condition("shift_time", "time", "time with no drive during a gear change", 0.0, 10.0,
              unit="s"),
    Condition("shift_time_constant", "time", "time constant of the lag shift model", 0.0,
              60.0, exclusive_minimum=True, unit="s"),
    Condition("driven_damping", "rotational_damping", "viscous resistance on the driven "
              "shaft", 0.0, unit="N*m*s/rad"),
    Condition("sheave_damping", "linear_damping", "moving-sheave damping", 0.0,
              exclusive_minimum=True, unit="N*s/m"),
)}


def _fraction(text: str) -> float:
    """``"0.8"``, ``"80 %"`` or ``"80 percent"`` as a float."""
    raw = text.strip().replace("%", " percent")
    try:
        return float(raw)
    except ValueError:
        pass
    from cvtlab import units

    try:
        return units.to_si(raw, "dimensionless")
    except UnitError:
        pass
    try:
        return float(units.registry().Quantity(raw).to("").magnitude)
    except Exception:  # pint raises many kinds for garbage; all mean "not a fraction"
        raise UnitError("expected a fraction such as 0.8 or '80 %'") from None


def condition(name: str, value, *, option: str | None = None) -> float:
    """The run condition ``name`` as a checked SI float.

    Parameters
    ----------
    name : str
        A key of :data:`CONDITIONS`.
    value : float or str
        SI float, or a string with units (grades also ``"10 %"``, fractions ``"80 %"``).
    option : str, optional
        The command-line option it came from; messages then name it.

    Raises
    ------
    SetupError
        Not a finite quantity of the right dimension, or outside the physical range; the
        message names ``option`` (or ``name``) and the value as given.

    Examples
    --------
    >>> round(condition("grade", "10 %"), 6)
    0.099669
    >>> condition("grade", "-500 %")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    cvtlab.errors.SetupError: grade: out of range; expected >= -45 deg and <= 45 deg (got '-500 %')
    """
    from cvtlab.units import to_si

    spec = CONDITIONS[name]
    key = option or name
    file = "command line" if option else None
    try:
        if isinstance(value, bool):
            raise UnitError("expected a number or a quantity string, not true/false")
        if isinstance(value, int | float):
            number = float(value)
            if not math.isfinite(number):
                raise UnitError(f"{value!r} is not a finite number")
        elif not isinstance(value, str):
            raise UnitError(f"expected a quantity string, got {type(value).__name__}")
        elif spec.dimension == "dimensionless":
            number = _fraction(value)
        elif spec.dimension == "angle" and value.strip().endswith(("%", "percent")):
            number = math.atan(_fraction(value))
        else:
            number = to_si(value, spec.dimension)
        if not math.isfinite(number):
            raise UnitError(f"{value!r} is not a finite number")
    except UnitError as exc:
        raise SetupError(exc.detail, file=file, key=key, value=value) from None
    if not in_range(number, spec.meta):
        raise SetupError(f"out of range; expected {range_text(spec.meta)}", file=file, key=key,
                         value=value)
    return number


def optional_condition(name: str, value, *, option: str | None = None) -> float | None:
    """:func:`condition`, passing None through."""
    return None if value is None else condition(name, value, option=option)
