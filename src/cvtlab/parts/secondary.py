"""The secondary (driven) clutch: helix (torque feedback cam), torsion and axial spring."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from cvtlab.constants import DEG
from cvtlab.errors import SetupError
from cvtlab.parts.spec import flag, integer, number, quantity, special, text


@dataclass(frozen=True)
class Secondary:
    """Torque-sensing secondary: the helix turns belt torque into sheave clamp force."""

    helix_radius: float = quantity("length", "Radius at which the cam buttons/rollers ride "
                                   "the helix.", minimum=0.0, exclusive_minimum=True, unit="mm")
    torsion_rate: float = quantity("torsion_stiffness", "Torsion rate of the secondary spring.",
                                   minimum=0.0, unit="lbf*in/deg")
    spring_rate: float = quantity("stiffness", "Axial (compression) rate of the secondary "
                                  "spring.", minimum=0.0, unit="lbf/in")
    spring_free_length: float = quantity("length", "Secondary spring free length.",
                                         minimum=0.0, exclusive_minimum=True, unit="in")
    spring_installed_length: float = quantity("length", "Secondary spring length installed, "
                                              "sheaves closed (travel 0).", minimum=0.0,
                                              exclusive_minimum=True, unit="in")
    min_pitch_radius: float = quantity("length", "Belt pitch radius with the sheaves fully "
                                       "open (high ratio).", minimum=0.0,
                                       exclusive_minimum=True, unit="in")
    max_pitch_radius: float = quantity("length", "Belt pitch radius with the sheaves closed "
                                       "(low ratio).", minimum=0.0, exclusive_minimum=True,
                                       unit="in")
    sheave_half_angle: float = quantity("angle", "Half the included angle of the sheave faces.",
                                        minimum=1 * DEG, maximum=30 * DEG, unit="deg")
    inertia: float = quantity("inertia", "Rotating inertia of the secondary clutch.",
                              minimum=0.0, exclusive_minimum=True, unit="kg*m^2")
    torsion_preload: float | None = quantity(
        "angle", "Initial twist of the secondary spring at travel 0 (the pretension). Give "
        "this or `torsion_preload_hole`.", minimum=0.0, maximum=720 * DEG, unit="deg",
        optional=True)
    torsion_preload_hole: int | None = integer(
        "Pretension hole the torsion spring's end sits in; the twist is then (hole - "
        "`torsion_hole_zero`) x `torsion_hole_pitch`. Give this or `torsion_preload`.",
        default=None, minimum=0, maximum=50)
    torsion_hole_pitch: float | None = quantity(
        "angle", "Twist from one pretension hole to the next (with `torsion_preload_hole`).",
        minimum=0.0, exclusive_minimum=True, maximum=180 * DEG, unit="deg", optional=True)
    torsion_hole_zero: float | None = number(
        "The (possibly fractional) hole number at which the spring would be untwisted, with "
        "`torsion_preload_hole` (3.5 on a Gaged GX9 secondary: hole 4 is half a pitch).",
        minimum=-50.0, maximum=50.0, optional=True)
    helix_angle: float | None = quantity(
        "angle", "Single-angle helix (cam) ramp angle from the plane normal to the shaft; "
        "lower angle = more clamp = higher shift rpm. Use this or `helix_segments`.",
        minimum=0.0, maximum=90 * DEG, exclusive_minimum=True, exclusive_maximum=True,
        unit="deg", optional=True)
    helix_segments: tuple | None = special(
        "helix_segments", "Multi-angle helix: `[[secondary.helix_segments]]` tables with "
        "`angle` and, on all but the last, `until` (sheave travel where it ends), in the "
        "order the buttons meet them as the sheave opens (e.g. 40 deg until 8 mm, then 36).")
    helix_transition: float = quantity("length", "Width of the blend between helix segments.",
                                       default=0.0, minimum=0.0, unit="mm")
    spring_solid_length: float | None = quantity(
        "length", "Secondary spring length with its coils touching (coil bind); the spring "
        "must stay longer than this with the sheave fully open. Default: only > 0 is checked.",
        minimum=0.0, unit="in", optional=True)
    torque_share: float = number("Share of the belt torque carried through the moving sheave "
                                 "and so through the helix.", default=0.5, minimum=0.0,
                                 maximum=1.0)
    helix_friction: float = number("Friction coefficient of the cam buttons on the helix "
                                   "(~0.1 plain, ~0.05 Teflon, ~0 rollers).", default=0.0,
                                   minimum=0.0, maximum=1.0)
    moving_sheave_mass: float = quantity("mass", "Mass of the moving sheave.", default=0.0,
                                         minimum=0.0, unit="kg")
    source: str = text("Where the numbers come from.")
    estimated: bool = flag("True when the numbers are typical values, not measured.")
    note: str = text("Free text: assumptions and reasons.")

    #: fields computed from others when those are given (the writer leaves them out)
    DERIVED_FIELDS: ClassVar[dict] = {"torsion_preload": "torsion_preload_hole"}

    def __post_init__(self):
        self._set_pretension()
        if (self.helix_angle is None) == (self.helix_segments is None):
            raise SetupError("give exactly one of secondary.helix_angle and "
                             "secondary.helix_segments", key="secondary.helix_angle",
                             value=self.helix_angle)
        if self.helix_segments is not None:
            self.helix_profile()  # validates breaks and transition
        if self.spring_installed_length > self.spring_free_length:
            raise SetupError(
                "installed length is longer than the free length; expected installed <= free",
                key="secondary.spring_installed_length", value=self.spring_installed_length)
        if self.max_pitch_radius <= self.min_pitch_radius:
            raise SetupError("max_pitch_radius must exceed min_pitch_radius",
                             key="secondary.max_pitch_radius", value=self.max_pitch_radius)
        from cvtlab.parts.primary import check_coil_bind

        check_coil_bind("secondary", self.spring_installed_length, self.max_travel,
                         self.spring_solid_length)

    def _set_pretension(self):
        """The twist from the hole, when a hole is given (the hole wins: a part rebuilt with
        :func:`dataclasses.replace` carries the twist it computed before)."""
        if self.torsion_preload_hole is None:
            if self.torsion_preload is None:
                raise SetupError("give secondary.torsion_preload (a twist) or "
                                 "secondary.torsion_preload_hole with torsion_hole_pitch and "
                                 "torsion_hole_zero", key="secondary.torsion_preload")
            return
        missing = [name for name in ("torsion_hole_pitch", "torsion_hole_zero")
                   if getattr(self, name) is None]
        if missing:
            raise SetupError(f"a pretension hole needs {' and '.join(missing)} to give the "
                             "twist", key=f"secondary.{missing[0]}",
                             value=self.torsion_preload_hole)
        twist = (self.torsion_preload_hole - self.torsion_hole_zero) * self.torsion_hole_pitch
        if not 0.0 <= twist <= 720 * DEG:
            raise SetupError(f"hole {self.torsion_preload_hole} gives a twist of "
                             f"{twist / DEG:.1f} deg; expected 0 to 720 deg",
                             key="secondary.torsion_preload_hole",
                             value=self.torsion_preload_hole)
        object.__setattr__(self, "torsion_preload", twist)

    def helix_profile(self):
        """The helix as a :class:`~cvtlab.parts.helix.HelixProfile` (one angle or segments)."""
        from cvtlab.parts.helix import HelixProfile

        if self.helix_segments is None:
            return HelixProfile(self.helix_angle)
        angles = tuple(angle for angle, _ in self.helix_segments)
        breaks = tuple(until for _, until in self.helix_segments[:-1])
        return HelixProfile(angles, breaks, self.helix_transition)

    @property
    def spring_preload(self) -> float:
        """Axial spring force at travel 0, N."""
        return self.spring_rate * (self.spring_free_length - self.spring_installed_length)

    @property
    def max_travel(self) -> float:
        """Axial travel of the moving sheave from closed to fully open, m."""
        return 2.0 * math.tan(self.sheave_half_angle) * (
            self.max_pitch_radius - self.min_pitch_radius)
