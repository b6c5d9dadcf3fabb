"""Tests of cvtlab.parts.ramp and cvtlab.parts.flyweights (primary flyweight force models).

Sources (cited per test):
- DESIGN = <repo>/../shared/DESIGN.md, "Physics" -> Primary: F_fw = (1/2) w^2 dJ/ds.
- TERPS = <repo>/../shared/validation/terps-2024/README.md: Gaged GX9 primary (4 arms, arm
  33.02 mm, pivot radius 41.877 mm, roller 6.35 mm, cage 65.231 mm, ramp offset 37.878 mm,
  ramp h(x) = 17.5 -> 16.475 mm linear over 0..5 mm then 0.01 x^2 - 0.805 x + 20.25 mm),
  the team's linkage convention, tunes.csv (m_fly = 536 g for all arms), 60 lbf/in
  spring, free 3 in, installed 1.875 in.
- CINDER = <repo>/../shared/peers/cinder-cvt/reference_b.json ("fixed_pivot_roller_flyweight",
  numbers only) and reference_b_summary.csv (primary clamp at given rpm and shift).
- THESIS = <repo>/../shared/seed/000_70f30f007db9a2c1.txt, section 2.2.3 (contact angle,
  engagement/transition/shift-curve phases, "twenty-five thousandths of an inch off the cam
  can change engine speeds by as much as 500 RPMs"), flyweight mass 0.12 lb.

Every tolerance is explicit. Values printed with ``-s`` are the numbers of the report.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from cvtlab.errors import SetupError
from cvtlab.parts.flyweights import (
    FlyweightTable,
    cam_face_table,
    pivot_arm_force_lever,
    pivot_arm_table,
    point_mass_table,
    thesis_flyweight_profile,
)
from cvtlab.parts.ramp import (
    RampProfile,
    circular_segment,
    gx9_ramp_profile,
    linear_segment,
    polynomial_segment,
    quadratic_segment,
    table_segment,
)

MM, INCH, LBF, RPM = 1e-3, 0.0254, 4.4482216152605, math.pi / 30.0

# --- TERPS: Gaged GX9 primary ---------------------------------------------------------
GX9 = dict(count=4, mass=0.536 / 4, arm_length=33.02 * MM, pivot_radius=41.877 * MM,
           roller_radius=6.35 * MM, ramp_offset=37.878 * MM, cage_radius=65.231 * MM)
GX9_TRAVEL = 0.8 * INCH  # TERPS: "Sheave gap travel about 0.8 in"
GX9_PRELOAD = 60 * LBF / INCH * (3.0 - 1.875) * INCH  # TERPS orange spring, thesis eq 15

# --- CINDER: reference_b.json, primary component 0 ------------------------------------
CINDER_A0, CINDER_A1 = 0.6108652381980153, 0.3490658503988659  # rad (35 deg, 20 deg)
CINDER_C3 = dict(length=0.003, slope=0.7002075382097097, curvature_end=-14.042414082433282,
                 third_end=277.9461266190616)
CINDER = dict(count=3, mass=0.263646, arm_length=0.0315214, pivot_radius=0.042545,
              roller_radius=0.0065, ramp_offset=0.0381, cage_radius=0.04959604,
              first_moment=0.0080954205122, second_moment=(0.00025291921358550735, 0.0, 0.0))
CINDER_TRAVEL = 0.01905
CINDER_SPRING = (12784.0, 0.09409049026972177)  # N/m, preload compression at shift 0
# reference_b_summary.csv rows: t_s, engine_rpm, shift_mm, primary_clamp_N
CINDER_ROWS = [(0.00, 1800.0, 0.000, -228.5), (0.25, 2344.2, 2.489, 583.5),
               (0.75, 2591.4, 2.489, 987.1), (1.00, 3091.9, 2.559, 1938.5),
               (1.25, 3184.0, 4.786, 2344.8), (1.75, 3128.7, 8.893, 2269.6),
               (2.50, 3139.0, 12.296, 2264.2), (4.00, 3208.8, 15.884, 2315.4),
               (6.00, 3295.1, 18.388, 2382.2), (7.00, 3368.4, 19.050, 2508.6)]


def cinder_ramp() -> RampProfile:
    """CINDER ramp in the Terps sense: h is measured inward, so h = -(cinder's rise).

    linear 5 mm at 35 deg; the 3 mm C3 transition rebuilt as the unique degree-6
    polynomial meeting its 7 end conditions (slope, curvature and third derivative at
    both ends; its polynomial form is not in the file - an assumption); circular 30 mm of
    x from 35 to 20 deg.
    """
    T, k1 = CINDER_C3["length"], -CINDER_C3["slope"]
    A = np.array([[4 * T**3, 5 * T**4, 6 * T**5], [12 * T**2, 20 * T**3, 30 * T**4],
                  [24 * T, 60 * T**2, 120 * T**3]])
    c4, c5, c6 = np.linalg.solve(A, [0.0, -CINDER_C3["curvature_end"], -CINDER_C3["third_end"]])
    return RampProfile([linear_segment(0.005, 0.0, angle=-CINDER_A0),
                        polynomial_segment(T, (0.0, k1, 0.0, 0.0, c4, c5, c6), relative=True),
                        circular_segment(0.030, -CINDER_A0, -CINDER_A1)], name="cinder ref b")


@pytest.fixture(scope="module")
def gx9():
    return pivot_arm_table(**GX9, ramp=gx9_ramp_profile(), max_travel=GX9_TRAVEL)


@pytest.fixture(scope="module")
def cinder():
    return pivot_arm_table(**CINDER, ramp=cinder_ramp(), max_travel=CINDER_TRAVEL)


@pytest.fixture(scope="module")
def thesis():
    t = thesis_flyweight_profile()
    return t, cam_face_table(cam_profile=t["profile"], **t["arguments"])


# ===================================== ramp ============================================
def test_baja_profile_values_and_slope():
    """TERPS profile: h(0) = 17.5, h(5) = 16.475, h(20) = 0.01*400 - 16.1 + 20.25 = 8.15 mm."""
    p = gx9_ramp_profile()
    np.testing.assert_allclose(p.height(np.array([0.0, 5.0, 20.0]) * MM) / MM,
                               [17.5, 16.475, 8.15], rtol=0, atol=1e-9)
    # slopes: (16.475 - 17.5) / 5 = -0.205 on the line; 0.02 x - 0.805 on the parabola
    np.testing.assert_allclose(p.slope(np.array([1.0, 4.9, 5.1, 20.0]) * MM),
                               [-0.205, -0.205, 0.02 * 5.1 - 0.805, -0.405], rtol=0, atol=1e-12)
    np.testing.assert_allclose(p.second_derivative(0.02), 0.02 / MM, rtol=1e-12)
    x = np.linspace(0, 40, 12).reshape(3, 4) * MM  # vectorised, shape kept
    assert p.height(x).shape == (3, 4)
    assert isinstance(float(p.height(0.01)), float)


def test_segments_join_and_steps_are_refused():
    RampProfile([linear_segment(0.005, 0.010, 0.008), linear_segment(0.005, 0.008, 0.004)])
    with pytest.raises(SetupError) as e:
        RampProfile([linear_segment(0.005, 0.010, 0.008), linear_segment(0.005, 0.0079, 0.004)])
    assert e.value.key == "ramp.segments[1]" and e.value.value == pytest.approx(0.0079)
    # a gap below 1e-9 m joins; allow_steps accepts a real step
    RampProfile([linear_segment(0.005, 0.010, 0.008), linear_segment(0.005, 0.008 + 5e-10, 0.0)])
    p = RampProfile([linear_segment(0.005, 0.010, 0.008), linear_segment(0.005, 0.007, 0.004)],
                    allow_steps=True)
    assert p.height(0.0075) == pytest.approx(0.0055, abs=1e-15)
    with pytest.raises(SetupError):
        linear_segment(0.005, 0.0, 0.001, angle=0.1)  # both end height and angle
    with pytest.raises(SetupError):
        linear_segment(-0.001, 0.0, 0.001)


def test_quadratic_origins_and_table_segment():
    # the same parabola written in the ramp's and in the segment's coordinate
    a, b, c = 10.0, -0.805, 0.02025
    ramp_form = RampProfile([linear_segment(0.005, 0.0175, 0.016475),
                             quadratic_segment(0.02, a, b, c, origin="ramp")])
    x0 = 0.005  # a (x0 + t)^2 + b (x0 + t) + c = a t^2 + (2 a x0 + b) t + (a x0^2 + b x0 + c)
    seg_form = RampProfile([linear_segment(0.005, 0.0175, 0.016475),
                            quadratic_segment(0.02, a, 2 * a * x0 + b, origin="segment")])
    x = np.linspace(0, 0.025, 101)
    np.testing.assert_allclose(seg_form.height(x), ramp_form.height(x), rtol=0, atol=1e-15)
    xs, hs = [0.0, 0.002, 0.004, 0.007], [0.003, 0.0028, 0.0024, 0.0020]
    t = RampProfile([table_segment(xs, hs)])
    np.testing.assert_allclose(t.height(xs), hs, rtol=0, atol=1e-15)  # PCHIP hits the data
    assert np.all(np.diff(t.height(np.linspace(0, 0.007, 200))) <= 0)  # and stays monotone


def test_circular_segment_turns_uniformly_with_arc_length_cinder_convention():
    """CINDER: circular 30 mm, 35 -> 20 deg. Its C3 transition ends with curvature
    -14.0424 1/m and third derivative 277.946 1/m^2, which are y'' and y''' of an arc whose
    ``length`` is its x extent (R = 30 mm / (sin 20 - sin 35)): checks that reading."""
    p = RampProfile([circular_segment(0.030, CINDER_A0, CINDER_A1)])
    assert p.second_derivative(0.0) == pytest.approx(CINDER_C3["curvature_end"], rel=1e-9)
    h = 1e-7
    third = (p.second_derivative(2 * h) - p.second_derivative(0.0)) / (2 * h)
    assert third == pytest.approx(CINDER_C3["third_end"], rel=1e-4)  # forward FD, step 0.2 um
    x = np.linspace(0, 0.03, 20001)
    phi = np.arctan(p.slope(x))
    arc = np.concatenate([[0], np.cumsum(np.hypot(np.diff(x), np.diff(p.height(x))))])
    assert phi[0] == pytest.approx(CINDER_A0, abs=1e-14)
    assert phi[-1] == pytest.approx(CINDER_A1, abs=1e-12)
    line = phi[0] + (phi[-1] - phi[0]) * arc / arc[-1]  # uniform turning with arc length
    np.testing.assert_allclose(phi, line, rtol=0, atol=1e-9)


def test_grind_removes_depth_inside_and_nothing_outside_the_blend():
    """THESIS 2.2.3: 0.025 in ground off an area of the cam."""
    p = gx9_ramp_profile()
    depth, blend = 0.025 * INCH, 2.0 * MM
    g = p.ground(0.010, 0.015, depth, blend=blend)
    inside = np.linspace(0.010, 0.015, 51)
    np.testing.assert_allclose(p.height(inside) - g.height(inside), depth, rtol=0, atol=1e-15)
    np.testing.assert_allclose(p.slope(inside), g.slope(inside), rtol=0, atol=1e-15)
    outside = np.concatenate([np.linspace(0, 0.008, 40), np.linspace(0.017, 0.04, 40)])
    np.testing.assert_allclose(g.height(outside), p.height(outside), rtol=0, atol=0)
    blend_zone = np.linspace(0.008, 0.010, 200)
    removed = p.height(blend_zone) - g.height(blend_zone)
    assert np.all(np.diff(removed) >= 0)
    assert removed[0] == pytest.approx(0.0, abs=1e-18)
    assert removed[-1] == pytest.approx(depth, rel=1e-12)
    # C1 at the blend edges: the removed depth's slope is 0 at both ends (smootherstep)
    e = 1e-9
    for edge in (0.008, 0.010, 0.015, 0.017):
        assert abs(g.slope(edge + e) - g.slope(edge - e)) < 1e-6
    with pytest.raises(SetupError):
        p.ground(0.02, 0.01, depth)
    with pytest.raises(SetupError):
        p.ground(0.01, 0.02, 0.0)


def test_closest_point_matches_brute_force():
    p = gx9_ramp_profile()
    rng = np.random.default_rng(0)
    X = rng.uniform(0.0, 0.04, 200)
    Y = p.height(X) + rng.uniform(0.003, 0.02, 200)  # 3..20 mm inside, like a roller centre
    _, _, d = p.closest_point(X, Y)
    xs = np.linspace(0, 0.04, 80001)  # 0.5 um polyline: error < (0.25 um)^2 / (2 * 3 mm)
    hs = p.height(xs)
    brute = np.min(np.hypot(X[:, None] - xs[None, :], Y[:, None] - hs[None, :]), axis=1)
    assert np.all(d <= brute + 1e-15)
    np.testing.assert_allclose(d, brute, rtol=0, atol=1e-10)


# ===================================== point mass ======================================
def test_point_mass_hand_calculation_and_engagement():
    """DESIGN: F = n m w^2 r dr/ds. r(s) = r0 + k s:  F = n m w^2 (r0 + k s) k exactly.

    Hand calculation: 3 arms, 50 g, r0 = 40 mm, k = 0.8, preload F0 = 400 N at s = 0:
    coefficient = 3 * 0.050 * 0.040 * 0.8 = 4.8e-3 kg m,
    omega = sqrt(400 / 4.8e-3) = 288.675 rad/s = 2756.6 rpm.
    """
    n, m, r0, k, F0 = 3, 0.050, 0.040, 0.8, 400.0
    by_callable = point_mass_table(n, m, 0.02, lambda s: r0 + k * s)
    by_table = point_mass_table(n, m, [0.0, 0.01, 0.02], [r0, r0 + 0.01 * k, r0 + 0.02 * k])
    s = np.array([0.0, 0.0031, 0.01, 0.0177, 0.02])
    w = 300.0
    exact = n * m * w**2 * (r0 + k * s) * k
    np.testing.assert_allclose(by_table.force(w, s), exact, rtol=1e-12)
    np.testing.assert_allclose(by_callable.force(w, s), exact, rtol=1e-8)  # central diff.
    np.testing.assert_allclose(by_table.total_inertia(s), n * m * (r0 + k * s) ** 2, rtol=1e-12)
    hand = math.sqrt(F0 / (3 * 0.050 * 0.040 * 0.8))
    assert hand == pytest.approx(288.675, abs=5e-4)
    solved = brentq(lambda om: float(by_callable.force(om, 0.0)) - F0, 10.0, 2000.0, xtol=1e-12)
    assert solved == pytest.approx(hand, rel=1e-6)
    assert float(by_table.speed_for_force(F0)) == pytest.approx(hand, rel=1e-6)
    print(f"\npoint mass: engagement {hand:.4f} rad/s = {hand / RPM:.2f} rpm")


def test_table_vectorises_and_validates():
    t = point_mass_table(3, 0.05, 0.02, lambda s: 0.04 + 0.8 * s, points=11)
    w = np.array([100.0, 200.0])[:, None]
    s = np.array([0.0, 0.005, 0.02])
    assert t.force(w, s).shape == (2, 3)
    assert t.force(100.0, -0.01) == t.force(100.0, 0.0)  # clipped at the stop
    assert t.coefficient_slope(0.01) == pytest.approx(3 * 0.05 * 0.8 * 0.8, rel=1e-7)
    assert t.coefficient_slope(0.03) == 0.0
    with pytest.raises(SetupError) as e:
        point_mass_table(0, 0.05, 0.02, lambda s: 0.04 + s)
    assert e.value.key == "count"
    with pytest.raises(SetupError):
        FlyweightTable(np.array([0.0, 0.1, 0.3]), np.ones(3), np.ones(3), np.ones(3), "x")


# ===================================== energy method ===================================
@pytest.mark.parametrize("case", ["gx9", "cinder", "thesis"])
def test_energy_form_equals_half_dj_ds_by_finite_difference(case, gx9, cinder, thesis):
    """DESIGN: F/w^2 = (1/2) dJ/ds. The table's coefficient uses dtheta/ds from the
    implicit function theorem; the check differentiates J from an independent 40001-point
    solve (step 0.5 um, central). rel 1e-4."""
    if case == "gx9":
        table = gx9
        fine = pivot_arm_table(**GX9, ramp=gx9_ramp_profile(), max_travel=GX9_TRAVEL,
                               points=40001)
    elif case == "cinder":
        table = cinder
        fine = pivot_arm_table(**CINDER, ramp=cinder_ramp(), max_travel=CINDER_TRAVEL,
                               points=40001)
    else:
        t, table = thesis
        fine = cam_face_table(cam_profile=t["profile"], **t["arguments"], points=40001)
    h = fine.travel[1]
    half_dJ = 0.5 * (fine.inertia[2:] - fine.inertia[:-2]) / (2 * h)
    coarse = half_dJ[99::100]  # fine nodes 100, 200, ... = coarse nodes 1..399
    np.testing.assert_allclose(coarse, table.force_coefficient[1:-1], rtol=1e-4)


# ===================================== GX9 pivot arm ===================================
def test_gx9_pivot_arm_table(gx9):
    """TERPS geometry: theta1 small at d = 0, r_cg rising over the 0.8 in travel."""
    assert 0.0 < gx9.arm_angle[0] < math.radians(5.0)
    assert np.all(np.diff(gx9.cg_radius) > 0)
    assert np.all(np.diff(gx9.arm_angle) > 0) and np.all(gx9.force_coefficient > 0)
    assert np.max(np.abs(gx9.residual)) < 1e-10
    exact = pivot_arm_table(**GX9, ramp=gx9_ramp_profile(), max_travel=0.020, points=5)
    print("\nGX9 (4 x 134 g): d mm, theta1 deg, r_cg mm, F/w^2 kg m, contact x mm, angle deg")
    for i in range(5):
        print(f"  {exact.travel[i] / MM:4.1f}  {math.degrees(exact.arm_angle[i]):8.4f}  "
              f"{exact.cg_radius[i] / MM:8.4f}  {exact.force_coefficient[i]:.6f}  "
              f"{exact.contact_position[i] / MM:7.3f}  {math.degrees(exact.contact_angle[i]):6.2f}")
    # regression values of this model (not external data), rel 1e-6
    np.testing.assert_allclose(np.degrees(exact.arm_angle),
                               [0.639003, 4.495066, 10.380805, 15.373449, 19.195135], rtol=1e-6)
    np.testing.assert_allclose(exact.cg_radius / MM,
                               [42.245255, 44.464884, 47.826861, 50.630910, 52.733529],
                               rtol=1e-6)
    np.testing.assert_allclose(exact.force_coefficient,
                               [0.0046525462, 0.017042258, 0.015964872, 0.013403755,
                                0.0097715288], rtol=1e-6)
    w0 = float(gx9.speed_for_force(GX9_PRELOAD, 0.0))
    print(f"  preload {GX9_PRELOAD:.1f} N balanced at travel 0 by {w0 / RPM:.0f} rpm")


def test_gx9_terps_equations_hold(gx9):
    """TERPS convention, literally: x = x_ramp + d - L cos t1 - r cos t2 and
    r_shoulder + L sin t1 + r sin t2 = r_cage - h(x), t2 the ramp normal's angle."""
    ramp = gx9_ramp_profile()
    t1, d, x = gx9.arm_angle, gx9.travel, gx9.contact_position
    t2 = math.pi / 2 - gx9.contact_angle
    L, r = GX9["arm_length"], GX9["roller_radius"]
    np.testing.assert_allclose(GX9["ramp_offset"] + d - L * np.cos(t1) - r * np.cos(t2), x,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(GX9["pivot_radius"] + L * np.sin(t1) + r * np.sin(t2),
                               GX9["cage_radius"] - ramp.height(x), rtol=0, atol=1e-12)
    # the roller clears the whole ramp (brute force over a 0.5 um polyline) by < 1e-10 m
    xs = np.linspace(0, 0.04, 80001)
    hs = ramp.height(xs)
    X = GX9["ramp_offset"] + d[::8] - L * np.cos(t1[::8])
    Y = GX9["cage_radius"] - GX9["pivot_radius"] - L * np.sin(t1[::8])
    gap = np.min(np.hypot(X[:, None] - xs[None, :], Y[:, None] - hs[None, :]), axis=1) - r
    np.testing.assert_allclose(gap, 0.0, rtol=0, atol=1e-10)


def test_gx9_rolls_over_the_corner_at_5_mm(gx9):
    """The GX9 profile's slope jumps at x = 5 mm (convex corner): the roller pivots about it
    over a range of travel, and the force stays continuous there."""
    on_corner = np.isclose(gx9.contact_position, 0.005, rtol=0, atol=1e-12)
    assert on_corner.sum() > 10
    before, after = math.atan(0.205), math.atan(0.705)  # contact angle = surface angle
    ca = gx9.contact_angle[on_corner]
    assert np.all((ca >= before - 1e-9) & (ca <= after + 1e-9)) and np.all(np.diff(ca) > 0)
    # continuous: halving the grid step halves the largest step of the coefficient
    finer = pivot_arm_table(**GX9, ramp=gx9_ramp_profile(), max_travel=GX9_TRAVEL, points=801)
    ratio = np.max(np.abs(np.diff(finer.force_coefficient))) / np.max(
        np.abs(np.diff(gx9.force_coefficient)))
    assert 0.45 < ratio < 0.55


@pytest.mark.parametrize("travel_mm", [0.0, 2.5, 5.0, 10.0, 15.0, 20.32])
def test_lever_form_equals_energy_form(travel_mm):
    """THESIS 'Contact Angle' as statics: N = M_centrifugal / l_N, F = N sin(contact angle)
    equals the energy form (1/2) w^2 dJ/ds, rel 1e-6 (GX9 point mass and cinder rigid arm)."""
    w = 300.0
    for kw, ramp, smax in ((GX9, gx9_ramp_profile(), GX9_TRAVEL),
                           (CINDER, cinder_ramp(), CINDER_TRAVEL)):
        s = min(travel_mm * MM, smax)
        energy = pivot_arm_table(**kw, ramp=ramp, max_travel=max(s, 1e-6), points=2)
        lever = pivot_arm_force_lever(**kw, ramp=ramp, travel=s, omega=w)
        i = 1 if s > 0 else 0
        assert lever["force"] == pytest.approx(float(energy.force(w, energy.travel[i])),
                                               rel=1e-6)
        assert lever["force"] == pytest.approx(
            kw["count"] * lever["normal_force"] * math.sin(lever["contact_angle"]), rel=1e-12)


# ===================================== cinder ==========================================
def test_cinder_reference_b_flyweight_force(cinder):
    """CINDER: its primary clamp is flyweight force minus spring, 12784 (0.09409 + s) N:
    clamp + spring from reference_b_summary.csv must equal w^2 * our coefficient.
    Tolerance rel 2e-4 (the CSV rounds clamp to 0.1 N and rpm to 0.1 rpm)."""
    k, x0 = CINDER_SPRING
    for t, rpm, shift_mm, clamp in CINDER_ROWS:
        s = shift_mm * MM
        theirs = clamp + k * (x0 + s)
        ours = float(cinder.force(rpm * RPM, s))
        assert ours == pytest.approx(theirs, rel=2e-4), (t, ours, theirs)
    assert np.max(np.abs(cinder.residual)) < 1e-10
    print("\ncinder reference_b: s mm, r_cg mm, F/w^2 kg m, theta deg")
    for s in (0.0, 2.4892 * MM, 10 * MM, 19.05 * MM):
        tab = pivot_arm_table(**CINDER, ramp=cinder_ramp(), max_travel=max(s, 1e-9), points=2)
        i = 1 if s > 0 else 0
        print(f"  {s / MM:7.4f}  {tab.cg_radius[i] / MM:.4f}  {tab.force_coefficient[i]:.6f}  "
              f"{math.degrees(tab.arm_angle[i]):.4f}")
    w, s = 3184.0 * RPM, 4.786 * MM
    print(f"  t=1.25 s: F_fw {float(cinder.force(w, s)):.1f} N vs clamp + spring "
          f"{2344.8 + k * (x0 + s):.1f} N")


def test_cinder_rigid_arm_second_moment_matters(cinder):
    """Point-mass arm (second moment dropped) differs from the rigid arm by ~0.5 %."""
    kw = {key: v for key, v in CINDER.items() if key != "second_moment"}
    point = pivot_arm_table(**kw, ramp=cinder_ramp(), max_travel=CINDER_TRAVEL)
    rel = np.abs(point.force_coefficient / cinder.force_coefficient - 1)
    assert 1e-3 < rel.max() < 2e-2


# ===================================== cam face (thesis) ===============================
def test_thesis_cam_face_table(thesis):
    t, tab = thesis
    A, B, C = (t["phases"][k] for k in "ABC")
    assert A[1] == B[0] and B[1] == C[0] and C[1] == t["profile"].end
    assert A[0] < tab.contact_position[0] < A[1]  # engagement contact in area A
    assert C[0] < tab.contact_position[-1] < C[1]  # full shift on the shift curve C
    assert np.all(np.diff(tab.contact_position) > 0)  # rolls heel -> tip
    assert np.all(np.diff(tab.force_coefficient) < 0)  # monotone (falls: see profile doc)
    assert np.all(np.diff(tab.cg_radius) > 0)
    assert np.max(np.abs(tab.residual)) < 1e-10
    assert t["arguments"]["mass"] == pytest.approx(0.12 * 0.45359237, rel=1e-12)  # THESIS


def test_grinding_engagement_area_changes_engagement_speed(thesis):
    """THESIS 2.2.3: 0.025 in off the cam 'can change engine speeds by as much as 500 RPMs';
    grinding a flat raises engagement. Engagement: w = sqrt(F_preload / coefficient(0)),
    preload 120 lbf."""
    t, tab = thesis
    preload = 120 * LBF
    ground = t["profile"].ground(*t["phases"]["A"], 0.025 * INCH)
    tab2 = cam_face_table(cam_profile=ground, **t["arguments"])
    w0, w1 = (float(x.speed_for_force(preload, 0.0)) / RPM for x in (tab, tab2))
    print(f"\nthesis flyweight: engagement {w0:.0f} rpm, A ground 0.025 in: {w1:.0f} rpm "
          f"({w1 - w0:+.0f} rpm); coefficient {tab.coefficient(0):.6f} -> "
          f"{tab2.coefficient(0):.6f} kg m; arm turns "
          f"{math.degrees(tab2.arm_angle[0] - tab.arm_angle[0]):+.2f} deg")
    assert 3000 < w0 < 4500
    assert 20 < w1 - w0 < 500  # raises engagement, by tens of rpm
    np.testing.assert_allclose(tab2.force_coefficient[-50:], tab.force_coefficient[-50:],
                               rtol=1e-12)  # beyond the grind nothing changes
    assert np.max(np.abs(tab2.residual)) < 1e-10


# ===================================== errors ==========================================
def test_geometry_that_cannot_assemble_names_the_parameter():
    ramp = gx9_ramp_profile()
    short = dict(GX9, arm_length=0.010)
    with pytest.raises(SetupError) as e:
        pivot_arm_table(**short, ramp=ramp, max_travel=GX9_TRAVEL)
    assert e.value.key == "arm_length" and e.value.value == 0.010
    assert "cannot reach" in str(e.value)
    with pytest.raises(SetupError) as e:  # ramp surface inside the arm even folded in
        pivot_arm_table(**dict(GX9, cage_radius=0.015), ramp=ramp, max_travel=GX9_TRAVEL)
    assert e.value.key == "cage_radius" and e.value.value == 0.015
    with pytest.raises(SetupError) as e:
        pivot_arm_table(**GX9, ramp=ramp, max_travel=0.040)  # past the 40 mm ramp
    assert e.value.key == "max_travel" and e.value.value == 0.040
    with pytest.raises(SetupError) as e:
        pivot_arm_table(**dict(GX9, ramp_offset=0.030), ramp=ramp, max_travel=GX9_TRAVEL)
    assert e.value.key == "ramp_offset" and e.value.value == 0.030
    with pytest.raises(SetupError) as e:
        pivot_arm_table(**GX9, ramp=ramp, max_travel=GX9_TRAVEL, ramp_direction=0)
    assert e.value.key == "ramp_direction"
    t = thesis_flyweight_profile()
    with pytest.raises(SetupError) as e:
        cam_face_table(cam_profile=t["profile"], **dict(t["arguments"], max_travel=0.05))
    assert e.value.key == "cam_profile" and e.value.value in (t["profile"].start, t["profile"].end)
    with pytest.raises(SetupError) as e:  # roller 100 mm away: beyond the 40 mm weight
        cam_face_table(cam_profile=t["profile"], **dict(t["arguments"], roller_axial=0.1))
    assert e.value.key == "roller_axial" and e.value.value == 0.1


def test_grinding_part_of_a_changes_the_contact_angle_like_a_notch(thesis):
    """THESIS 'Engagement Phase': 'To increase engagement less of an angle is desired,
    whereas to decrease engagement more of an angle is desired.' Grinding 0.025 in off only
    the heel side of A leaves the roller (at u = 13 mm) on the ground slope, a smaller
    contact angle: engagement rises; grinding ahead of it steepens the angle: it falls.
    Both of the order of the thesis's 'as much as 500 RPMs' (bounds 150..700 rpm)."""
    t, tab = thesis
    preload, depth = 120 * LBF, 0.025 * INCH
    w0 = float(tab.speed_for_force(preload)) / RPM
    results = {}
    for name, (a, b) in {"heel": (0.008, 0.012), "ahead": (0.014, 0.018)}.items():
        ground = cam_face_table(cam_profile=t["profile"].ground(a, b, depth, blend=2 * MM),
                                **t["arguments"])
        results[name] = (float(ground.speed_for_force(preload)) / RPM - w0,
                         ground.contact_angle[0] - tab.contact_angle[0])
    print("\nthesis flyweight, partial grinds of A: "
          + ", ".join(f"{k} {dw:+.0f} rpm (contact angle {math.degrees(da):+.2f} deg)"
                      for k, (dw, da) in results.items()))
    assert 150 < results["heel"][0] < 700 and results["heel"][1] < 0
    assert -700 < results["ahead"][0] < -150 and results["ahead"][1] > 0
