"""The primary (drive) clutch: flyweights, pressure spring, sheaves."""

from __future__ import annotations

import math
from dataclasses import dataclass

from cvtlab.constants import DEG, INCH
from cvtlab.errors import SetupError
from cvtlab.parts.spec import flag, integer, quantity, table_list, text

RAMP_KEYS = {"kind": "text", "length": "length", "start_height": "length",
             "end_height": "length", "angle": "angle", "a": "inverse_length",
             "b": "dimensionless", "c": "length", "origin": "text",
             "start_angle": "angle", "end_angle": "angle", "x": "length list",
             "h": "length list", "relative": "flag"}
GRIND_KEYS = {"start": "length", "end": "length", "depth": "length", "blend": "length"}
ADDED_KEYS = {"mass": "mass", "distance": "length", "angle": "angle", "note": "text"}
REMOVED_KEYS = {"u": "length list", "v": "length list", "thickness": "length", "note": "text"}
MODEL_FIELDS = {
    "point_mass": ("flyweight_radius_start", "flyweight_radius_end"),
    "pivot_arm": ("arm_length", "arm_pivot_radius", "roller_radius", "ramp", "ramp_offset",
                  "ramp_cage_radius"),
    "cam_face": ("arm_pivot_radius", "roller_radius", "ramp", "cam_roller_axial",
                 "cam_roller_radius_position", "flyweight_cg_distance"),
}


def check_coil_bind(section: str, installed: float, travel: float,
                     solid: float | None) -> None:
    """The spring, compressed by the full sheave travel, must stay longer than its solid
    length (coil bind), or than zero when that is not given."""
    floor = solid or 0.0
    shortest = installed - travel
    if shortest <= floor:
        what = f"its solid length {floor / INCH:.4g} in" if solid else "zero"
        raise SetupError(
            f"the spring binds: installed at {installed / INCH:.4g} in, the sheave's full "
            f"travel of {travel / INCH:.4g} in would squeeze it to {shortest / INCH:.4g} "
            f"in, not more than {what}; a longer installed length, or less travel",
            key=f"{section}.spring_installed_length", value=f"{installed / INCH:.4g} in")


def _shown(value, field: str):
    """An SI ramp value as the user would read it (mm for lengths, deg for angles)."""
    if isinstance(value, float) and field in ("length", "start_height", "end_height", "c"):
        return f"{value * 1e3:.6g} mm"
    if isinstance(value, float) and field.endswith("angle"):
        return f"{math.degrees(value):.6g} deg"
    return value


