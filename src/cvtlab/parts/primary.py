"""The primary (drive) clutch: flyweights, pressure spring, sheaves."""

from __future__ import annotations

import math
from dataclasses import dataclass

from cvtlab.errors import SetupError
from cvtlab.parts.spec import flag, integer, quantity, text

DEG = math.pi / 180.0


@dataclass(frozen=True)
class Primary:
    """Centrifugal primary: flyweight arms push the moving sheave against a pressure spring."""

    flyweight_mass: float = quantity("mass", "Mass of ONE arm's flyweight (per arm, not the "
                                     "total).", minimum=0.0, exclusive_minimum=True, unit="g")
    flyweight_count: int = integer("Number of flyweight arms.", minimum=1, maximum=12)
    spring_rate: float = quantity("stiffness", "Pressure spring rate.", minimum=0.0,
                                  unit="lbf/in")
    spring_free_length: float = quantity("length", "Pressure spring free length.", minimum=0.0,
                                         exclusive_minimum=True, unit="in")
    spring_installed_length: float = quantity(
        "length", "Pressure spring length installed, sheaves open (travel 0); "
        "pretension = rate x (free - installed), thesis eq 15.", minimum=0.0,
        exclusive_minimum=True, unit="in")
    min_pitch_radius: float = quantity("length", "Belt pitch radius with the sheaves open "
                                       "(low ratio).", minimum=0.0, exclusive_minimum=True,
                                       unit="in")
    max_pitch_radius: float = quantity("length", "Belt pitch radius at full sheave travel.",
                                       minimum=0.0, exclusive_minimum=True, unit="in")
    sheave_half_angle: float = quantity("angle", "Half the included angle of the sheave faces.",
                                        minimum=1 * DEG, maximum=30 * DEG, unit="deg")
    inertia: float = quantity("inertia", "Rotating inertia of the primary clutch.", minimum=0.0,
                              exclusive_minimum=True, unit="kg*m^2")
    deadzone: float = quantity("length", "Axial sheave travel before the faces touch the belt.",
                               default=0.0, minimum=0.0, unit="mm")
    moving_sheave_mass: float = quantity("mass", "Mass of the moving sheave (force-driven "
                                         "shift dynamics).", default=0.0, minimum=0.0, unit="kg")
    source: str = text("Where the numbers come from.")
    estimated: bool = flag("True when the numbers are typical values, not measured.")
    note: str = text("Free text: assumptions and reasons.")

    def __post_init__(self):
        if self.spring_installed_length > self.spring_free_length:
            raise SetupError(
                f"installed length {self.spring_installed_length / 0.0254:.4g} in is longer "
                f"than the free length {self.spring_free_length / 0.0254:.4g} in; expected "
                "installed <= free (a spring that is not compressed)",
                key="primary.spring_installed_length", value=self.spring_installed_length)
        if self.max_pitch_radius <= self.min_pitch_radius:
            raise SetupError("max_pitch_radius must exceed min_pitch_radius",
                             key="primary.max_pitch_radius", value=self.max_pitch_radius)

    def spring_force(self, travel):
        """Pressure-spring force (N) at sheave travel ``travel`` (m): k (x_pre + s)."""
        import numpy as np

        return self.spring_preload + self.spring_rate * np.asarray(travel, dtype=float)

    @property
    def spring_preload(self) -> float:
        """Spring force at travel 0, N (thesis eq 15)."""
        return self.spring_rate * (self.spring_free_length - self.spring_installed_length)

    @property
    def max_travel(self) -> float:
        """Axial travel of the moving sheave from open to the max pitch radius, m."""
        return self.deadzone + 2.0 * math.tan(self.sheave_half_angle) * (
            self.max_pitch_radius - self.min_pitch_radius)
