"""Mass properties of flyweights (and any rigid part) from geometry, and tuners' what-ifs.

A :class:`MassProperties` is a mass, a centre of mass and the inertia tensor about the
centre of mass, in SI units (kg, m, kg*m^2) and in the part's own frame. The tensor is
``I = integral of (|r|^2 E - r r^T) dm``, so products of inertia are *minus*
``integral of x y dm`` (SolidWorks prints ``+integral of x y dm`` as "Ixy"; principal moments
are the same either way).

Where the numbers come from:

* :meth:`MassProperties.from_volume`: volume x density (the thesis's SolidWorks flyweight,
  seed section 3.2.3: 0.43 in^3 x 0.28 lb/in^3 = 0.1204 lb, printed as 0.12 lb);
* :meth:`MassProperties.from_polygon`: a planar profile extruded by a thickness, by the
  exact polygon (shoelace / Green's theorem) integrals;
* :meth:`MassProperties.from_mesh`: a closed STL mesh, through ``trimesh`` (the ``mesh``
  extra: ``pip install 'cvtlab[mesh]'``).

What-ifs a tuner tries: :meth:`~MassProperties.ground` removes a body (material ground off
the cam: "0.025 in off the cam can move engine speed by up to 500 rpm", thesis section
2.2.3), :meth:`~MassProperties.with_rivet` / :meth:`~MassProperties.with_set_screw` add one,
``a + b`` combines parts about a common origin (parallel-axis theorem). For cvtlab's
``pivot_arm`` flyweight model, :meth:`~MassProperties.pivot_arm_moments` gives the first and
second moments about the pivot and :meth:`~MassProperties.setup_values` the setup fields.

Examples
--------
The thesis flyweight (SolidWorks output, seed section 3.2.3):

>>> from cvtlab.parts.mass_properties import MassProperties
>>> fly = MassProperties.from_volume("0.43 in^3", "0.28 lb/in^3")
>>> round(fly.mass / 0.45359237, 4)  # lb
0.1204
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cvtlab import units
from cvtlab.errors import SetupError, UnitError
from cvtlab.units import format_quantity

__all__ = ["MassProperties", "PivotArmMoments", "combine", "edge_strip"]

_E = np.eye(3)


def _si(value, unit: str, what: str) -> float:
    """A float (already SI) or a quantity string with a unit -> SI float in ``unit``."""
    if isinstance(value, bool):
        raise UnitError(f"{what}: expected a number or a quantity string", value=value)
    if isinstance(value, int | float | np.floating | np.integer):
        return float(value)
    if not isinstance(value, str):
        raise UnitError(f"{what}: expected a number (SI) or a quantity string", value=value)
    try:
        ureg = units.registry()
        quantity = ureg.Quantity(value)
        if not isinstance(quantity, ureg.Quantity) or quantity.dimensionless:
            raise UnitError(f"{what}: '{value}' has no unit; e.g. '{value} {unit}'", value=value)
        return float(quantity.to(unit).magnitude)
    except UnitError:
        raise
    except Exception as exc:  # pint raises several unrelated types for bad text
        raise UnitError(f"{what}: cannot read '{value}' as {unit} ({exc})", value=value) \
            from None


def _vector(value, what: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise SetupError(f"{what} must be three finite numbers (m)", value=value)
    return array


def _unit(value, what: str) -> np.ndarray:
    array = _vector(value, what)
    norm = np.linalg.norm(array)
    if norm == 0.0:
        raise SetupError(f"{what} must not be the zero vector", value=value)
    return array / norm


def _shift(mass: float, offset: np.ndarray) -> np.ndarray:
    """Parallel-axis term: tensor of a point mass at ``offset``, m (|d|^2 E - d d^T)."""
    return mass * (float(offset @ offset) * _E - np.outer(offset, offset))


@dataclass(frozen=True)
class PivotArmMoments:
    """Moments of one flyweight arm about its pivot, in cvtlab's arm frame.

    ``u`` runs along the arm (pivot toward the roller), ``w`` is the pivot axis and
    ``v = w x u``; a material point sits at radius ``r_pivot + u sin(theta) + v cos(theta)``
    (:mod:`cvtlab.parts.flyweights`), so the inertia about the shaft axis is
    ``J = m r_p^2 + 2 r_p (S_u sin + S_v cos) + I_uu sin^2 + 2 I_uv sin cos + I_vv cos^2
    + out_of_plane``.

    Attributes
    ----------
    mass : float
        kg.
    first_moment : (float, float)
        ``(S_u, S_v)`` = integral of (u, v) dm, kg*m (``pivot_arm_table(first_moment=)``).
    second_moment : (float, float, float)
        ``(I_uu, I_vv, I_uv)`` = integral of (u^2, v^2, u v) dm, kg*m^2
        (``pivot_arm_table(second_moment=)``).
    out_of_plane : float
        Integral of w^2 dm, kg*m^2 (a constant ``own_inertia`` about the shaft).
    cg_distance, cg_angle : float
        C.g. distance from the pivot axis (m) and its angle from the arm line (rad).
    about_pivot_axis : float
        Moment of inertia about the pivot axis, ``I_uu + I_vv``, kg*m^2.
    """

    mass: float
    first_moment: tuple[float, float]
    second_moment: tuple[float, float, float]
    out_of_plane: float
    cg_distance: float
    cg_angle: float
    about_pivot_axis: float


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass, centre of mass and inertia tensor about the centre of mass (SI, part frame).

    Parameters
    ----------
    mass : float
        kg, > 0.
    centre_of_mass : sequence of 3 float
        m.
    inertia : 3x3 array
        kg*m^2 about the centre of mass, symmetric, a physical tensor (principal moments
        >= 0, each no larger than the sum of the other two); zeros for a point mass.
    """

    mass: float
    centre_of_mass: np.ndarray
    inertia: np.ndarray

    def __post_init__(self):
        mass = float(self.mass)
        if not (math.isfinite(mass) and mass > 0.0):
            raise SetupError("mass must be a positive finite number (kg); removing at least "
                             "as much as the part weighs leaves nothing", value=mass)
        centre = _vector(self.centre_of_mass, "centre_of_mass")
        tensor = np.array(self.inertia, dtype=float)
        if tensor.shape != (3, 3) or not np.all(np.isfinite(tensor)):
            raise SetupError("inertia must be a finite 3x3 tensor (kg*m^2)", value=tensor)
        scale = max(float(np.trace(tensor)), 1e-300)
        if np.max(np.abs(tensor - tensor.T)) > 1e-9 * scale:
            raise SetupError("inertia tensor must be symmetric", value=tensor)
        tensor = 0.5 * (tensor + tensor.T)
        moments = np.linalg.eigvalsh(tensor)
        slack = 1e-9 * scale
        if moments[0] < -slack or moments[2] > moments[0] + moments[1] + slack:
            raise SetupError("not a physical inertia tensor (a principal moment is negative "
                             "or exceeds the sum of the other two): was more removed than "
                             "the part holds, or outside it?", value=moments.tolist())
        for name, value in (("mass", mass), ("centre_of_mass", centre), ("inertia", tensor)):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    # -- constructors ---------------------------------------------------------------------
    @classmethod
    def point_mass(cls, mass, position=(0.0, 0.0, 0.0)) -> MassProperties:
        """A point mass (kg, or a string such as ``"3 g"``) at ``position`` (m)."""
        return cls(_si(mass, "kg", "mass"), _vector(position, "position"), np.zeros((3, 3)))

    @classmethod
    def from_volume(cls, volume, density, *, centre_of_mass=(0.0, 0.0, 0.0),
                    inertia=None) -> MassProperties:
        """Mass = volume x density; the c.g. and tensor when known (default: point mass).

        Parameters
        ----------
        volume : float or str
            m^3, or e.g. ``"0.43 in^3"``.
        density : float or str
            kg/m^3, or e.g. ``"0.28 lb/in^3"`` (steel ~7850 kg/m^3 = 0.284 lb/in^3).
        centre_of_mass : sequence of 3 float, optional
            m.
        inertia : 3x3 array, optional
            kg*m^2 about the c.g.

        Examples
        --------
        >>> fly = MassProperties.from_volume("0.43 in^3", "0.28 lb/in^3")
        >>> round(fly.mass * 1000, 2)  # g
        54.61
        """
        volume, density = _si(volume, "m^3", "volume"), _si(density, "kg/m^3", "density")
        if not (volume > 0.0 and density > 0.0):
            raise SetupError("volume and density must be > 0", value=(volume, density))
        mass = volume * density
        tensor = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
        return cls(mass, _vector(centre_of_mass, "centre_of_mass"), tensor)

    @classmethod
    def box(cls, size, density, *, centre=(0.0, 0.0, 0.0)) -> MassProperties:
        """A rectangular block of edges ``size`` (m) along x, y, z: ``I_xx = m (b^2 + c^2)/12``.

        Examples
        --------
        >>> block = MassProperties.box((0.02, 0.01, 0.005), 7850.0)
        >>> round(float(block.inertia[2, 2] / (block.mass * (0.02**2 + 0.01**2) / 12)), 12)
        1.0
        """
        a, b, c = (float(s) for s in _vector(size, "size"))
        rho = _si(density, "kg/m^3", "density")
        if min(a, b, c) <= 0.0 or rho <= 0.0:
            raise SetupError("box edges (m) and density must be > 0", value=(size, density))
        mass = a * b * c * rho
        return cls(mass, _vector(centre, "centre"),
                   mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b]))

    @classmethod
    def cylinder(cls, radius, length, mass, *, centre=(0.0, 0.0, 0.0),
                 axis=(0.0, 0.0, 1.0)) -> MassProperties:
        """A solid cylinder of given mass: ``m r^2 / 2`` about its axis, ``m (3 r^2 + L^2)/12``
        across it (a rivet or set screw)."""
        r, length = _si(radius, "m", "radius"), _si(length, "m", "length")
        if r <= 0.0 or length <= 0.0:
            raise SetupError("cylinder radius and length must be > 0 m", value=(r, length))
        m, n = _si(mass, "kg", "mass"), _unit(axis, "axis")
        across = m * (3.0 * r * r + length * length) / 12.0
        tensor = across * _E + (m * r * r / 2.0 - across) * np.outer(n, n)
        return cls(m, _vector(centre, "centre"), tensor)

    @classmethod
    def from_polygon(cls, points, thickness, density, *, holes=(),
                     z_mid: float = 0.0) -> MassProperties:
        """A planar profile in the x-y plane extruded along z by ``thickness``.

        Exact polygon integrals (Green's theorem, the "shoelace" sums) give the area, the
        centroid and ``integral of x^2, y^2, x y dA``; the extrusion over
        ``[z_mid - t/2, z_mid + t/2]`` adds ``m t^2 / 12`` to the two in-plane axes.

        Parameters
        ----------
        points : (N, 2) array
            Profile vertices in m, in order (either direction; not closed again), a simple
            polygon (edges must not cross).
        thickness : float or str
            Extrusion, m (or e.g. ``"0.25 in"``).
        density : float or str
            kg/m^3 (or e.g. ``"7.85 g/cm^3"``).
        holes : sequence of (M, 2) arrays, optional
            Through holes (e.g. the pivot bore), subtracted.
        z_mid : float
            Mid-plane of the extrusion, m.

        Examples
        --------
        A 30 x 10 mm plate 5 mm thick: ``I_zz = m (a^2 + b^2) / 12``.

        >>> plate = MassProperties.from_polygon(
        ...     [(0, 0), (0.03, 0), (0.03, 0.01), (0, 0.01)], 0.005, 7850.0)
        >>> [round(float(v), 6) for v in plate.centre_of_mass]
        [0.015, 0.005, 0.0]
        >>> round(float(plate.inertia[2, 2] / (plate.mass * (0.03**2 + 0.01**2) / 12)), 12)
        1.0
        """
        t = _si(thickness, "m", "thickness")
        rho = _si(density, "kg/m^3", "density")
        if t <= 0.0 or rho <= 0.0:
            raise SetupError("thickness and density must be > 0", value=(thickness, density))
        solid = cls._prism(points, t, rho, z_mid, "points")
        for index, hole in enumerate(holes):
            solid = solid.ground(cls._prism(hole, t, rho, z_mid, f"holes[{index}]"))
        return solid

    @classmethod
    def _prism(cls, points, t: float, rho: float, z_mid: float, what: str) -> MassProperties:
        xy = np.asarray(points, dtype=float)
        if xy.ndim != 2 or xy.shape[1] != 2 or len(xy) < 3 or not np.all(np.isfinite(xy)):
            raise SetupError(f"{what}: expected three or more (x, y) points in m", value=points)
        if np.allclose(xy[0], xy[-1]):
            xy = xy[:-1]  # a closed ring repeats its first point
        _check_simple(xy, what)
        x, y = xy[:, 0], xy[:, 1]
        xn, yn = np.roll(x, -1), np.roll(y, -1)
        cross = x * yn - xn * y  # Green's theorem: sums over the edges
        area = cross.sum() / 2.0
        if abs(area) <= 1e-15 * max(float(np.ptp(x) * np.ptp(y)), 1e-300):
            raise SetupError(f"{what}: the polygon has no area", value=points)
        sign = 1.0 if area > 0 else -1.0  # clockwise profiles integrate negative
        area *= sign
        sx = sign * ((x + xn) * cross).sum() / 6.0  # integral of x dA
        sy = sign * ((y + yn) * cross).sum() / 6.0
        ixx = sign * ((x * x + x * xn + xn * xn) * cross).sum() / 12.0  # integral of x^2 dA
        iyy = sign * ((y * y + y * yn + yn * yn) * cross).sum() / 12.0
        ixy = sign * ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * cross).sum() / 24.0
        cx, cy = sx / area, sy / area
        mass = rho * t * area
        # second moments about the centroid (parallel axis within the plane)
        xx = rho * t * (ixx - area * cx * cx)
        yy = rho * t * (iyy - area * cy * cy)
        xy_ = rho * t * (ixy - area * cx * cy)
        zz = mass * t * t / 12.0
        tensor = np.array([[yy + zz, -xy_, 0.0], [-xy_, xx + zz, 0.0], [0.0, 0.0, xx + yy]])
        return cls(mass, np.array([cx, cy, z_mid]), tensor)

    @classmethod
    def from_mesh(cls, mesh, density, *, length_unit: str,
                  require_watertight: bool = True) -> MassProperties:
        """Mass properties of a closed triangle mesh (an STL file or a ``trimesh.Trimesh``).

        Parameters
        ----------
        mesh : str, Path or trimesh.Trimesh
            The mesh.
        density : float or str
            kg/m^3, or e.g. ``"0.28 lb/in^3"``.
        length_unit : str
            Unit of the mesh coordinates (``"mm"``, ``"in"``, ``"m"``): STL files carry
            none, and CAD tools export millimetres or inches.
        require_watertight : bool
            An open mesh has no defined volume or inertia: raise (default) or warn.

        Raises
        ------
        SetupError
            trimesh is not installed, the file cannot be read, the mesh is open (not
            watertight) or its faces point inward (negative volume).
        """
        try:
            import trimesh
        except ImportError:
            raise SetupError("from_mesh needs the optional package trimesh: "
                             "pip install 'cvtlab[mesh]'") from None
        label = str(mesh) if isinstance(mesh, str | Path) else "<mesh>"
        if isinstance(mesh, str | Path):
            try:
                mesh = trimesh.load(Path(mesh), force="mesh")
            except Exception as exc:  # trimesh raises many types for unreadable files
                raise SetupError(f"cannot read the mesh ({exc})", file=label) from None
        scale = _si(f"1 {length_unit}", "m", "length_unit")
        rho = _si(density, "kg/m^3", "density")
        if not mesh.is_watertight:
            message = ("the mesh is not watertight (it has open edges or holes), so its "
                       "volume and inertia are not defined; close it in the CAD tool")
            if require_watertight:
                raise SetupError(message + " or pass require_watertight=False", file=label)
            warnings.warn(f"{label}: {message}", stacklevel=2)
        props = trimesh.triangles.mass_properties(mesh.triangles, density=1.0)
        if props.volume <= 0.0:
            raise SetupError("the mesh has no positive volume (faces point inward?)",
                             file=label, value=float(props.volume))
        return cls(rho * props.volume * scale**3, np.asarray(props.center_mass) * scale,
                   rho * np.asarray(props.inertia) * scale**5)

    # -- transfers ------------------------------------------------------------------------
    def inertia_about(self, point) -> np.ndarray:
        """Inertia tensor about ``point`` (m), axes parallel to the part frame:
        ``I_c + m (|d|^2 E - d d^T)``, ``d = c.g. - point`` (parallel-axis theorem)."""
        return self.inertia + _shift(self.mass, self.centre_of_mass - _vector(point, "point"))

    def moment_about_axis(self, point, direction) -> float:
        """Moment of inertia about the axis through ``point`` along ``direction``, kg*m^2."""
        n = _unit(direction, "direction")
        return float(n @ self.inertia_about(point) @ n)

    def first_moment_about(self, point) -> np.ndarray:
        """First mass moment about ``point``: ``m (c.g. - point)``, kg*m."""
        return self.mass * (self.centre_of_mass - _vector(point, "point"))

    def first_moment_about_axis(self, point, direction) -> float:
        """Mass times the c.g.'s distance from an axis (``flyweight_first_moment``), kg*m."""
        n = _unit(direction, "direction")
        d = self.centre_of_mass - _vector(point, "point")
        return self.mass * float(np.linalg.norm(d - (d @ n) * n))

    def principal_moments(self) -> tuple[np.ndarray, np.ndarray]:
        """Principal moments about the c.g. (ascending, kg*m^2) and their axes (columns)."""
        values, axes = np.linalg.eigh(self.inertia)
        return values, axes

    def translated(self, offset) -> MassProperties:
        """The same body moved by ``offset`` (m)."""
        return MassProperties(self.mass, self.centre_of_mass + _vector(offset, "offset"),
                              self.inertia)

    def rotated(self, rotation, about=(0.0, 0.0, 0.0)) -> MassProperties:
        """The body turned by the 3x3 rotation matrix ``rotation`` about ``about``."""
        R = np.asarray(rotation, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R @ R.T, _E, atol=1e-12) or \
                np.linalg.det(R) < 0:
            raise SetupError("rotation must be a proper 3x3 rotation matrix", value=rotation)
        pivot = _vector(about, "about")
        return MassProperties(self.mass, pivot + R @ (self.centre_of_mass - pivot),
                              R @ self.inertia @ R.T)

    # -- combining ------------------------------------------------------------------------
    def __add__(self, other: MassProperties) -> MassProperties:
        return combine((self, other))

    def __sub__(self, other: MassProperties) -> MassProperties:
        return combine((self, other), signs=(1.0, -1.0))

    def ground(self, removed: MassProperties) -> MassProperties:
        """The part with ``removed`` (material ground or drilled off) taken away.

        Mass, c.g. and inertia update consistently: ``ground + removed`` gives back the
        original. Build the removed body with :meth:`from_polygon` (a region across the
        thickness, e.g. :func:`edge_strip` along the cam face, or a face slab of the
        grinding depth with ``z_mid`` at the face) or :meth:`box`. Whether it lies inside
        the part is not checked; a tensor that comes out unphysical is refused.

        Examples
        --------
        >>> plate = MassProperties.box((0.03, 0.01, 0.005), 7850.0)
        >>> slab = MassProperties.box((0.03, 0.01, 0.0005), 7850.0, centre=(0, 0, 0.00225))
        >>> ground = plate.ground(slab)
        >>> round(ground.mass / plate.mass, 12), bool(ground.centre_of_mass[2] < 0)
        (0.9, True)
        """
        return self - removed

    def with_point_mass(self, mass, position) -> MassProperties:
        """The part with a point mass (kg or e.g. ``"2 g"``) added at ``position`` (m)."""
        return self + MassProperties.point_mass(mass, position)

    def with_rivet(self, mass, position, *, diameter=None, length=None,
                   axis=(0.0, 0.0, 1.0)) -> MassProperties:
        """The part with a rivet added: a point mass, or a small cylinder (``diameter``,
        ``length`` in m or with units) along ``axis`` centred at ``position``.

        Examples
        --------
        A 3 g rivet 20 mm from the c.g. moves it by ``m r / M``:

        >>> arm = MassProperties.box((0.03, 0.01, 0.005), 7850.0)
        >>> heavier = arm.with_rivet(0.003, (0.02, 0.0, 0.0))
        >>> round(float(heavier.centre_of_mass[0]) / (0.003 * 0.02 / heavier.mass), 12)
        1.0
        """
        if diameter is None and length is None:
            return self.with_point_mass(mass, position)
        if diameter is None or length is None:
            raise SetupError("give both diameter and length for a cylindrical insert, or "
                             "neither for a point mass", value=(diameter, length))
        insert = MassProperties.cylinder(_si(diameter, "m", "diameter") / 2.0, length, mass,
                                         centre=position, axis=axis)
        return self + insert

    def with_set_screw(self, mass, position, *, diameter=None, length=None,
                       axis=(0.0, 0.0, 1.0)) -> MassProperties:
        """The part with a set screw added (the same physics as :meth:`with_rivet`)."""
        return self.with_rivet(mass, position, diameter=diameter, length=length, axis=axis)

    # -- cvtlab's pivot_arm model ---------------------------------------------------------
    def pivot_arm_moments(self, pivot, pivot_axis, arm_direction) -> PivotArmMoments:
        """First and second moments about the pivot in the arm frame (:class:`PivotArmMoments`).

        Parameters
        ----------
        pivot : sequence of 3 float
            A point on the pivot axis (centre of the pivot bore), m.
        pivot_axis : sequence of 3 float
            Direction of the pivot pin; its sign picks ``v = pivot_axis x arm``, which must
            point away from the shaft when the arm lies along the shaft axis.
        arm_direction : sequence of 3 float
            From the pivot toward the roller (cvtlab's ``u``); only its part normal to the
            pivot axis counts.
        """
        w = _unit(pivot_axis, "pivot_axis")
        along = _vector(arm_direction, "arm_direction")
        u = along - (along @ w) * w
        if np.linalg.norm(u) < 1e-12 * max(np.linalg.norm(along), 1e-300):
            raise SetupError("arm_direction must not be parallel to the pivot axis",
                             value=arm_direction)
        u /= np.linalg.norm(u)
        v = np.cross(w, u)
        d = self.centre_of_mass - _vector(pivot, "pivot")
        # integral of r r^T dm about the pivot, from the tensor: tr(I)/2 E - I, plus m d d^T
        second = 0.5 * np.trace(self.inertia) * _E - self.inertia + self.mass * np.outer(d, d)
        su, sv = self.mass * float(d @ u), self.mass * float(d @ v)
        iuu, ivv, iuv = float(u @ second @ u), float(v @ second @ v), float(u @ second @ v)
        return PivotArmMoments(self.mass, (su, sv), (iuu, ivv, iuv), float(w @ second @ w),
                               math.hypot(su, sv) / self.mass, math.atan2(sv, su), iuu + ivv)

    def setup_values(self, pivot, pivot_axis) -> dict[str, str]:
        """The ``[primary]`` fields of one flyweight arm for the ``pivot_arm`` model.

        ``flyweight_mass``, ``flyweight_first_moment`` (mass x c.g. distance from the
        pivot axis) and ``flyweight_second_moment`` (moment of inertia about the pivot
        axis), as quantity strings. See :meth:`pivot_arm_moments` for the full set.

        Examples
        --------
        >>> arm = MassProperties.box((0.03, 0.01, 0.005), 7850.0, centre=(0.015, 0, 0))
        >>> arm.setup_values((0, 0, 0), (0, 0, 1))["primary.flyweight_mass"]
        '11.775 g'
        """
        return {
            "primary.flyweight_mass": format_quantity(self.mass, "mass", "g"),
            "primary.flyweight_first_moment": format_quantity(
                self.first_moment_about_axis(pivot, pivot_axis), "first_moment", "kg*m"),
            "primary.flyweight_second_moment": format_quantity(
                self.moment_about_axis(pivot, pivot_axis), "inertia", "kg*m^2"),
        }

    def __repr__(self) -> str:
        c = ", ".join(f"{v:.6g}" for v in self.centre_of_mass)
        moments = ", ".join(f"{v:.6g}" for v in self.principal_moments()[0])
        return (f"MassProperties(mass={self.mass:.6g} kg, centre_of_mass=({c}) m, "
                f"principal moments=({moments}) kg*m^2)")


