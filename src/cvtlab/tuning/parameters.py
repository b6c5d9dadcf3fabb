"""The setup values a calibration may fit, their default bounds, and how to set them.

Only physical quantities that cannot be measured on the bench (or that the bench measured
poorly) are listed; tune hardware (helix angle, springs, flyweights, preload) is not, so a
calibration never absorbs a tune into a fudge factor and a calibrated setup predicts other
tunes without refitting.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from cvtlab.constants import DEG, RPM
from cvtlab.errors import SetupError


@dataclass(frozen=True)
class Parameter:
    """A fittable setup value: key, dimension, default SI bounds, display unit, why."""

    key: str
    dimension: str
    low: float
    high: float
    unit: str
    log_scale: bool
    meaning: str

    def display(self, value: float) -> float:
        """SI value -> number in :attr:`unit`."""
        if self.dimension == "dimensionless":
            return float(value)
        from cvtlab.units import from_si

        return from_si(value, self.dimension, self.unit)

    def text(self, value: float, digits: int = 4) -> str:
        """SI value -> quantity string for a setup file (``"3.2 mm"``)."""
        from cvtlab.units import format_quantity

        return format_quantity(value, self.dimension, self.unit or None, digits)


PARAMETERS = {p.key: p for p in (
    Parameter("belt.friction", "dimensionless", 0.1, 1.2, "", False,
              "belt-sheave friction coefficient: engagement slip, clamp capacity"),
    Parameter("primary.deadzone", "length", 0.0, 8e-3, "mm", False,
              "sheave travel before the faces touch the belt: when and how hard it grabs"),
    Parameter("primary.sheave_damping", "linear_damping", 100.0, 3e4, "N*s/m", True,
              "resistance of the shift to its rate: the belt sliding radially in the "
              "sheaves as its pitch radius changes"),
    Parameter("primary.sheave_friction", "force", 0.0, 300.0, "lbf", False,
              "moving-sheave sliding friction: upshift/backshift hysteresis"),
    Parameter("engine.torque_scale", "dimensionless", 0.5, 1.5, "", False,
              "the whole engine torque curve x this (restrictor, air, wear)"),
    Parameter("engine.inertia", "inertia", 5e-3, 0.15, "kg*m^2", True,
              "engine rotating inertia: how fast the engine spins up"),
    Parameter("vehicle.rolling_resistance", "dimensionless", 0.0, 0.2, "", False,
              "rolling resistance coefficient (surface, tyres)"),
    Parameter("vehicle.drag_coefficient", "dimensionless", 0.0, 2.0, "", False,
              "aerodynamic drag coefficient"),
    Parameter("driveline.efficiency", "dimensionless", 0.5, 1.0, "", False,
              "gearbox and axle efficiency"),
    Parameter("secondary.helix_friction", "dimensionless", 0.0, 0.4, "", False,
              "cam button friction on the helix: shift hysteresis"),
    Parameter("secondary.helix_radius", "length", 0.025, 0.06, "mm", False,
              "radius of the helix cam buttons (hard to measure: 36.96 vs 46.04 mm on a GX9)"),
    Parameter("secondary.torque_share", "dimensionless", 0.05, 1.0, "", False,
              "share of the belt torque through the moving sheave and helix"),
    Parameter("engine.governor_band", "angular_speed", 50 * RPM, 2000 * RPM, "rpm", False,
              "mechanical governor's regulation band below the no-load speed: how much "
              "torque the governor takes away at high rpm under load"),
    Parameter("engine.governor_exponent", "dimensionless", 0.5, 4.0, "", False,
              "shape of the governor's torque cut over its band"),
    Parameter("engine.governor_time_constant", "time", 0.01, 0.5, "s", True,
              "response time of the mechanical governor (flyweights, linkage, throttle): "
              "how far a fast-rising engine overshoots into the governor's band"),
    Parameter("secondary.torsion_hole_pitch", "angle", 2 * DEG, 40 * DEG, "deg", False,
              "torsion pretension per hole (a Gaged secondary's pitch is not published)"),
    Parameter("vehicle.tire_friction", "dimensionless", 0.2, 1.5, "", False,
              "peak traction coefficient of the driven tyres on the surface (J. Y. Wong, "
              "Theory of Ground Vehicles, table 1.3: dry earth road 0.68, gravel 0.6, dry "
              "asphalt 0.8-0.9): when the wheels break loose at the grab"),
    Parameter("vehicle.tire_slip_friction", "dimensionless", 0.1, 1.5, "", False,
              "traction coefficient of the spinning tyres, at most tire_friction (bound it "
              "below the peak when both are fitted; Wong: dry earth 0.65, gravel 0.55)"),
    Parameter("vehicle.driven_load_share", "dimensionless", 0.3, 1.0, "", False,
              "static share of the weight on the driven (rear) wheels"),
    Parameter("vehicle.cg_height", "length", 0.1, 1.0, "in", False,
              "centre-of-mass height: load transfer onto the rear driven wheels"),
)}
#: Entries of a list of tables (``primary.ramp[2].angle``): any index, these bounds.
ENTRY_PARAMETERS = {p.key: p for p in (
    Parameter("primary.ramp[].length", "length", 0.2e-3, 40e-3, "mm", False,
              "length of a ramp segment (where the ramp's slope changes)"),
    Parameter("primary.ramp[].angle", "angle", -60 * DEG, 60 * DEG, "deg", False,
              "surface angle of a straight ramp segment (the flyweight force per omega^2)"),
)}


def parameter(key: str, bounds=None) -> Parameter:
    """The :class:`Parameter` for ``key``, optionally with other SI ``bounds``."""
    from cvtlab.io.overrides import table_entry

    entry = table_entry(key)
    pattern = f"{entry[0]}.{entry[1]}[].{entry[3]}" if entry else None
    if pattern in ENTRY_PARAMETERS:
        found = dataclasses.replace(ENTRY_PARAMETERS[pattern], key=key)
    elif key in PARAMETERS:
        found = PARAMETERS[key]
    else:
        raise SetupError("not a calibration parameter; fittable: " + ", ".join(
            [*PARAMETERS, *(k.replace("[]", "[i]") for k in ENTRY_PARAMETERS)]),
            key="--fit", value=key)
    if bounds is None:
        return found
    low, high = (float(b) for b in bounds)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise SetupError("expected bounds low < high", key=f"{key} bounds", value=bounds)
    if found.log_scale and low <= 0:
        raise SetupError("a log-scaled parameter needs bounds > 0", key=f"{key} bounds",
                         value=bounds)
    return dataclasses.replace(found, low=low, high=high)


def value_of(setup, key: str) -> float:
    """Current SI value of ``section.field`` (with the simulation's defaults filled in)."""
    from cvtlab.io.overrides import table_entry

    entry = table_entry(key)
    if entry:
        section, name, index, sub = entry
        items = getattr(getattr(setup, section), name) or ()
        if index >= len(items) or sub not in items[index]:
            raise SetupError(f"the setup has no {key}", key=key)
        return float(items[index][sub])
    section, name = key.split(".", 1)
    value = getattr(getattr(setup, section), name)
    if value is None and key == "primary.sheave_damping":
        from cvtlab.solvers.simulate_model import SHEAVE_DAMPING

        return SHEAVE_DAMPING
    if value is None and key == "vehicle.tire_slip_friction":
        value = setup.vehicle.tire_friction  # a spinning tyre's default: the peak
    if value is None:
        raise SetupError("the setup has no value here to start from; set one first (--set "
                         f"{key}=...)", key=key)
    return float(value)
