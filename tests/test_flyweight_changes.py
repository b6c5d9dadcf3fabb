"""Flyweight what-ifs (cvtlab.parts.flyweight_changes through the [primary] fields): rivets
added, material removed, the cam face ground. Each test computes the expected mass, c.g. and
force by hand: mass = density x thickness x area, the c.g. by the lever rule, and the force
law of a point-mass arm, F / omega^2 = n m r_cg dr_cg/dtheta dtheta/ds, at the same arm angle
(the kinematics of the roller on the ramp do not depend on the mass)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

import cvtlab
from cvtlab.errors import SetupError
from cvtlab.io.overrides import override_setup
from cvtlab.io.toml_writer import setup_to_toml

MM, INCH = 1e-3, 0.0254
STEEL = 7850.0  # kg/m^3


@pytest.fixture(scope="module")
def baja():
    return cvtlab.example("baja-gx9-ch440")


@pytest.fixture(scope="module")
def thesis():
    return cvtlab.example("thesis-arctic-cat-2004")


def rectangle(u0, u1, v0, v1):
    return (f'{{u = ["{u0} mm", "{u1} mm", "{u1} mm", "{u0} mm"], '
            f'v = ["{v0} mm", "{v0} mm", "{v1} mm", "{v1} mm"], thickness = "6 mm"}}')


def point_arm_coefficient(count, mass, cg_distance, cg_angle, pivot_radius, theta, dtheta_ds):
    """n m r_cg dr_cg/dtheta dtheta/ds for a point mass at the c.g. (r = r_p + a sin(th+phi))."""
    r = pivot_radius + cg_distance * np.sin(theta + cg_angle)
    return count * mass * r * cg_distance * np.cos(theta + cg_angle) * dtheta_ds


def test_removing_a_rectangle_takes_its_mass_and_moves_the_cg_by_the_lever_rule(baja):
    cut = override_setup(baja, [f"primary.flyweight_removed=[{rectangle(20, 30, -2, 2)}]",
                                "primary.flyweight_density=7850 kg/m^3"])
    removed = STEEL * 6 * MM * (10 * MM * 4 * MM)  # rho t A = 1.884 g
    stock, arm = baja.primary.flyweight_arm(), cut.primary.flyweight_arm()
    assert stock.mass - arm.mass == pytest.approx(removed, rel=1e-12)
    # lever rule: the c.g. moves away from the removed c.g. (25 mm, 0) by dm (a - 25 mm) / m'
    a = baja.primary.arm_length  # the GX9 arm's c.g. is at the roller (the default)
    expected_cg = a + removed * (a - 25 * MM) / arm.mass
    assert arm.cg_distance == pytest.approx(expected_cg, rel=1e-12)
    assert arm.cg_angle == pytest.approx(0.0, abs=1e-15)


def test_the_force_follows_the_new_mass_and_cg_at_the_same_arm_angle(baja):
    cut = override_setup(baja, [f"primary.flyweight_removed=[{rectangle(20, 30, -2, 2)}]",
                                "primary.flyweight_density=7850 kg/m^3"])
    before, after = baja.primary.flyweights(), cut.primary.flyweights()
    np.testing.assert_allclose(after.arm_angle, before.arm_angle, rtol=0, atol=1e-12)
    p, n = baja.primary, baja.primary.flyweight_count
    theta = before.arm_angle
    # dtheta/ds of the linkage, from the stock table and the stock arm (134 g at 33.02 mm)
    dtheta_ds = before.force_coefficient / point_arm_coefficient(
        n, p.flyweight_mass, p.arm_length, 0.0, p.arm_pivot_radius, theta, 1.0)
    removed = STEEL * 6 * MM * 40 * MM**2
    mass = p.flyweight_mass - removed
    cg = (p.flyweight_mass * p.arm_length - removed * 25 * MM) / mass
    expected = point_arm_coefficient(n, mass, cg, 0.0, p.arm_pivot_radius, theta, dtheta_ds)
    np.testing.assert_allclose(after.force_coefficient, expected, rtol=1e-9)
    # first order: the force scales with m r_cg (the first moment) at the same point
    ratio = after.force_coefficient / before.force_coefficient
    assert ratio[0] == pytest.approx(mass * cg / (p.flyweight_mass * p.arm_length), rel=0.02)


def test_a_rivet_adds_mass_at_its_place(baja):
    rivet = override_setup(baja, [
        'primary.flyweight_added=[{mass = "2 g", distance = "38 mm", angle = "10 deg", '
        'note = "rivet"}]'])
    arm, stock = rivet.primary.flyweight_arm(), baja.primary.flyweight_arm()
    assert arm.mass == pytest.approx(stock.mass + 2e-3, rel=1e-12)
    su = stock.first_moment[0] + 2e-3 * 38 * MM * math.cos(math.radians(10))
    sv = 2e-3 * 38 * MM * math.sin(math.radians(10))
    assert arm.first_moment == pytest.approx((su, sv), rel=1e-12)
    assert arm.second_moment is None  # the stock arm is a point mass: so is the result
    # engagement needs less speed with more flyweight (F = C omega^2 against the same spring)
    assert cvtlab.shift_curve(rivet).summary["engagement_speed_rpm"] < \
        cvtlab.shift_curve(baja).summary["engagement_speed_rpm"]


def test_second_moments_update_exactly_on_a_rigid_arm(baja):
    rigid = override_setup(baja, ["primary.flyweight_second_moment=1.6e-4 kg*m^2"])
    cut = override_setup(rigid, [f"primary.flyweight_removed=[{rectangle(20, 30, 1, 3)}]",
                                 "primary.flyweight_density=7850 kg/m^3"])
    stock, arm = rigid.primary.flyweight_arm(), cut.primary.flyweight_arm()
    m = STEEL * 6 * MM * 10 * MM * 2 * MM
    uc, vc, lu, lv = 25 * MM, 2 * MM, 10 * MM, 2 * MM  # the rectangle's centre and sides
    iuu, ivv, iuv = stock.second_moment
    expected = (iuu - m * (uc**2 + lu**2 / 12), ivv - m * (vc**2 + lv**2 / 12),
                iuv - m * uc * vc)
    assert arm.second_moment == pytest.approx(expected, rel=1e-10)
    assert arm.about_pivot_axis == pytest.approx(expected[0] + expected[1], rel=1e-10)


GRIND = ['primary.ramp_grind=[{start = "12 mm", end = "16 mm", depth = "0.025 in", '
         'blend = "2 mm"}]', "primary.flyweight_thickness=0.25 in",
         "primary.flyweight_density=0.28 lb/in^3"]


def test_a_cam_face_grind_takes_the_strip_off_the_weight(thesis):
    ground = override_setup(thesis, GRIND)
    rho = 0.28 * 0.45359237 / INCH**3
    t, depth = 0.25 * INCH, 0.025 * INCH
    # the smootherstep blend averages half the depth: area = depth (L + blend)
    area = depth * (4 * MM + 2 * MM)
    stock, arm = thesis.primary.flyweight_arm(), ground.primary.flyweight_arm()
    assert stock.mass - arm.mass == pytest.approx(rho * t * area, rel=1e-6)
    # the strip's own first moment by quadrature of the height removed, d(u) = f - f_ground
    face = thesis.primary.ramp_profile()
    cut = ground.primary.ramp_profile()

    def removed(u):
        return float(face.height(u) - cut.height(u))

    lo, hi = 10 * MM, 18 * MM
    m_u = quad(lambda u: u * removed(u), lo, hi, points=[12 * MM, 16 * MM], epsabs=0)[0]
    m_v = quad(lambda u: (float(face.height(u)) - removed(u) / 2) * removed(u), lo, hi,
               points=[12 * MM, 16 * MM], epsabs=0)[0]
    su, sv = stock.first_moment
    assert arm.first_moment[0] == pytest.approx(su - rho * t * m_u, rel=1e-7)
    assert arm.first_moment[1] == pytest.approx(sv - rho * t * m_v, rel=1e-7)


def test_the_ground_weight_pushes_with_its_new_mass_where_the_roller_misses_the_grind(thesis):
    ground = override_setup(thesis, GRIND)
    before, after = thesis.primary.flyweights(), ground.primary.flyweights()
    beyond = before.contact_position > 18 * MM + 1e-4  # past the grind and its blend
    assert beyond.sum() > 100
    np.testing.assert_allclose(after.arm_angle[beyond], before.arm_angle[beyond], atol=1e-9)
    p, n = thesis.primary, thesis.primary.flyweight_count
    theta = before.arm_angle[beyond]
    dtheta_ds = before.force_coefficient[beyond] / point_arm_coefficient(
        n, p.flyweight_mass, p.flyweight_cg_distance, p.flyweight_cg_angle, p.arm_pivot_radius,
        theta, 1.0)
    arm = ground.primary.flyweight_arm()
    expected = point_arm_coefficient(n, arm.mass, arm.cg_distance, arm.cg_angle,
                                     p.arm_pivot_radius, theta, dtheta_ds)
    np.testing.assert_allclose(after.force_coefficient[beyond], expected, rtol=1e-6)


def test_changes_round_trip_through_the_writer(baja, tmp_path):
    changed = override_setup(baja, [
        f"primary.flyweight_removed=[{rectangle(20, 30, -2, 2)}]",
        "primary.flyweight_density=7850 kg/m^3",
        'primary.flyweight_added=[{mass = "2 g", distance = "38 mm"}]'])
    path = tmp_path / "car.toml"
    path.write_text(setup_to_toml(changed), encoding="utf-8")
    (tmp_path / "kohler-ch440-baja.csv").write_bytes(
        (baja.path.parent / "kohler-ch440-baja.csv").read_bytes())
    again = cvtlab.load_setup(path).primary.flyweight_arm()
    arm = changed.primary.flyweight_arm()
    assert again.mass == pytest.approx(arm.mass, rel=1e-12)
    assert again.first_moment == pytest.approx(arm.first_moment, rel=1e-12)


@pytest.mark.parametrize("overrides, words", [
    ([GRIND[0]], "flyweight_thickness"),
    ([GRIND[0], GRIND[1]], "flyweight_density"),
    (['primary.flyweight_added=[{mass = "2 g", angle = "5 deg"}]'], "needs its distance"),
    (['primary.flyweight_added=[{mass = "2"}]'], "no unit"),
    (['primary.flyweight_added=[{distance = "38 mm"}]'], "missing 'mass'"),
    ([f"primary.flyweight_removed=[{rectangle(0, 300, -50, 50)}]",
      "primary.flyweight_density=7850 kg/m^3"], "weighs as much as the flyweight"),
])
def test_flyweight_change_mistakes(thesis, overrides, words):
    with pytest.raises(SetupError, match=words):
        override_setup(thesis, overrides)


def test_a_point_mass_flyweight_takes_mass_but_no_place(baja):
    setup = override_setup(baja, ["primary.flyweight_model=point_mass",
                                  "primary.flyweight_radius_start=50 mm",
                                  "primary.flyweight_radius_end=70 mm"])
    heavier = override_setup(setup, ['primary.flyweight_added=[{mass = "5 g"}]'])
    assert heavier.primary.flyweight_arm().mass == \
        pytest.approx(setup.primary.flyweight_mass + 5e-3, rel=1e-12)
    # F / omega^2 = n m r dr/ds: in proportion to the mass
    np.testing.assert_allclose(
        heavier.primary.flyweights().force_coefficient / setup.primary.flyweights().
        force_coefficient, (setup.primary.flyweight_mass + 5e-3) / setup.primary.flyweight_mass,
        rtol=1e-12)
    with pytest.raises(SetupError, match="no arm"):
        override_setup(setup, ['primary.flyweight_added=[{mass = "5 g", distance = "1 in"}]'])


def test_parts_flyweight_command(capsys):
    from cvtlab.cli.main import main

    assert main(["parts", "flyweight", "baja-gx9-ch440", "--add", "2 g at 38 mm",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    base, what_if = data["setup"], data["what_if"]
    assert what_if["mass_g"] == pytest.approx(base["mass_g"] + 2.0, rel=1e-12)
    # first moment: + 2 g x 38 mm on the arm line
    assert what_if["first_moment_g_mm"] == pytest.approx(base["first_moment_g_mm"] + 76.0,
                                                         rel=1e-12)
    assert what_if["engagement_speed_rpm"] < base["engagement_speed_rpm"]
    assert main(["parts", "flyweight", "baja-gx9-ch440", "--add", "2 at 38 mm"]) == 2
    assert "has no unit" in capsys.readouterr().err
    assert main(["parts", "flyweight", "thesis-arctic-cat-2004", *[
        a for item in GRIND for a in ("--set", item)]]) == 0
    assert "what-if" in capsys.readouterr().out
