"""The setup values a tuner changes, and the axes of a sweep or a tune over setup keys.

A *knob* is a part a tuner swaps or modifies (thesis section 2.2.3, "Factors Effected by
Tuning"): flyweight mass (grams ground off or washers added), the pressure spring's rate
and pretension (a new spring, or shims that shorten the installed length, thesis eq 15),
the helix angle (a new helix), the torsion spring's pretension hole and rate, the
secondary's axial spring. Each has the tuner's unit (what a sensitivity is quoted per: one
gram per arm, 2 deg of helix, one preload hole, one spring step) and a snapping grid for
when no catalogue is given.

An *axis* is any float-valued setup key with a range (``"secondary.helix_angle=24..42 deg
step 2"``), a list (``"primary.flyweight_mass=130,134,138 g"``) or, for a knob in a tune,
nothing at all (``"primary.flyweight_mass"``: the knob's default range about the setup's own
value). A key that is not a knob still sweeps (a model is built per value), so
``engine.altitude`` works as an axis as soon as the setup has that field.

A setup that sets its torsion pretension by hole (``secondary.torsion_preload_hole``, the
twist derived from it: :attr:`cvtlab.parts.secondary.Secondary.DERIVED_FIELDS`) is tuned by
the hole: the knob ``secondary.torsion_preload`` is then ``secondary.torsion_preload_hole``
(:func:`knob_key`), one whole hole a unit. A twist written with a range on such a setup is
varied as a twist, the hole dropped (as ``--set secondary.torsion_preload=...`` does), on
every tier alike (:func:`tuned_setup`).

>>> import cvtlab
>>> setup = cvtlab.example("baja-gx9-ch440")
>>> axis = parse_axis("secondary.helix_angle=24..42 deg step 2", setup)
>>> axis.grid().size, axis.text(axis.low)
(10, '24 deg')
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

import numpy as np

from cvtlab.constants import DEG, INCH, LBF
from cvtlab.errors import SetupError

#: One pretension hole of a GX9 secondary: 24 deg of torsion twist per hole
#: (:func:`cvtlab.io.logs.read_tunes`: hole n is (0.5 + (n - 4)) x 24 deg).
TORSION_HOLE = 24.0 * DEG
LBF_PER_IN = LBF / INCH
LBF_IN_PER_DEG = LBF * INCH / DEG


@dataclass(frozen=True)
class Knob:
    """A part a tuner changes: its setup key, the tuner's unit and the snapping grid (SI)."""

    key: str
    dimension: str
    unit: str
    tuner_step: float  #: what a sensitivity is quoted per, SI
    tuner_label: str
    grid_step: float  #: snapping grid without a catalogue, SI
    meaning: str


KNOBS = {k.key: k for k in (
    Knob("primary.flyweight_mass", "mass", "g", 1e-3, "per g on each arm", 0.5e-3,
         "flyweight mass per arm (grind off or add washers): engine speed through the shift"),
    Knob("primary.spring_rate", "stiffness", "lbf/in", 10 * LBF_PER_IN, "per 10 lbf/in",
         5 * LBF_PER_IN, "pressure spring rate: keeps the shift straight (thesis 2.2.3)"),
    Knob("primary.spring_installed_length", "length", "in", -0.06 * INCH,
         "per 0.06 in of shims", 0.03 * INCH,
         "pressure spring installed length (shims shorten it): pretension, engagement"),
    Knob("primary.spring_free_length", "length", "in", 0.1 * INCH, "per 0.1 in",
         0.05 * INCH, "pressure spring free length: pretension, engagement"),
    Knob("secondary.helix_angle", "angle", "deg", 2 * DEG, "per 2 deg of helix", 1 * DEG,
         "helix angle: shift and backshift (thesis 2.2.3)"),
    Knob("secondary.torsion_preload", "angle", "deg", TORSION_HOLE, "per preload hole",
         TORSION_HOLE, "torsion spring pretension (hole): backshift"),
    Knob("secondary.torsion_preload_hole", "dimensionless", "", 1.0, "per preload hole", 1.0,
         "torsion spring pretension hole (a whole number): backshift"),
    Knob("secondary.torsion_rate", "torsion_stiffness", "lbf*in/deg", 0.1 * LBF_IN_PER_DEG,
         "per 0.1 lbf*in/deg", 0.05 * LBF_IN_PER_DEG, "secondary spring torsion rate"),
    Knob("secondary.spring_rate", "stiffness", "lbf/in", 5 * LBF_PER_IN, "per 5 lbf/in",
         1 * LBF_PER_IN, "secondary spring axial rate"),
)}

