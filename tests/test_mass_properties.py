"""Mass properties from geometry: each check names its source and its tolerance."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from cvtlab.errors import CvtError, SetupError, UnitError
from cvtlab.parts.mass_properties import MassProperties, combine, edge_strip
from cvtlab.units import to_si

INCH, POUND = 0.0254, 0.45359237
LB_IN2 = POUND * INCH**2
STEEL = 7850.0  # kg/m^3
EXACT = 1e-12  # relative: closed-form against closed-form, only round-off between them


def _close(a, b, rel=EXACT):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(float(np.max(np.abs(b))), 1e-300)
    assert np.max(np.abs(a - b)) <= rel * scale, (a, b)


def _rectangle(x0, y0, a, b):
    return [(x0, y0), (x0 + a, y0), (x0 + a, y0 + b), (x0, y0 + b)]


def _box_tensor(mass, a, b, c):
    """Closed form for a block (any dynamics text): I_xx = m (b^2 + c^2) / 12, ..."""
    return mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


def test_thesis_volume_times_density():
    # Thesis section 3.2.3 (SolidWorks output): density 0.28 lb/in^3, volume 0.43 in^3,
    # mass printed as 0.12 lb. 0.43 x 0.28 = 0.1204 lb exactly; the printed mass is that to
    # two decimals (tolerance: half a unit of the last printed digit, 0.005 lb).
    fly = MassProperties.from_volume("0.43 in^3", "0.28 lb/in^3")
    _close(fly.mass, 0.1204 * POUND)
    assert abs(fly.mass / POUND - 0.12) <= 0.005
    same = MassProperties.from_volume(0.43 * INCH**3, 0.28 * POUND / INCH**3)  # SI floats
    _close(same.mass, fly.mass)


def test_thesis_tensor_transfers_to_the_output_frame():
    # Thesis section 3.2.3 prints the tensor at the c.g. (Lxx 0.01, Lyy 0.05, Lzz 0.05,
    # products 0.00 lb*in^2), the c.g. (0.71, 0.19, -0.19) in, and the tensor "taken at the
    # output coordinate system" (Ixx 0.01, Iyy 0.12, Izz 0.11, Ixy 0.02, Ixz -0.02,
    # Iyz -0.00). SolidWorks prints products as +integral of xy dm; cvtlab's tensor holds
    # minus that. Tolerance 0.01 lb*in^2: every printed input is rounded to 0.01 (0.005 on
    # each tensor entry, and the c.g. rounding moves m (y^2 + z^2) by up to 0.0045).
    centre = np.array([0.71, 0.19, -0.19]) * INCH
    fly = MassProperties.from_volume("0.43 in^3", "0.28 lb/in^3", centre_of_mass=centre,
                                     inertia=np.diag([0.01, 0.05, 0.05]) * LB_IN2)
    at_origin = fly.inertia_about((0.0, 0.0, 0.0)) / LB_IN2
    printed = np.array([[0.01, 0.02, -0.02], [0.02, 0.12, -0.00], [-0.02, -0.00, 0.11]])
    solidworks_sign = np.where(np.eye(3) == 1, 1.0, -1.0)
    assert np.max(np.abs(at_origin - printed * solidworks_sign)) <= 0.01
    values, _ = fly.principal_moments()  # printed principal moments 0.01, 0.05, 0.05
    _close(values, np.array([0.01, 0.05, 0.05]) * LB_IN2)


def test_rectangle_polygon_equals_the_block_formulas():
    # Closed form: mass rho a b c, c.g. at the middle, I = m (b^2 + c^2)/12 etc., no products.
    # The profile is given clockwise and away from the origin on purpose.
    a, b, c = 0.030, 0.012, 0.006
    points = _rectangle(0.05, -0.02, a, b)[::-1]
    plate = MassProperties.from_polygon(points, c, STEEL, z_mid=0.001)
    mass = STEEL * a * b * c
    _close(plate.mass, mass)
    _close(plate.centre_of_mass, [0.05 + a / 2, -0.02 + b / 2, 0.001])
    _close(plate.inertia, _box_tensor(mass, a, b, c))
    _close(MassProperties.box((a, b, c), STEEL).inertia, plate.inertia)


def test_triangle_centroid_and_polar_moment():
    # A triangle's centroid is the mean of its vertices; its polar moment about the
    # centroid is m (a^2 + b^2 + c^2) / 36 with a, b, c the side lengths (any statics text).
    vertices = np.array([(0.0, 0.0), (0.04, 0.005), (0.013, 0.027)])
    tri = MassProperties.from_polygon(vertices, 0.004, STEEL)
    _close(tri.centre_of_mass, [*vertices.mean(axis=0), 0.0])
    sides = np.linalg.norm(vertices - np.roll(vertices, 1, axis=0), axis=1)
    _close(tri.inertia[2, 2], tri.mass * float(np.sum(sides**2)) / 36.0)
    area = 0.5 * abs(0.04 * 0.027 - 0.005 * 0.013)
    _close(tri.mass, STEEL * 0.004 * area)


def test_l_shape_is_the_sum_of_two_rectangles():
    # Independent calculation in the test: two blocks by the closed form, summed with the
    # parallel-axis theorem written out here (not through MassProperties.__add__).
    t = 0.005
    outline = [(0, 0), (0.04, 0), (0.04, 0.01), (0.01, 0.01), (0.01, 0.03), (0, 0.03)]
    shape = MassProperties.from_polygon(outline, t, STEEL)
    blocks = [((0.02, 0.005), (0.04, 0.01)), ((0.005, 0.02), (0.01, 0.02))]
    masses = [STEEL * w * h * t for _, (w, h) in blocks]
    centres = [np.array([x, y, 0.0]) for (x, y), _ in blocks]
    total = sum(masses)
    centre = sum(m * c for m, c in zip(masses, centres, strict=True)) / total
    tensor = np.zeros((3, 3))
    for m, c, (_, (w, h)) in zip(masses, centres, blocks, strict=True):
        d = c - centre
        tensor += _box_tensor(m, w, h, t) + m * (d @ d * np.eye(3) - np.outer(d, d))
    _close(shape.mass, total)
    _close(shape.centre_of_mass, centre)
    _close(shape.inertia, tensor)
    assert shape.inertia[0, 1] != 0.0  # an L has a product of inertia in its plane


def test_polygon_hole_and_bad_profiles():
    # A through hole is the same as removing the hole's prism (exact, 1e-12).
    outer, hole = _rectangle(0, 0, 0.03, 0.02), _rectangle(0.005, 0.005, 0.004, 0.004)
    with_hole = MassProperties.from_polygon(outer, 0.005, STEEL, holes=[hole])
    by_hand = MassProperties.from_polygon(outer, 0.005, STEEL).ground(
        MassProperties.from_polygon(hole, 0.005, STEEL))
    _close(with_hole.inertia, by_hand.inertia)
    with pytest.raises(SetupError, match="crosses itself"):
        MassProperties.from_polygon([(0, 0), (1, 1), (1, 0), (0, 1)], 0.01, STEEL)
    with pytest.raises(SetupError, match="no area"):
        MassProperties.from_polygon([(0, 0), (1, 0), (2, 0)], 0.01, STEEL)


def test_grind_removes_exactly_the_removed_mass_and_moves_the_cg_away():
    # "0.025 in off the cam" (thesis section 2.2.3): a slab 0.025 in deep off one face.
    # Consistency to 1e-12: properties(original) = properties(ground) + properties(removed).
    a, b, c = 1.2 * INCH, 0.4 * INCH, 0.25 * INCH
    part = MassProperties.from_polygon(_rectangle(0, 0, a, b), c, STEEL)
    depth = 0.025 * INCH
    region = _rectangle(0.1 * INCH, 0.05 * INCH, 0.5 * INCH, 0.3 * INCH)
    removed = MassProperties.from_polygon(region, depth, STEEL, z_mid=c / 2 - depth / 2)
    ground = part.ground(removed)
    _close(part.mass - ground.mass, STEEL * 0.5 * 0.3 * 0.025 * INCH**3)
    moved = ground.centre_of_mass - part.centre_of_mass
    assert moved @ (removed.centre_of_mass - part.centre_of_mass) < 0.0  # away from the cut
    back = ground + removed
    _close(back.mass, part.mass)
    _close(back.centre_of_mass, part.centre_of_mass)
    _close(back.inertia, part.inertia)


def test_edge_grind_equals_the_shorter_profile():
    # Grinding 0.025 in off a whole edge across the thickness leaves the same block minus
    # that strip; the remaining profile computed directly must agree to 1e-12.
    a, b, t, depth = 0.03, 0.01, 0.006, 0.025 * INCH
    profile = _rectangle(0, 0, a, b)  # counter-clockwise: the strip lies inside
    part = MassProperties.from_polygon(profile, t, STEEL)
    strip = MassProperties.from_polygon(edge_strip((a, b), (0, b), depth), t, STEEL)
    shorter = MassProperties.from_polygon(_rectangle(0, 0, a, b - depth), t, STEEL)
    ground = part.ground(strip)
    _close(ground.mass, shorter.mass)
    _close(ground.centre_of_mass, shorter.centre_of_mass)
    _close(ground.inertia, shorter.inertia)


def test_removing_too_much_is_refused():
    part = MassProperties.box((0.01, 0.01, 0.01), STEEL)
    with pytest.raises(SetupError, match="weigh at least as much"):
        part.ground(MassProperties.box((0.01, 0.01, 0.02), STEEL))
    with pytest.raises(SetupError, match="not a physical inertia"):
        # lighter than the part, but far outside it: the remaining tensor is impossible
        part.ground(MassProperties.point_mass(0.5 * part.mass, (1.0, 0.0, 0.0)))


def test_rivet_shifts_the_cg_by_m_r_over_m():
    # Adding a point mass m at r (from the old c.g.) moves the c.g. by m r / (M + m).
    part = MassProperties.from_polygon(_rectangle(0, 0, 0.03, 0.012), 0.006, STEEL)
    r = np.array([0.02, -0.004, 0.003])
    rivet = 0.0025
    heavier = part.with_rivet(rivet, part.centre_of_mass + r)
    _close(heavier.centre_of_mass - part.centre_of_mass, rivet * r / (part.mass + rivet))
    _close(heavier.mass, part.mass + rivet)
    # the tensor about the new c.g., by hand: both bodies transferred (parallel axis)
    d_part = part.centre_of_mass - heavier.centre_of_mass
    d_rivet = part.centre_of_mass + r - heavier.centre_of_mass
    by_hand = (part.inertia + part.mass * (d_part @ d_part * np.eye(3) - np.outer(d_part, d_part))
               + rivet * (d_rivet @ d_rivet * np.eye(3) - np.outer(d_rivet, d_rivet)))
    _close(heavier.inertia, by_hand)


def test_cylindrical_set_screw():
    # A solid cylinder: m r^2 / 2 about its axis, m (3 r^2 + L^2) / 12 across it (1e-12).
    part = MassProperties.point_mass(0.05, (0, 0, 0))
    screw = part.with_set_screw("2 g", (0.0, 0.0, 0.0), diameter="4 mm", length="6 mm",
                                axis=(1.0, 0.0, 0.0))
    m, r, length = 0.002, 0.002, 0.006
    _close(np.diag(screw.inertia), [m * r * r / 2, m * (3 * r * r + length**2) / 12,
                                    m * (3 * r * r + length**2) / 12])
    with pytest.raises(SetupError, match="both diameter and length"):
        part.with_set_screw(0.002, (0, 0, 0), diameter=0.004)


def test_combine_is_order_free_and_rotation_keeps_principal_moments():
    plates = [MassProperties.box((0.01, 0.02, 0.003), STEEL, centre=(0.01 * i, 0.002 * i, 0))
              for i in range(3)]
    _close(combine(plates).inertia, combine(plates[::-1]).inertia)
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    turned = plates[1].rotated(turn, about=(0.0, 0.0, 0.0))
    _close(turned.principal_moments()[0], plates[1].principal_moments()[0])
    _close(turned.centre_of_mass, [-0.002, 0.01, 0.0])


def test_pivot_arm_moments_give_the_inertia_about_the_shaft():
    # cvtlab.parts.flyweights: r = r_p + u sin(theta) + v cos(theta), so
    # J = m r_p^2 + 2 r_p (S_u s + S_v c) + I_uu s^2 + 2 I_uv s c + I_vv c^2 + out-of-plane.
    # Check it against the tensor route: turn the arm by theta about its pivot and take its
    # moment about the shaft axis directly (x = shaft axis, y = radial, z = pivot axis).
    r_p, theta = 0.042, math.radians(35.0)
    outline = [(0.0, -0.004), (0.033, -0.006), (0.036, 0.004), (0.01, 0.009)]
    arm = MassProperties.from_polygon(outline, 0.008, STEEL, z_mid=0.001).translated(
        (0.0, r_p, 0.0))
    pivot, axis = (0.0, r_p, 0.0), (0.0, 0.0, 1.0)
    moments = arm.pivot_arm_moments(pivot, axis, arm_direction=(1.0, 0.0, 0.0))
    su, sv = moments.first_moment
    iuu, ivv, iuv = moments.second_moment
    s, c = math.sin(theta), math.cos(theta)
    formula = (arm.mass * r_p**2 + 2 * r_p * (su * s + sv * c) + iuu * s * s
               + 2 * iuv * s * c + ivv * c * c + moments.out_of_plane)
    turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    direct = arm.rotated(turn, about=pivot).moment_about_axis((0, 0, 0), (1, 0, 0))
    _close(formula, direct)
    _close(moments.about_pivot_axis, arm.moment_about_axis(pivot, axis))
    _close(moments.cg_distance * arm.mass, arm.first_moment_about_axis(pivot, axis))


def test_setup_values_are_quantity_strings_the_loader_reads():
    # Rounded to 6 significant digits by format_quantity: 1e-5 relative.
    arm = MassProperties.box((0.03, 0.01, 0.005), STEEL, centre=(0.015, 0.004, 0.0))
    values = arm.setup_values((0, 0, 0), (0, 0, 1))
    assert values["primary.flyweight_mass"].endswith(" g")
    assert to_si(values["primary.flyweight_mass"], "mass") == pytest.approx(arm.mass, rel=1e-5)
    assert to_si(values["primary.flyweight_first_moment"], "first_moment") == pytest.approx(
        arm.mass * math.hypot(0.015, 0.004), rel=1e-5)
    assert to_si(values["primary.flyweight_second_moment"], "inertia") == pytest.approx(
        arm.moment_about_axis((0, 0, 0), (0, 0, 1)), rel=1e-5)


def test_units_and_errors():
    with pytest.raises(UnitError, match="no unit"):
        MassProperties.from_volume("0.43", "0.28 lb/in^3")
    with pytest.raises(UnitError, match="cannot read"):
        MassProperties.from_volume("0.43 lb", "0.28 lb/in^3")
    with pytest.raises(SetupError) as info:
        MassProperties(-1.0, (0, 0, 0), np.zeros((3, 3)))
    assert isinstance(info.value, CvtError) and isinstance(info.value, ValueError)


# -- meshes (the optional 'mesh' extra) -----------------------------------------------------
def test_mesh_box_equals_the_closed_form(tmp_path):
    # trimesh.creation.box, moved and turned: mass rho V, c.g. at the translation, tensor
    # R I R^T of the block formulas. In memory (float64) to 1e-9; through an STL file to
    # 1e-6, because STL stores its coordinates as float32 (7 significant digits).
    trimesh = pytest.importorskip("trimesh")
    a, b, c = 30.0, 12.0, 6.0  # mm
    mesh = trimesh.creation.box(extents=(a, b, c))
    transform = trimesh.transformations.rotation_matrix(0.4, [0.2, 0.3, 1.0])
    transform[:3, 3] = (5.0, -3.0, 2.0)
    mesh.apply_transform(transform)
    mass = STEEL * a * b * c * 1e-9
    R = transform[:3, :3]
    tensor = R @ _box_tensor(mass, a * 1e-3, b * 1e-3, c * 1e-3) @ R.T
    path = tmp_path / "block.stl"
    mesh.export(path)
    for solid, rel in ((MassProperties.from_mesh(mesh, STEEL, length_unit="mm"), 1e-9),
                       (MassProperties.from_mesh(path, "7.85 g/cm^3", length_unit="mm"), 1e-6)):
        _close(solid.mass, mass, rel=rel)
        _close(solid.centre_of_mass, np.array([5.0, -3.0, 2.0]) * 1e-3, rel=rel)
        _close(solid.inertia, tensor, rel=rel)


def test_open_mesh_is_refused_or_warned():
    trimesh = pytest.importorskip("trimesh")
    mesh = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    mesh.update_faces(np.arange(len(mesh.faces) - 1))  # drop one triangle: a hole
    with pytest.raises(SetupError, match="not watertight"):
        MassProperties.from_mesh(mesh, STEEL, length_unit="m")
    with pytest.warns(UserWarning, match="not watertight"):
        MassProperties.from_mesh(mesh, STEEL, length_unit="m", require_watertight=False)


def test_mesh_without_trimesh_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "trimesh", None)  # import trimesh -> ImportError
    with pytest.raises(SetupError, match=r"cvtlab\[mesh\]"):
        MassProperties.from_mesh("part.stl", STEEL, length_unit="mm")
