"""Driveline (secondary to ground) and vehicle (mass and road load)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from cvtlab.constants import DEG, GRAVITY, INCH
from cvtlab.errors import SetupError
from cvtlab.parts.spec import flag, number, quantity, text

# Added resistance coefficient (force / weight) of the snow under a snowmobile
# track. cvtlab estimates, not measurements: compaction of packed or groomed
# trail costs a few percent of the weight; deep powder, where the track sinks
# and packs the snow, costs several times more. Calibrate against your logs.
SNOW_RESISTANCE = {"none": 0.0, "groomed": 0.015, "packed": 0.025, "powder": 0.12}
#: Speed (m/s) over which the rolling resistance rises from zero at standstill (a tanh).
ROLLING_SMOOTHING = 0.05


@dataclass(frozen=True)
class Driveline:
    """Reduction from the secondary shaft to the wheels (or track drive sprocket)."""

    reduction: float = number("Speed reduction from secondary shaft to wheel/sprocket "
                              "(e.g. 8.32).", minimum=0.0, exclusive_minimum=True)
    wheel_radius: float = quantity("length", "Rolling radius of the tire, or pitch radius of "
                                   "the track drive sprocket.", minimum=0.0,
                                   exclusive_minimum=True, unit="in")
    efficiency: float = number("Mechanical efficiency from secondary shaft to ground.",
                               default=1.0, minimum=0.0, exclusive_minimum=True, maximum=1.0)
    inertia: float = quantity("inertia", "Inertia turning at wheel speed (wheels, axles, "
                              "track), reflected to the wheel axle.", default=0.0,
                              minimum=0.0, unit="kg*m^2")
    source: str = text("Where the numbers come from.")
    estimated: bool = flag("True when the numbers are typical values, not measured.")
    note: str = text("Free text: assumptions and reasons.")


@dataclass(frozen=True)
class Vehicle:
    """Vehicle mass and road load (rolling, aero, grade)."""

    mass: float = quantity("mass", "Vehicle mass with driver.", minimum=0.0,
                           exclusive_minimum=True, unit="lb")
    kind: str = text("'wheeled' or 'snowmobile' (track).", default="wheeled",
                     choices=("wheeled", "snowmobile"))
    rolling_resistance: float = number("Rolling (or track) resistance coefficient: force = "
                                       "coefficient x weight.", default=0.015, minimum=0.0,
                                       maximum=1.0)
    drag_coefficient: float = number("Aerodynamic drag coefficient Cd.", default=0.0,
                                     minimum=0.0, maximum=3.0)
    frontal_area: float = quantity("area", "Frontal area for aero drag.", default=0.0,
                                   minimum=0.0, unit="m^2")
    air_density: float = quantity("density", "Air density.", default=1.225, minimum=0.0,
                                  unit="kg/m^3")
    grade: float = quantity("angle", "Road grade angle (uphill positive).", default=0.0,
                            minimum=-45 * DEG, maximum=45 * DEG, unit="deg")
    snow_condition: str = text("Snowmobiles: 'packed' trail, 'groomed', 'powder' or 'none'; adds "
                               "the snow's resistance coefficient (see SNOW_RESISTANCE).",
                               default="none", choices=tuple(SNOW_RESISTANCE))
    track_speed_drag: float = quantity("linear_damping", "Snowmobiles: track and suspension "
                                       "losses that grow with speed (force per speed).",
                                       default=0.0, minimum=0.0, unit="lbf/mph")
    tire_friction: float | None = number(
        "Peak traction coefficient of the driven tyres (or track) on the surface: the largest "
        "traction force per unit normal load before they spin (docs/tyre.md). Default: none, "
        "a rigid tyre that never spins.", minimum=0.0, exclusive_minimum=True, maximum=3.0,
        optional=True)
    tire_slip_friction: float | None = number(
        "Traction coefficient while the driven tyres spin (sliding; at most tire_friction). "
        "Default: tire_friction.", minimum=0.0, exclusive_minimum=True, maximum=3.0,
        optional=True)
    driven_load_share: float = number(
        "With tire_friction: static share of the weight on the driven wheels (the rear axle; "
        "1 for all-wheel drive or a track, where load transfer changes nothing).",
        default=1.0, minimum=0.0, exclusive_minimum=True, maximum=1.0)
    cg_height: float = quantity("length", "With tire_friction: height of the centre of mass "
                                "above the ground; with wheelbase it sets the load transfer "
                                "onto the rear driven axle, (h / L) (m a + W sin(grade)).",
                                default=0.0, minimum=0.0, unit="in")
    wheelbase: float | None = quantity("length", "With tire_friction and cg_height: distance "
                                       "between the axles.", minimum=0.0,
                                       exclusive_minimum=True, unit="in", optional=True)
    source: str = text("Where the numbers come from.")
    estimated: bool = flag("True when the numbers are typical values, not measured.")
    note: str = text("Free text: assumptions and reasons.")

    def __post_init__(self):
        if self.tire_friction is None:
            extras = {"tire_slip_friction": self.tire_slip_friction is not None,
                      "driven_load_share": self.driven_load_share != 1.0,
                      "cg_height": self.cg_height != 0.0,
                      "wheelbase": self.wheelbase is not None}
            named = [name for name, given in extras.items() if given]
            if named:
                raise SetupError("acts only with a traction-limited tyre: add tire_friction "
                                 "(without it the tyre is rigid and never spins)",
                                 key=f"vehicle.{named[0]}")
            return
        if self.tire_slip_friction is not None and self.tire_slip_friction > self.tire_friction:
            raise SetupError(f"expected a sliding traction coefficient at most the peak "
                             f"tire_friction = {self.tire_friction:g}",
                             key="vehicle.tire_slip_friction", value=self.tire_slip_friction)
        if self.cg_height > 0.0 and self.wheelbase is None:
            raise SetupError("a centre-of-mass height needs the wheelbase for the load "
                             "transfer: add wheelbase", key="vehicle.cg_height",
                             value=f"{self.cg_height / INCH:g} in")

    def resistance_coefficient(self, snow_condition: str | None = None) -> float:
        """Rolling (or track) coefficient plus the snow's, force / weight."""
        snow = self.snow_condition if snow_condition is None else snow_condition
        return self.rolling_resistance + SNOW_RESISTANCE[snow]

    def snow_change_force(self, new_snow: str, snow_condition: str | None = None, *,
                          grade: float | None = None, extra_mass: float = 0.0) -> float:
        """Extra resistance (N) when the vehicle runs from ``snow_condition`` (default its
        own) into ``new_snow``: the change of resistance coefficient x weight x cos(grade)."""
        grade = self.grade if grade is None else grade
        weight = (self.mass + extra_mass) * GRAVITY
        return (self.resistance_coefficient(new_snow)
                - self.resistance_coefficient(snow_condition)) * weight * math.cos(grade)

    def road_load(self, speed, grade: float | None = None, *, extra_mass: float = 0.0,
                  snow_condition: str | None = None):
        """Resisting force (N) at vehicle speed ``speed`` (m/s >= 0).

        rolling/track: C_rr W cos(grade), smoothed to zero at standstill over
        5 cm/s (a tanh, so that a vehicle at rest is not pushed backwards);
        track losses: b v; aero: 1/2 rho Cd A v^2; grade: W sin(grade).
        ``extra_mass`` adds payload (a heavier load case).
        """
        import numpy as np

        grade = self.grade if grade is None else grade
        speed = np.asarray(speed, dtype=float)
        weight = (self.mass + extra_mass) * GRAVITY
        rolling = (self.resistance_coefficient(snow_condition) * weight * math.cos(grade)
                   * np.tanh(speed / ROLLING_SMOOTHING))
        aero = 0.5 * self.air_density * self.drag_coefficient * self.frontal_area * speed**2
        return rolling + self.track_speed_drag * speed + aero + weight * math.sin(grade)