#: The knobs of the driving clutch: "if you want to change engine speed, work on the
#: driving clutch" (thesis 2.2.2, after Aaen).
DRIVING_CLUTCH = ("primary.flyweight_mass", "primary.spring_rate",
                  "primary.spring_installed_length")


TWIST_KEY = "secondary.torsion_preload"
HOLE_KEY = "secondary.torsion_preload_hole"


def uses_hole(setup) -> bool:
    """Whether ``setup`` sets its torsion pretension by hole (the twist derived from it)."""
    return getattr(setup.secondary, "torsion_preload_hole", None) is not None


def knob_key(key: str, setup) -> str:
    """The key a tuner's knob varies on ``setup``: ``secondary.torsion_preload`` is the
    hole (``secondary.torsion_preload_hole``) on a setup that gives one, else ``key``."""
    return HOLE_KEY if key == TWIST_KEY and uses_hole(setup) else key


def hole_twist(setup, hole):
    """The twist (SI) of pretension hole(s) ``hole`` on a hole setup (the part's own rule,
    :meth:`cvtlab.parts.secondary.Secondary._set_pretension`; continuous in ``hole``)."""
    secondary = setup.secondary
    return ((np.asarray(hole, float) - secondary.torsion_hole_zero)
            * secondary.torsion_hole_pitch)


def field_of(key: str, option: str = "--vary"):
    """The dataclass field of ``section.field`` (a number-valued setup key: a quantity or a
    whole number), or SetupError."""
    from cvtlab.io.fields import unknown_key
    from cvtlab.parts import SECTIONS
    from cvtlab.parts.spec import part_fields

    parts = key.split(".")
    if len(parts) != 2:
        raise SetupError("expected SECTION.FIELD, e.g. secondary.helix_angle",
                         file="command line", key=option, value=key)
    section, name = parts
    if section not in SECTIONS:
        raise unknown_key("command line", f"{option} {key}", section, SECTIONS)
    fields = {f.name: f for f in part_fields(SECTIONS[section])
              if f.metadata["kind"] in ("quantity", "integer")}
    if name not in fields:
        raise unknown_key("command line", f"{option} {key}", name, fields)
    return fields[name]


def value_of(setup, key: str) -> float | None:
    """The SI value of ``section.field`` in ``setup`` (None when the field is not set)."""
    section, name = key.split(".", 1)
    value = getattr(getattr(setup, section), name)
    return None if value is None else float(value)