@dataclass(frozen=True)
class Primary:
    """Centrifugal primary: flyweight arms push the moving sheave against a pressure spring."""

    flyweight_mass: float = quantity("mass", "Mass of ONE arm's flyweight (per arm, not the "
                                     "total).", minimum=0.0, exclusive_minimum=True, unit="g")
    flyweight_count: int = integer("Number of flyweight arms.", minimum=1, maximum=12)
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
    spring_rate: float | None = quantity(
        "stiffness", "Pressure spring rate (with spring_free_length; or give spring_points).",
        minimum=0.0, unit="lbf/in", optional=True)
    spring_free_length: float | None = quantity("length", "Pressure spring free length.",
                                                minimum=0.0, exclusive_minimum=True, unit="in",
                                                optional=True)
    spring_points: tuple | None = table_list(
        "Pressure spring rated by force at lengths instead of rate and free length, e.g. "
        "Polaris '120 lbf at 2.50 in, 300 lbf at 1.19 in': `[[primary.spring_points]]` with "
        "`length` and `force`; more than two points make a progressive spring (linear "
        "between points, extended with the end slopes).", {"length": "length", "force": "force"},
        required=("length", "force"))
    sheave_damping: float | None = quantity(
        "linear_damping", "Resistance of the shift to its rate, c ds/dt = F_available - "
        "F_required in the time-domain force model: mostly the rubber belt's resistance to "
        "sliding radially in the sheaves as its pitch radius changes (default 1500 N*s/m; a "
        "calibration parameter).", minimum=0.0, exclusive_minimum=True,
        unit="N*s/m", optional=True)
    spring_solid_length: float | None = quantity(
        "length", "Pressure spring length with its coils touching (coil bind); the spring "
        "must stay longer than this at full shift. Default: only > 0 is checked.",
        minimum=0.0, unit="in", optional=True)
    sheave_friction: float = quantity(
        "force", "Sliding friction of the moving sheave on its shaft/rollers: opposes the "
        "flyweights when upshifting and the belt when backshifting.", default=0.0,
        minimum=0.0, unit="lbf")
    flyweight_model: str = text(
        "How the flyweights push: 'point_mass' (c.g. radius linear in travel), 'pivot_arm' "
        "(arm with a roller on a ramp: GX9, Polaris) or 'cam_face' (snowmobile weight whose "
        "cam face rolls on a spider roller, thesis Fig. 16).", default="point_mass",
        choices=tuple(MODEL_FIELDS))
    flyweight_radius_start: float | None = quantity(
        "length", "point_mass: flyweight c.g. radius at travel 0.", minimum=0.0,
        exclusive_minimum=True, unit="mm", optional=True)
    flyweight_radius_end: float | None = quantity(
        "length", "point_mass: flyweight c.g. radius at full travel.", minimum=0.0,
        exclusive_minimum=True, unit="mm", optional=True)
    arm_length: float | None = quantity("length", "pivot_arm: pivot to roller centre.",
                                        minimum=0.0, exclusive_minimum=True, unit="mm",
                                        optional=True)
    arm_pivot_radius: float | None = quantity(
        "length", "pivot_arm / cam_face: radius of the arm's pivot pin.", minimum=0.0,
        exclusive_minimum=True, unit="mm", optional=True)
    roller_radius: float | None = quantity("length", "pivot_arm / cam_face: roller radius.",
                                           minimum=0.0, exclusive_minimum=True, unit="mm",
                                           optional=True)
    ramp_offset: float | None = quantity(
        "length", "pivot_arm: axial distance from the pivot to the ramp's x = 0 at travel 0.",
        unit="mm", optional=True)
    ramp_cage_radius: float | None = quantity(
        "length", "pivot_arm: radius the ramp height h(x) is measured inward from.",
        minimum=0.0, exclusive_minimum=True, unit="mm", optional=True)
    cam_roller_axial: float | None = quantity(
        "length", "cam_face: spider roller centre, axial distance from the weight's pivot at "
        "travel 0.", unit="mm", optional=True)
    cam_roller_radius_position: float | None = quantity(
        "length", "cam_face: radius of the spider roller centre.", minimum=0.0,
        exclusive_minimum=True, unit="mm", optional=True)
    flyweight_cg_distance: float | None = quantity(
        "length", "pivot_arm / cam_face: c.g. distance from the pivot (pivot_arm default: "
        "the arm length).", minimum=0.0, exclusive_minimum=True, unit="mm", optional=True)
    flyweight_cg_angle: float = quantity("angle", "c.g. angle from the arm's line.",
                                         default=0.0, unit="deg")
    flyweight_first_moment: float | None = quantity(
        "first_moment", "pivot_arm: first mass moment of one arm about its pivot (instead of "
        "mass x c.g. distance).", minimum=0.0, unit="kg*m", optional=True)
    flyweight_second_moment: float | None = quantity(
        "inertia", "pivot_arm / cam_face: second mass moment of one arm about its pivot along "
        "the arm's line, the integral of u^2 dm (a slender arm's moment of inertia about the "
        "pivot; default: a point mass at the c.g.).",
        minimum=0.0, unit="kg*m^2", optional=True)
    ramp: tuple | None = table_list(
        "pivot_arm: the ramp, or cam_face: the weight's cam face, as `[[primary.ramp]]` "
        "segments: `kind` = linear (length, start_height?, end_height or angle), quadratic "
        "(length, a, b, c?, origin), circular (length, start_angle, end_angle, "
        "start_height?) or table (x, h lists).", RAMP_KEYS, required=("kind",))
    ramp_start: float = quantity("length", "x where the first ramp segment starts.",
                                 default=0.0, unit="mm")
    ramp_start_height: float = quantity("length", "Height at ramp_start when the first "
                                        "segment does not give one.", default=0.0, unit="mm")
    ramp_grind: tuple | None = table_list(
        "Material ground off the ramp or cam face: `[[primary.ramp_grind]]` with start, end, "
        "depth (and blend): 'grind 0.025 in off the engagement area' (thesis 2.2.3). On a "
        "cam_face weight it also takes the strip's mass off (needs flyweight_thickness and "
        "flyweight_density).", GRIND_KEYS, required=("start", "end", "depth"))
    flyweight_added: tuple | None = table_list(
        "Rivets, set screws, washers added to each arm: `[[primary.flyweight_added]]` with "
        "`mass` and, for pivot_arm / cam_face, `distance` from the pivot and `angle` from the "
        "arm's line (as flyweight_cg_angle; without them the mass sits at the c.g.); `note`.",
        ADDED_KEYS, required=("mass",))
    flyweight_removed: tuple | None = table_list(
        "Material drilled or ground off each arm (pivot_arm / cam_face): "
        "`[[primary.flyweight_removed]]` with the region's outline in the arm frame, `u` "
        "(along the arm from the pivot) and `v` lists, and `thickness` (default "
        "flyweight_thickness); needs flyweight_density.", REMOVED_KEYS, required=("u", "v"))
    flyweight_thickness: float | None = quantity(
        "length", "Thickness of the weight across its cam face: the width a ramp_grind takes "
        "off a cam_face weight, and the default thickness of flyweight_removed.",
        minimum=0.0, exclusive_minimum=True, unit="mm", optional=True)
    flyweight_density: float | None = quantity(
        "density", "Density of the weight's material, for material removed (steel about "
        "7850 kg/m^3 = 0.284 lb/in^3; the thesis's SolidWorks weight 0.28 lb/in^3).",
        minimum=0.0, exclusive_minimum=True, unit="kg/m^3", optional=True)
    source: str = text("Where the numbers come from.")
    estimated: bool = flag("True when the numbers are typical values, not measured.")
    note: str = text("Free text: assumptions and reasons.")

    def __post_init__(self):
        for name in MODEL_FIELDS[self.flyweight_model]:
            if getattr(self, name) is None:
                raise SetupError(f"flyweight_model = '{self.flyweight_model}' needs "
                                 f"primary.{name}", key=f"primary.{name}")
        if self.spring_points is None:
            for name in ("spring_rate", "spring_free_length"):
                if getattr(self, name) is None:
                    raise SetupError(f"missing primary.{name} (or give [[primary.spring_points]])",
                                     key=f"primary.{name}")
        else:
            if self.spring_rate is not None or self.spring_free_length is not None:
                raise SetupError("give spring_rate and spring_free_length, or spring_points, "
                                 "not both", key="primary.spring_points")
            lengths = sorted(p["length"] for p in self.spring_points)
            if len(lengths) < 2 or len(set(lengths)) < len(lengths):
                raise SetupError("spring_points needs two or more distinct lengths",
                                 key="primary.spring_points", value=lengths)
            by_length = sorted((p["length"], p["force"]) for p in self.spring_points)
            if any(f1 <= f2 for (_, f1), (_, f2) in zip(by_length, by_length[1:], strict=False)):
                raise SetupError("spring force must rise as the spring gets shorter",
                                 key="primary.spring_points", value=by_length)
        if self.spring_free_length is not None and \
                self.spring_installed_length > self.spring_free_length:
            raise SetupError(
                f"installed length {self.spring_installed_length / INCH:.4g} in is longer "
                f"than the free length {self.spring_free_length / INCH:.4g} in; expected "
                "installed <= free (a spring that is not compressed)",
                key="primary.spring_installed_length", value=self.spring_installed_length)
        if self.max_pitch_radius <= self.min_pitch_radius:
            raise SetupError("max_pitch_radius must exceed min_pitch_radius",
                             key="primary.max_pitch_radius", value=self.max_pitch_radius)
        check_coil_bind("primary", self.spring_installed_length, self.max_travel,
                         self.spring_solid_length)
        if self.ramp is not None:
            self.ramp_profile()  # every segment checked now, not when a solver first asks
        if self.flyweight_changed:
            self.flyweight_arm()  # the same for the flyweight changes

    def ramp_profile(self, ground: bool = True):
        """The ramp or cam face as a :class:`~cvtlab.parts.ramp.RampProfile`, ground by
        ``ramp_grind`` (or as made, ``ground=False``; built once and kept)."""
        cached = self.__dict__.get("_ramp_profile" if ground else "_ramp_made")
        if cached is not None:
            return cached
        from cvtlab.parts import ramp as ramps

        makers = {"linear": ramps.linear_segment, "quadratic": ramps.quadratic_segment,
                  "circular": ramps.circular_segment, "table": ramps.table_segment}
        segments = []
        for index, item in enumerate(self.ramp):
            spec = dict(item)
            kind = spec.pop("kind")
            key = f"primary.ramp[{index}]"
            if kind not in makers:
                raise SetupError(f"expected kind {', '.join(makers)}", key=f"{key}.kind",
                                 value=kind)
            try:
                segments.append(makers[kind](**spec))
            except TypeError as exc:
                raise SetupError(f"wrong keys for a {kind} segment ({exc})", key=key) from None
            except SetupError as exc:  # name the segment as the setup file does
                field = (exc.key or "").rsplit(".", 1)[-1]
                raise SetupError(exc.detail, key=f"{key}.{field}" if field else key,
                                 value=_shown(spec.get(field, exc.value), field)) from None
        try:
            made = profile = ramps.RampProfile(segments, start=self.ramp_start,
                                               start_height=self.ramp_start_height)
            for grind in self.ramp_grind or ():
                profile = profile.ground(grind["start"], grind["end"], grind["depth"],
                                         blend=grind.get("blend"))
        except SetupError as exc:
            raise SetupError(exc.detail, key="primary.ramp", value=exc.value) from None
        object.__setattr__(self, "_ramp_profile", profile)
        object.__setattr__(self, "_ramp_made", made)
        return profile if ground else made

    @property
    def flyweight_changed(self) -> bool:
        """Whether the arm's mass properties differ from the stock ones given (added or
        removed material, or a cam-face grind)."""
        return bool(self.flyweight_added or self.flyweight_removed or (
            self.flyweight_model == "cam_face" and self.ramp_grind))

    def flyweight_arm(self, changes: bool = True):
        """One arm's mass and moments about its pivot
        (:class:`~cvtlab.parts.flyweight_changes.ArmMoments`), with the changes of
        ``flyweight_added``, ``flyweight_removed`` and a cam-face ``ramp_grind``
        (``changes=False``: the arm as given by flyweight_mass, c.g. and moments).

        Raises
        ------
        SetupError
            A change the model cannot take (a position on a point_mass weight), a missing
            density or thickness, or a result no body has.
        """
        from cvtlab.parts.flyweight_changes import ArmMoments

        key = "_flyweight_arm" if changes else "_flyweight_stock"
        cached = self.__dict__.get(key)
        if cached is not None:
            return cached
        if self.flyweight_model == "point_mass":
            stock = ArmMoments(self.flyweight_mass, (0.0, 0.0))
        else:
            from cvtlab.parts.flyweights import arm_moments

            distance = self.flyweight_cg_distance
            if self.flyweight_model == "pivot_arm" and distance is None and \
                    self.flyweight_first_moment is None:
                distance = self.arm_length  # pivot_arm_table's default
            su, sv, iuu, ivv, iuv = arm_moments(
                self.flyweight_mass, distance, self.flyweight_cg_angle,
                self.flyweight_first_moment, self.flyweight_second_moment)
            stock = ArmMoments(self.flyweight_mass, (su, sv), None if
                               self.flyweight_second_moment is None else (iuu, ivv, iuv))
        arm = self._changed_arm(stock) if changes else stock
        object.__setattr__(self, key, arm)
        return arm

    def _changed_arm(self, stock):
        from cvtlab.parts.flyweight_changes import changed, grind_strip, region

        point_mass = self.flyweight_model == "point_mass"
        added = []
        for index, item in enumerate(self.flyweight_added or ()):
            where = f"primary.flyweight_added[{index}]"
            if point_mass and ("distance" in item or "angle" in item):
                raise SetupError("a point_mass flyweight has no arm to place a mass on: give "
                                 "the mass alone (it adds at the c.g.)", key=f"{where}.distance")
            if "angle" in item and "distance" not in item:
                raise SetupError("an angle needs its distance from the pivot", key=where)
            if "distance" in item:
                angle = item.get("angle", 0.0)
                u, v = item["distance"] * math.cos(angle), item["distance"] * math.sin(angle)
            else:  # at the c.g.
                su, sv = stock.first_moment
                u, v = su / stock.mass, sv / stock.mass
            added.append((item["mass"], u, v))
        removed = []
        if (self.flyweight_removed or (self.ramp_grind and self.flyweight_model == "cam_face")) \
                and point_mass:
            raise SetupError("a point_mass flyweight has no shape to remove material from; "
                             "lower flyweight_mass instead", key="primary.flyweight_removed")
        for index, item in enumerate(self.flyweight_removed or ()):
            where = f"primary.flyweight_removed[{index}]"
            thickness = item.get("thickness", self.flyweight_thickness)
            if thickness is None:
                raise SetupError("give the region's thickness, or primary.flyweight_thickness",
                                 key=f"{where}.thickness")
            removed.append(region(item["u"], item["v"], thickness, self._density(where),
                                  where))
        if self.flyweight_model == "cam_face" and self.ramp_grind:
            if self.flyweight_thickness is None:
                raise SetupError(
                    "a grind of the cam face takes material off the weight: give "
                    "primary.flyweight_thickness (the width of the face ground) and "
                    "primary.flyweight_density so that its mass comes off too",
                    key="primary.flyweight_thickness")
            removed += grind_strip(self.ramp_profile(ground=False), self.ramp_profile(),
                                   self.flyweight_thickness, self._density("primary.ramp_grind"),
                                   "primary.ramp_grind")
        return changed(stock, added, removed)

    def _density(self, where: str) -> float:
        if self.flyweight_density is None:
            raise SetupError("material removed needs primary.flyweight_density (e.g. "
                             "'0.28 lb/in^3', the thesis's SolidWorks steel)",
                             key="primary.flyweight_density", value=where)
        return self.flyweight_density

    def flyweights(self, points: int = 401):
        """The flyweight force table over travel (:class:`~cvtlab.parts.flyweights.
        FlyweightTable`), built from this part's model (cached)."""
        cached = self.__dict__.get("_flyweights")
        if cached is not None and cached[0] == points:
            return cached[1]
        from cvtlab.parts import flyweights

        if self.flyweight_changed:
            table = self._changed_table(points)
        elif self.flyweight_model == "point_mass":
            table = flyweights.point_mass_table(
                self.flyweight_count, self.flyweight_mass, [0.0, self.max_travel],
                [self.flyweight_radius_start, self.flyweight_radius_end], points=points)
        elif self.flyweight_model == "pivot_arm":
            table = flyweights.pivot_arm_table(
                self.flyweight_count, self.flyweight_mass, self.arm_length,
                self.arm_pivot_radius, self.roller_radius, self.ramp_profile(),
                self.ramp_offset, self.ramp_cage_radius, self.max_travel,
                cg_distance=self.flyweight_cg_distance, cg_angle=self.flyweight_cg_angle,
                first_moment=self.flyweight_first_moment,
                second_moment=self.flyweight_second_moment, points=points)
        else:
            table = flyweights.cam_face_table(
                self.flyweight_count, self.flyweight_mass, self.arm_pivot_radius,
                self.cam_roller_axial, self.cam_roller_radius_position, self.roller_radius,
                self.ramp_profile(), self.max_travel, cg_distance=self.flyweight_cg_distance,
                cg_angle=self.flyweight_cg_angle,
                second_moment=self.flyweight_second_moment, points=points)
        object.__setattr__(self, "_flyweights", (points, table))
        return table

    def _changed_table(self, points: int):
        """The force table of the arm with its changes (:meth:`flyweight_arm`)."""
        from cvtlab.parts import flyweights

        arm = self.flyweight_arm()
        if self.flyweight_model == "point_mass":
            return flyweights.point_mass_table(
                self.flyweight_count, arm.mass, [0.0, self.max_travel],
                [self.flyweight_radius_start, self.flyweight_radius_end], points=points)
        if self.flyweight_model == "pivot_arm":
            return flyweights.pivot_arm_table(
                self.flyweight_count, arm.mass, self.arm_length, self.arm_pivot_radius,
                self.roller_radius, self.ramp_profile(), self.ramp_offset,
                self.ramp_cage_radius, self.max_travel, first_moment=arm.first_moment,
                second_moment=arm.second_moment, points=points)
        return flyweights.cam_face_table(
            self.flyweight_count, arm.mass, self.arm_pivot_radius, self.cam_roller_axial,
            self.cam_roller_radius_position, self.roller_radius, self.ramp_profile(),
            self.max_travel, cg_distance=arm.cg_distance, cg_angle=arm.cg_angle,
            second_moment=arm.second_moment, points=points)

    def spring_force(self, travel):
        """Pressure-spring force (N) at sheave travel ``travel`` (m).

        Rate and free length: k (l_free - l_installed + s) (thesis eq 15 at s = 0).
        Rated points: linear in length between them, extended with the end slopes.
        """
        import numpy as np

        travel = np.asarray(travel, dtype=float)
        if self.spring_points is None:
            return self.spring_rate * (self.spring_free_length - self.spring_installed_length
                                       + travel)
        points = sorted((p["length"], p["force"]) for p in self.spring_points)
        lengths = np.array([p[0] for p in points])
        forces = np.array([p[1] for p in points])
        length = self.spring_installed_length - travel
        inside = np.interp(length, lengths, forces)
        low_slope = (forces[1] - forces[0]) / (lengths[1] - lengths[0])
        high_slope = (forces[-1] - forces[-2]) / (lengths[-1] - lengths[-2])
        return np.where(length < lengths[0], forces[0] + low_slope * (length - lengths[0]),
                        np.where(length > lengths[-1],
                                 forces[-1] + high_slope * (length - lengths[-1]), inside))

    @property
    def spring_preload(self) -> float:
        """Spring force at travel 0, N (thesis eq 15)."""
        return float(self.spring_force(0.0))

    @property
    def max_travel(self) -> float:
        """Axial travel of the moving sheave from open to the max pitch radius, m."""
        return self.deadzone + 2.0 * math.tan(self.sheave_half_angle) * (
            self.max_pitch_radius - self.min_pitch_radius)