def combine(parts, signs=None) -> MassProperties:
    """Sum (or, with ``signs`` of -1, remove) bodies about a common origin.

    ``m = sum s_i m_i``, ``c = sum s_i m_i c_i / m``, and the tensor about the new c.g. is
    ``sum s_i (I_i + m_i (|d_i|^2 E - d_i d_i^T))`` with ``d_i = c_i - c`` (parallel axis).
    Transfers are taken about the first body's c.g. to keep round-off small.
    """
    parts = list(parts)
    signs = [1.0] * len(parts) if signs is None else [float(s) for s in signs]
    if not parts or len(signs) != len(parts):
        raise SetupError("combine needs one sign per part", value=len(parts))
    origin = parts[0].centre_of_mass
    mass = sum(s * p.mass for s, p in zip(signs, parts, strict=True))
    if not mass > 0.0:
        raise SetupError("the removed bodies weigh at least as much as the part", value=mass)
    moment = sum(s * p.mass * (p.centre_of_mass - origin) for s, p in zip(signs, parts,
                                                                          strict=True))
    offset = moment / mass
    tensor = sum(s * (p.inertia + _shift(p.mass, p.centre_of_mass - origin))
                 for s, p in zip(signs, parts, strict=True))
    return MassProperties(mass, origin + offset, tensor - _shift(mass, offset))