@dataclass(frozen=True)
class Axis:
    """One varied setup key: a range with a step, a list of values, or bounds only (SI)."""

    key: str
    dimension: str
    unit: str
    low: float
    high: float
    step: float | None = None
    values: tuple | None = None
    integer: bool = False  #: a whole-number field (a preload hole): grid and samples whole

    def grid(self) -> np.ndarray:
        """The values of a grid sweep (the list, or low..high by step, both ends kept)."""
        if self.values is not None:
            return np.array(self.values, float)
        if self.step is None and self.integer:
            return np.arange(math.ceil(self.low - 1e-9), math.floor(self.high + 1e-9) + 1.0)
        if self.step is None:
            raise SetupError("a grid needs a step (e.g. 'step 2') or a list of values",
                             file="command line", key="--vary", value=self.key)
        count = int(math.floor((self.high - self.low) / self.step + 1e-9)) + 1
        return self.low + self.step * np.arange(count)

    def text(self, value: float, digits: int = 6) -> str:
        """An SI value as a quantity string in this axis's unit (``"34 deg"``)."""
        from cvtlab.units import format_quantity

        if self.dimension == "dimensionless":
            return f"{value:.{digits}g}"
        return format_quantity(value, self.dimension, self.unit, digits)

    def display(self, value):
        """SI value(s) in this axis's unit."""
        from cvtlab.units import from_si

        if self.dimension == "dimensionless":
            return value
        shown = np.asarray(value, float) * from_si(1.0, self.dimension, self.unit)
        return np.vectorize(lambda v: float(f"{v:.12g}"))(shown)  # no 37.99999999999999

    @property
    def column(self) -> str:
        """Output column name with its unit (``secondary.helix_angle_deg``)."""
        suffix = re.sub(r"[^A-Za-z0-9]+", "_", self.unit.replace("/", "_per_")).strip("_")
        return f"{self.key}_{suffix}" if suffix else self.key


_RANGE = re.compile(r"^(?P<low>.+?)\s*\.\.\s*(?P<high>.+?)(?:\s+step\s+(?P<step>.+))?$")


def _quantity(text: str, dimension: str, unit: str, option: str) -> float:
    """A number with a unit, or a bare number in ``unit`` (the range's unit)."""
    from cvtlab.errors import UnitError
    from cvtlab.units import to_si

    text = text.strip()
    if dimension == "dimensionless":
        try:
            return float(text)
        except ValueError:
            raise SetupError("expected a number", file="command line", key=option,
                             value=text) from None
    try:
        float(text)
        bare = True
    except ValueError:
        bare = False
    if bare and not unit:
        raise UnitError("every number needs a unit, e.g. '24..42 deg step 2'",
                        file="command line", key=option, value=text)
    try:
        return to_si(f"{text} {unit}" if bare else text, dimension)
    except UnitError as exc:
        raise UnitError(exc.detail, file="command line", key=option, value=text) from None


def _split_unit(text: str) -> tuple[str, str]:
    """``"24..42 deg step 2"`` -> (``"24..42 step 2"``, ``"deg"``): the unit written once
    after the range applies to every bare number."""
    match = re.match(r"^(?P<head>.*?\d)\s*(?P<unit>[A-Za-z%][^\s]*)?(?P<rest>(\s+step\s+.*)?)$",
                     text.strip())
    if match and match.group("unit") and ".." in match.group("head"):
        return match.group("head") + match.group("rest"), match.group("unit")
    return text, ""


