"""The belt and the layout (centre distance)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from cvtlab.errors import SetupError
from cvtlab.parts.spec import flag, number, quantity, text


@dataclass(frozen=True)
class Belt:
    """Rubber V-belt. Give its pitch (cord-line) length or its outside length."""

    mass: float = quantity("mass", "Mass of the whole belt (centrifugal tension m' v^2).",
                           minimum=0.0, exclusive_minimum=True, unit="lb")
    friction: float = number("Coefficient of friction, belt on sheave face.", default=0.3,
                             minimum=0.0, exclusive_minimum=True, maximum=2.0)
    pitch_length: float | None = quantity("length", "Length at the pitch (cord) line.",
                                          minimum=0.0, exclusive_minimum=True, unit="in",
                                          optional=True)
    outside_length: float | None = quantity(
        "length", "Outside circumference; pitch length = outside - 2 pi cord_depth.",
        minimum=0.0, exclusive_minimum=True, unit="in", optional=True)
    thrust_model: str = text(
        "Belt closure under load: 'uniform' (thrust per radian of wrap equal on both sheaves, "
        "F_p/theta_p = F_s/theta_s, the no-load balance kept under load) or 'creep' "
        "(Euler/capstan creep theory: the primary's idle arc carries the tight tension, so "
        "F_p/F_s rises with torque).", default="uniform", choices=("uniform", "creep"))
    cord_depth: float = quantity("length", "Depth of the cord (pitch) line below the belt's "
                                 "outer surface.", default=0.0, minimum=0.0, unit="in")
    top_width: float | None = quantity("length", "Width across the top of the belt.",
                                       minimum=0.0, unit="in", optional=True)
    thickness: float | None = quantity("length", "Height of the belt section.", minimum=0.0,
                                       unit="in", optional=True)
    source: str = text("Where the numbers come from.")
    estimated: bool = flag("True when the numbers are typical values, not measured.")
    note: str = text("Free text: assumptions and reasons.")

    def __post_init__(self):
        if (self.pitch_length is None) == (self.outside_length is None):
            raise SetupError("give exactly one of belt.pitch_length and belt.outside_length",
                             key="belt.pitch_length",
                             value=(self.pitch_length, self.outside_length))

    @property
    def length(self) -> float:
        """Pitch-line length, m (exact for an open belt: the wraps add up to 2 pi)."""
        if self.pitch_length is not None:
            return self.pitch_length
        return self.outside_length - 2.0 * math.pi * self.cord_depth

    @property
    def mass_per_length(self) -> float:
        """kg/m, for the centrifugal tension m' v^2."""
        return self.mass / self.length


@dataclass(frozen=True)
class Layout:
    """Where the clutches sit."""

    center_distance: float = quantity("length", "Distance between the primary and secondary "
                                      "shaft centres.", minimum=0.0, exclusive_minimum=True,
                                      unit="in")
    source: str = text("Where the numbers come from.")
    estimated: bool = flag("True when the numbers are typical values, not measured.")
    note: str = text("Free text: assumptions and reasons.")