def edge_strip(start, end, depth) -> np.ndarray:
    """The region within ``depth`` of the edge ``start -> end`` on its left side (the
    inside of a counter-clockwise profile): material ground off a cam face, as 4 points.

    Examples
    --------
    >>> edge_strip((0.0, 0.0), (0.01, 0.0), 0.000635).round(6).tolist()
    [[0.0, 0.0], [0.01, 0.0], [0.01, 0.000635], [0.0, 0.000635]]
    """
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    depth = _si(depth, "m", "depth")
    along = b - a
    length = float(np.hypot(*along))
    if a.shape != (2,) or b.shape != (2,) or length == 0.0 or depth <= 0.0:
        raise SetupError("edge_strip needs two distinct (x, y) points and a depth > 0",
                         value=(start, end, depth))
    inward = np.array([-along[1], along[0]]) / length * depth
    return np.array([a, b, b + inward, a + inward])


def _check_simple(xy: np.ndarray, what: str) -> None:
    """Refuse a profile whose edges cross (its area integrals would be meaningless)."""
    n = len(xy)
    a, b = xy, np.roll(xy, -1, axis=0)

    def orient(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))  # the first and last edges share a vertex
    i, j = i[keep], j[keep]
    crosses = ((orient(a[i], b[i], a[j]) * orient(a[i], b[i], b[j]) < 0)
               & (orient(a[j], b[j], a[i]) * orient(a[j], b[j], b[i]) < 0))
    if np.any(crosses):
        k = int(np.argmax(crosses))
        raise SetupError(f"{what}: the profile crosses itself (edges {int(i[k])} and "
                         f"{int(j[k])}); give the outline in order", value=xy.tolist())