def parse_axis(text: str, setup, *, option: str = "--vary", require_range: bool = True) -> Axis:
    """An axis from ``KEY=LO..HI UNIT [step S]``, ``KEY=A,B,C UNIT`` or (a knob,
    ``require_range=False``) ``KEY``.

    Raises
    ------
    SetupError
        Naming the option and the text: unknown key, no unit, a range the setup field
        refuses (checked on both ends by rebuilding the setup), low >= high, step <= 0.
    """
    text = str(text).strip()
    key, sep, spec = (part.strip() for part in text.partition("="))
    where = f"{option} {key}" if key else option
    if not sep or not spec:
        key = knob_key(key, setup)  # the bare twist knob on a hole setup is the hole
        where = f"{option} {key}"
    field = field_of(key, option)
    integer = field.metadata["kind"] == "integer"
    dimension = field.metadata.get("dimension", "dimensionless")
    knob = KNOBS.get(key)
    unit = knob.unit if knob else (field.metadata.get("unit") or "")
    current = value_of(setup, key)
    if not sep or not spec:
        if require_range or knob is None:
            raise SetupError("expected KEY=LOW..HIGH UNIT [step STEP] or KEY=A,B,C UNIT, e.g. "
                             "'secondary.helix_angle=24..42 deg step 2'", file="command line",
                             key=option, value=text)
        if current is None:
            raise SetupError("the setup does not set this value, so it has no default range; "
                             "give KEY=LOW..HIGH UNIT", file="command line", key=where)
        low, high = default_bounds(knob, setup)
        axis = Axis(key, dimension, unit, low, high, None, None, integer)
    else:
        body, written_unit = _split_unit(spec)
        unit_for_bare = written_unit
        match = _RANGE.match(body)
        if match:
            low = _quantity(match.group("low"), dimension, unit_for_bare, where)
            high = _quantity(match.group("high"), dimension, unit_for_bare, where)
            step = (None if match.group("step") is None else
                    abs(_quantity(match.group("step"), dimension, unit_for_bare, where)))
            if not low < high:
                raise SetupError("expected LOW < HIGH", file="command line", key=where,
                                 value=spec)
            if step is not None and not step > 0:
                raise SetupError("expected a step > 0", file="command line", key=where,
                                 value=spec)
            axis = Axis(key, dimension, written_unit or unit, low, high, step, None, integer)
        else:
            items = [s for s in re.split(r"\s*,\s*", spec) if s]
            written_unit = ""
            last = items[-1].split() if items else []
            if len(last) > 1:
                written_unit = last[-1]
            values = tuple(_quantity(item if len(item.split()) > 1 else item, dimension,
                                     written_unit, where) for item in items)
            if not values:
                raise SetupError("expected values", file="command line", key=where, value=spec)
            axis = Axis(key, dimension, written_unit or unit, min(values), max(values), None,
                        values, integer)
    if integer:
        written = [axis.low, axis.high, *(axis.values or ()),
                   *(() if axis.step is None else (axis.step,))]
        if any(not _whole(v) for v in written):
            raise SetupError("this field is a whole number (a hole, a count): give whole "
                             "numbers, e.g. 'secondary.torsion_preload_hole=4..8 step 1'",
                             file="command line", key=where, value=spec)
    check_axis(axis, setup, option)
    return axis


def _whole(value) -> bool:
    return bool(np.isfinite(value) and abs(value - round(value)) <= 1e-9)


def default_bounds(knob: Knob, setup) -> tuple[float, float]:
    """A knob's default range about the setup's value (SI): what a tuner would try."""
    value = value_of(setup, knob.key)
    key = knob.key
    if key == "secondary.helix_angle":
        return max(15 * DEG, value - 12 * DEG), min(65 * DEG, value + 12 * DEG)
    if key == "secondary.torsion_preload":
        return max(0.0, value - 4 * TORSION_HOLE), min(720 * DEG, value + 4 * TORSION_HOLE)
    if key == HOLE_KEY:  # four holes either side, within the part's 0..720 deg of twist
        secondary = setup.secondary
        first = max(0.0, math.ceil(secondary.torsion_hole_zero - 1e-9))
        last = min(50.0, math.floor(secondary.torsion_hole_zero
                                    + 720 * DEG / secondary.torsion_hole_pitch + 1e-9))
        return max(first, value - 4.0), min(last, value + 4.0)
    if key == "primary.spring_installed_length":
        free = setup.primary.spring_free_length or value
        shortest = value - 0.5 * INCH
        return max(shortest, setup.primary.max_travel + 0.1 * INCH, 0.5 * value), free
    if key == "primary.spring_free_length":
        return max(setup.primary.spring_installed_length, 0.8 * value), 1.3 * value
    if key == "primary.flyweight_mass":
        return 0.7 * value, 1.5 * value
    return 0.75 * value, 1.3 * value


def check_axis(axis: Axis, setup, option: str = "--vary") -> None:
    """Both ends of the axis lie in the field's range and make a valid setup (the part's
    own checks), else SetupError."""
    from cvtlab.parts.spec import in_range, range_text

    meta = field_of(axis.key, option).metadata
    for end in (axis.low, axis.high):
        if not in_range(end, meta):
            raise SetupError(f"{axis.text(end)} makes an invalid setup: out of range, "
                             f"expected {range_text(meta)}", file="command line",
                             key=f"{option} {axis.key}", value=axis.text(end))
        try:
            tuned_setup(setup, {axis.key: end})
        except SetupError as exc:
            raise SetupError(f"{axis.text(end)} makes an invalid setup: {exc}",
                             file="command line", key=f"{option} {axis.key}",
                             value=axis.text(end)) from None
        except TypeError:
            raise SetupError("not a number-valued field", file="command line",
                             key=f"{option} {axis.key}") from None


