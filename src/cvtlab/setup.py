"""The validated setup: typed parts (SI floats) plus where each number came from."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

from cvtlab import geometry
from cvtlab.errors import SetupError
from cvtlab.parts import Belt, Driveline, Engine, Layout, Primary, Secondary, Vehicle


@dataclass(frozen=True)
class Setup:
    """A complete CVT-driven vehicle, validated, in SI units.

    Build one with :func:`cvtlab.load_setup` (from a TOML file) or
    :func:`cvtlab.example` (a bundled example).

    Attributes
    ----------
    engine, primary, secondary, belt, layout, driveline, vehicle
        The parts (see :mod:`cvtlab.parts`).
    name, description : str
    path : pathlib.Path or None
        The file it was read from (for relative paths and messages).
    annotations : dict
        Per-field provenance ``{"primary.spring_rate": {"source": ..., "estimated": ...}}``.
    calibration : dict
        The ``[calibration]`` record of a calibrated setup (what was fitted, to which logs,
        the residuals; text only), empty otherwise.
    named_parts : dict
        Catalogue parts the setup names (``primary.spring = "gaged-orange"``): part key ->
        :class:`~cvtlab.io.part_names.NamedPart`; see
        :func:`~cvtlab.io.part_names.current_named_parts` for those still true.
    catalogue_files : tuple of pathlib.Path
        The user catalogues part names are looked up in (besides the bundled one).
    """

    engine: Engine
    primary: Primary
    secondary: Secondary
    belt: Belt
    layout: Layout
    driveline: Driveline
    vehicle: Vehicle
    name: str = ""
    description: str = ""
    source: str = ""
    path: Path | None = None
    annotations: dict = field(default_factory=dict, compare=False)
    calibration: dict = field(default_factory=dict, compare=False)
    named_parts: dict = field(default_factory=dict, compare=False)
    catalogue_files: tuple = field(default=(), compare=False)

    @cached_property
    def ratio_range(self) -> geometry.RatioRange:
        """Ratio range from the belt, centre distance and both pulleys' radius stops."""
        return geometry.ratio_range(
            self.belt.length, self.layout.center_distance,
            self.primary.min_pitch_radius, self.primary.max_pitch_radius,
            self.secondary.min_pitch_radius, self.secondary.max_pitch_radius)

    def named_ratio(self, name: str) -> float:
        """``low``, ``mid`` (1:1) or ``high`` ratio (secondary / primary radius)."""
        if name == "low":
            return self.ratio_range.low_ratio
        if name == "high":
            return self.ratio_range.high_ratio
        if name == "mid":
            return 1.0
        raise SetupError("unknown ratio name; expected low, mid or high", key="ratio",
                         value=name)

    def radii_at_ratio(self, ratio: float) -> tuple[float, float]:
        """(primary, secondary) pitch radii, m, where the belt gives ``ratio``."""
        from cvtlab.numerics import brent

        length, distance = self.belt.length, self.layout.center_distance
        rr = self.ratio_range

        def mismatch(primary_radius):
            secondary = geometry.secondary_radius(length, distance, primary_radius)
            return secondary / primary_radius - ratio

        if not (rr.high_ratio - 1e-12 <= ratio <= rr.low_ratio + 1e-12):
            raise SetupError(f"outside the setup's range {rr.low_ratio:.4g} .. "
                             f"{rr.high_ratio:.4g}", key="ratio", value=ratio)
        primary = brent(mismatch, rr.low_primary_radius, rr.high_primary_radius,
                         xtol=1e-14) if rr.low_primary_radius != rr.high_primary_radius \
            else rr.low_primary_radius
        return primary, geometry.secondary_radius(length, distance, primary)

    def replace(self, **parts) -> Setup:
        """A copy with some parts replaced (``setup.replace(primary=new_primary)``)."""
        return replace(self, **parts)