def scaled_flyweight(primary, mass):
    """The primary with flyweights of ``mass`` per arm: a weight of the same shape, so a
    first and second moment the setup gives scale with the mass (m r_cg and the integral
    of u^2 dm are both proportional to it)."""
    factor = mass / primary.flyweight_mass
    changes = {"flyweight_mass": mass}
    for name in ("flyweight_first_moment", "flyweight_second_moment"):
        if getattr(primary, name) is not None:
            changes[name] = getattr(primary, name) * factor
    return dataclasses.replace(primary, **changes)


def tuned_setup(setup, values: dict):
    """``setup`` with SI ``values`` (:func:`cvtlab.io.overrides.with_values`), the flyweight
    mass as :func:`scaled_flyweight` (same shape), a whole-number field (a preload hole) as
    an int (SetupError if it is not whole), and a twist on a hole setup dropping the hole
    (as :func:`cvtlab.io.overrides.override_setup` does: the derived twist would win)."""
    from cvtlab.io.overrides import with_values

    values = dict(values)
    mass = values.pop("primary.flyweight_mass", None)
    if mass is not None:
        setup = dataclasses.replace(setup, primary=scaled_flyweight(setup.primary, float(mass)))
    whole = {}
    for key in [k for k in values if _is_integer(k)]:
        value = float(values.pop(key))
        if not _whole(value):
            raise SetupError("expected a whole number", key=key, value=value)
        whole[key] = int(round(value))
    if TWIST_KEY in values and uses_hole(setup) and HOLE_KEY not in whole:
        setup = dataclasses.replace(setup, secondary=dataclasses.replace(
            setup.secondary, torsion_preload_hole=None, torsion_preload=float(
                values.pop(TWIST_KEY))))
    changes: dict = {}
    for key, value in whole.items():
        section, name = key.split(".", 1)
        changes.setdefault(section, {})[name] = value
    if changes:
        setup = dataclasses.replace(setup, **{
            section: dataclasses.replace(getattr(setup, section), **fields)
            for section, fields in changes.items()})
    return with_values(setup, values) if values else setup


def _is_integer(key: str) -> bool:
    from cvtlab.parts import SECTIONS
    from cvtlab.parts.spec import part_fields

    section, _, name = key.partition(".")
    if section not in SECTIONS or "[" in name:
        return False
    return any(f.name == name and f.metadata["kind"] == "integer"
               for f in part_fields(SECTIONS[section]))


def overrides(setup, values: dict, axes) -> list[str]:
    """``KEY=VALUE`` texts (with units) that make ``values`` from ``setup``, for
    :func:`cvtlab.io.overrides.override_setup` (a same-shape flyweight sets its moments)."""
    from cvtlab.units import format_quantity

    by_key = {a.key: a for a in axes}
    out = []
    for key, value in values.items():
        hole = _hole_of(setup, value) if key == TWIST_KEY else None
        if hole is not None:  # a real hole's twist: keep the setup a hole setup
            out.append(f"{HOLE_KEY}={hole}")
            continue
        axis = by_key.get(key)
        if axis is None:
            meta = field_of(key).metadata
            unit = KNOBS[key].unit if key in KNOBS else (meta.get("unit") or "")
            axis = Axis(key, meta.get("dimension", "dimensionless"), unit, value, value)
        out.append(f"{key}={axis.text(value, 8)}")
        if key == "primary.flyweight_mass":
            factor = value / setup.primary.flyweight_mass
            for name, dimension, unit in (("flyweight_first_moment", "first_moment", "kg*m"),
                                          ("flyweight_second_moment", "inertia", "kg*m^2")):
                moment = getattr(setup.primary, name)
                if moment is not None:
                    out.append(f"primary.{name}="
                               f"{format_quantity(moment * factor, dimension, unit, 8)}")
    return out


def _hole_of(setup, twist) -> int | None:
    """The hole whose twist is ``twist`` on a hole setup (None: not a hole's twist)."""
    if not uses_hole(setup):
        return None
    hole = twist / setup.secondary.torsion_hole_pitch + setup.secondary.torsion_hole_zero
    return int(round(hole)) if abs(hole - round(hole)) <= 1e-6 else None


def check_keys(axes, option: str = "--vary") -> None:
    """No key varied twice, and not both the twist and the hole (the hole would win)."""
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise SetupError("a key is varied twice", file="command line", key=option,
                         value=keys)
    if TWIST_KEY in keys and HOLE_KEY in keys:
        raise SetupError(f"vary {TWIST_KEY} (a twist) or {HOLE_KEY} (a hole), not both",
                         file="command line", key=option, value=keys)


def proportional_mass(setup) -> bool:
    """Whether the flyweight force scales with ``primary.flyweight_mass`` (a same-shape
    weight, :func:`scaled_flyweight`): then the batch varies it as a factor on C(s)."""
    cached = setup.__dict__.get("_proportional_mass")
    if cached is not None:
        return cached
    primary = setup.primary
    travel = np.linspace(0.0, primary.max_travel, 41)
    base = np.asarray(primary.flyweights().coefficient(travel), float)
    heavier = scaled_flyweight(primary, primary.flyweight_mass * 1.25)
    scaled = np.asarray(heavier.flyweights().coefficient(travel), float)
    found = bool(np.allclose(scaled, 1.25 * base, rtol=1e-9, atol=0.0))
    setup.__dict__["_proportional_mass"] = found
    return found


_PRIMARY_SPRING = ("primary.spring_rate", "primary.spring_free_length",
                   "primary.spring_installed_length")
_SECONDARY_SPRING = ("secondary.spring_rate", "secondary.spring_free_length",
                     "secondary.spring_installed_length")
_DIRECT = {"secondary.helix_angle": "helix_angle", "secondary.torsion_rate": "torsion_rate",
           "secondary.torsion_preload": "torsion_preload"}


def batch_keys(setup) -> set[str]:
    """The keys :func:`cvtlab.api.shift_metrics` varies without a new model for this setup."""
    keys = set(_DIRECT) | set(_SECONDARY_SPRING)
    if uses_hole(setup):
        keys.add(HOLE_KEY)  # the batch takes the hole's twist
    if setup.primary.spring_points is None:
        keys |= set(_PRIMARY_SPRING)
    if proportional_mass(setup):
        keys.add("primary.flyweight_mass")
    return keys


def batch_arguments(setup, values: dict) -> dict:
    """The batch's tune arrays (:func:`cvtlab.solvers.shift_batch.shift_metrics_batch`) for
    SI ``values`` of batch keys: pretension = rate x (free - installed), thesis eq 15."""
    out = {}
    if "primary.flyweight_mass" in values:
        out["flyweight_mass_scale"] = (np.asarray(values["primary.flyweight_mass"], float)
                                       / setup.primary.flyweight_mass)
    for keys, rate_name, preload_name, part in (
            (_PRIMARY_SPRING, "spring_rate", "spring_preload", setup.primary),
            (_SECONDARY_SPRING, "secondary_spring_rate", "secondary_spring_preload",
             setup.secondary)):
        if any(k in values for k in keys):
            rate, free, installed = (np.asarray(values.get(k, getattr(part, k.split(".")[1])),
                                                float) for k in keys)
            out[rate_name] = rate
            out[preload_name] = rate * (free - installed)
    for key, name in _DIRECT.items():
        if key in values:
            out[name] = np.asarray(values[key], float)
    if HOLE_KEY in values:
        out["torsion_preload"] = hole_twist(setup, values[HOLE_KEY])
    return out
