"""Tests of cvtlab.geometry (exact open-belt geometry).

Reference values come from <repo>/../shared/validation/README.md, case 2 ("Belt geometry
with all inputs given (public Baja model notes)"), cited per value below. Every tolerance
is explicit; for a reference printed with n significant digits the tolerance is half a unit
in its last printed digit.
"""

from __future__ import annotations

import doctest
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cvtlab import geometry as g
from cvtlab.errors import GeometryError

# --- validation case 2 inputs (README case 2, "public Baja model notes") -----------------
L2 = 0.953262  # m, pitch length
BETA2 = 0.200712864  # rad, sheave face half-angle (11.5 deg)
RP_MIN2 = 0.0362077  # m, primary minimum pitch radius (s = 0)
RS_MAX2 = 0.1016  # m, secondary maximum pitch radius (s = 0)
DZ2 = 2.4892e-3  # m, primary dead-zone travel
SMAX2 = 19.05e-3  # m, maximum primary travel
CORD2 = 2.54e-3  # m, cord depth (pitch line below the outer surface)


def half_unit(printed: str) -> float:
    """Half a unit in the last printed digit of a reference number, e.g. '2.806' -> 5e-4."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0**-decimals


@pytest.fixture(scope="module")
def case2():
    C = g.center_distance(L2, RP_MIN2, RS_MAX2)
    rp_full = g.radius_from_travel(SMAX2, RP_MIN2, BETA2, deadzone=DZ2, direction=1.0)
    rs_full = g.secondary_radius(L2, C, rp_full)
    return {"C": C, "rp_full": rp_full, "rs_full": rs_full}


# --- 1. validation case 2 ----------------------------------------------------------------

def test_case2_center_distance(case2):
    # README case 2: "centre distance 0.251617 m (9.906 in)"; 6 digits -> rel 1e-5
    assert case2["C"] == pytest.approx(0.251617, rel=1e-5)
    assert case2["C"] / 0.0254 == pytest.approx(9.906, abs=half_unit("9.906"))


def test_case2_radii_at_full_travel(case2):
    # README case 2: "at full primary travel r_p = 0.076907 m, r_s = 0.066196 m"; rel 1e-5.
    # Convention: r_p = r0 + (s_max - deadzone) / (2 tan beta) (dead zone subtracted).
    assert case2["rp_full"] == pytest.approx(0.076907, rel=1e-5)
    assert case2["rs_full"] == pytest.approx(0.066196, rel=1e-5)


def test_case2_geometric_ratios(case2):
    # README case 2: "geometric ratio 2.806 -> 0.8607"; tolerance half a unit in last digit
    low = g.ratio_from_radii(RP_MIN2, RS_MAX2)
    high = g.ratio_from_radii(case2["rp_full"], case2["rs_full"])
    assert low == pytest.approx(2.806, abs=half_unit("2.806"))
    assert high == pytest.approx(0.8607, abs=half_unit("0.8607"))


def test_case2_cord_line_ratios(case2):
    # README case 2: "at the cord line 2.942 -> 0.8560" (radii minus the cord depth);
    # tolerance half a unit in the last printed digit
    low = g.ratio_from_radii(g.pitch_radius(RP_MIN2, CORD2), g.pitch_radius(RS_MAX2, CORD2))
    high = g.ratio_from_radii(g.pitch_radius(case2["rp_full"], CORD2),
                              g.pitch_radius(case2["rs_full"], CORD2))
    assert low == pytest.approx(2.942, abs=half_unit("2.942"))
    assert high == pytest.approx(0.8560, abs=half_unit("0.8560"))


def test_case2_wrap_angles(case2):
    # README case 2: "wrap angles 149.87 / 210.13 deg at s = 0 and 184.88 / 175.12 deg at
    # full travel"; tolerance half a unit in the last printed digit (0.005 deg)
    tol = half_unit("149.87")
    tp, ts = map(math.degrees, g.wrap_angles(RP_MIN2, RS_MAX2, case2["C"]))
    assert (tp, ts) == (pytest.approx(149.87, abs=tol), pytest.approx(210.13, abs=tol))
    tp, ts = map(math.degrees, g.wrap_angles(case2["rp_full"], case2["rs_full"], case2["C"]))
    assert (tp, ts) == (pytest.approx(184.88, abs=tol), pytest.approx(175.12, abs=tol))


# --- 2. belt length constant along a sweep ------------------------------------------------

def test_belt_length_constant_along_sweep(case2):
    # 200 primary radii from the case 2 minimum to full travel; rel 1e-9 (brief)
    C = case2["C"]
    rp = np.linspace(RP_MIN2, case2["rp_full"], 200)
    rs = g.secondary_radius(L2, C, rp)
    assert rs.shape == (200,)
    np.testing.assert_allclose(g.belt_length(rp, rs, C), L2, rtol=1e-9, atol=0)
    assert np.all(np.diff(rs) < 0)  # secondary closes down as the primary opens up


# --- 3. inverses (property based) ---------------------------------------------------------

radius = st.floats(0.005, 0.2)  # m, 5 mm .. 200 mm
extra = st.floats(1e-3, 1.0)  # m, C - |r_s - r_p| (margin of 1 mm at least)


@settings(max_examples=300, deadline=None)
@given(radius, radius, extra)
def test_center_distance_inverts_belt_length(rp, rs, ex):
    C = abs(rs - rp) + ex
    # dL/dC = 2 cos(gamma) >= ~0.2 at the 1 mm margin: round-off in C ~ 1e-15 m; rel 1e-12
    assert g.center_distance(g.belt_length(rp, rs, C), rp, rs) == pytest.approx(C, rel=1e-12)


@settings(max_examples=300, deadline=None)
@given(radius, radius, extra)
def test_radius_solvers_invert_belt_length(rp, rs, ex):
    C = abs(rs - rp) + ex
    L = g.belt_length(rp, rs, C)
    # the solution's condition number is L / (theta * r): with theta >= ~0.2 rad at the
    # 1 mm margin and r >= 5 mm, round-off gives at most ~1e-13 relative; rel 1e-12
    assert g.secondary_radius(L, C, rp) == pytest.approx(rs, rel=1e-12)
    assert g.primary_radius(L, C, rs) == pytest.approx(rp, rel=1e-12)


@settings(max_examples=300, deadline=None)
@given(st.floats(0.0, 0.03), radius, st.floats(0.05, 0.5), st.floats(0.0, 5e-3),
       st.sampled_from([1.0, -1.0]))
def test_travel_radius_round_trip(s_beyond, r0, beta, dz, direction):
    s = dz + s_beyond
    r = g.radius_from_travel(s, r0, beta, deadzone=dz, direction=direction)
    # r - r0 = direction * (s - dz) / (2 tan beta) exactly, up to round-off: abs 1e-15 m
    assert direction * (r - r0) == pytest.approx(s_beyond / (2 * math.tan(beta)), abs=1e-15)
    # travel back: abs 1e-15 m (a few ulp of r, times 2 tan beta < 1.1)
    assert g.travel_from_radius(r, r0, beta, deadzone=dz, direction=direction) == \
        pytest.approx(s, abs=1e-15)


def test_radius_constant_inside_deadzone():
    # below the dead zone the radius stays r0 exactly
    s = np.linspace(0.0, DZ2, 7)
    assert np.all(g.radius_from_travel(s, RP_MIN2, BETA2, deadzone=DZ2) == RP_MIN2)
    # secondary: direction -1 from its max radius
    r = g.radius_from_travel(DZ2 + 1e-3, RS_MAX2, BETA2, deadzone=DZ2, direction=-1.0)
    assert r == pytest.approx(RS_MAX2 - 1e-3 / (2 * math.tan(BETA2)), rel=1e-15)


def test_cord_depth_conversions():
    # exact relations; rel 1e-15 for round-off
    assert g.outer_radius(0.05, CORD2) == pytest.approx(0.05254, rel=1e-15)
    assert g.pitch_radius(g.outer_radius(0.05, CORD2), CORD2) == pytest.approx(0.05, rel=1e-15)
    Lo = g.outside_length_from_pitch(L2, CORD2)
    assert Lo == pytest.approx(L2 + 2 * math.pi * CORD2, rel=1e-15)
    assert g.pitch_length_from_outside(Lo, CORD2) == pytest.approx(L2, rel=1e-15)
    # exact for an open belt: the outer-surface length of the same drive (radii + d)
    C = 0.25
    outer = g.belt_length(0.04 + CORD2, 0.09 + CORD2, C)
    assert g.pitch_length_from_outside(outer, CORD2) == \
        pytest.approx(g.belt_length(0.04, 0.09, C), rel=1e-14)


# --- 4. wrap angles and derivatives --------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(radius, radius, extra)
def test_wrap_angles_sum_to_two_pi(rp, rs, ex):
    tp, ts = g.wrap_angles(rp, rs, abs(rs - rp) + ex)
    assert tp + ts == pytest.approx(2 * math.pi, abs=1e-14)  # round-off only
    if abs(rs - rp) > 1e-9:  # the smaller pulley has the smaller wrap (not decidable at ulp)
        assert (tp < ts) == (rp < rs)


def test_equal_radii_wrap_pi():
    assert g.wrap_angles(0.07, 0.07, 0.3) == (math.pi, math.pi)  # exact
    assert g.span_length(0.07, 0.07, 0.3) == 0.3  # exact
    assert g.belt_length(0.07, 0.07, 0.3) == pytest.approx(0.6 + 0.14 * math.pi, rel=1e-15)


@pytest.mark.parametrize(("rp", "rs", "C"), [(0.0362077, 0.1016, 0.251617),
                                             (0.09, 0.03, 0.2), (0.05, 0.05, 0.3)])
def test_derivatives_by_finite_difference(rp, rs, C):
    # central differences, h = 1e-6 m: truncation ~ h^2 L''' ~ 1e-11, round-off ~ eps/h
    # ~ 1e-10; tolerance abs 1e-7 (rad for dL/dr, dimensionless for dL/dC)
    h = 1e-6
    tp, ts = g.wrap_angles(rp, rs, C)
    gamma = math.asin((rs - rp) / C)
    dLdrp = (g.belt_length(rp + h, rs, C) - g.belt_length(rp - h, rs, C)) / (2 * h)
    dLdrs = (g.belt_length(rp, rs + h, C) - g.belt_length(rp, rs - h, C)) / (2 * h)
    dLdC = (g.belt_length(rp, rs, C + h) - g.belt_length(rp, rs, C - h)) / (2 * h)
    assert dLdrp == pytest.approx(tp, abs=1e-7)
    assert dLdrs == pytest.approx(ts, abs=1e-7)
    assert dLdC == pytest.approx(2 * math.cos(gamma), abs=1e-7)


def test_span_length():
    # 3-4-5 triangle: C = 0.05, |r_s - r_p| = 0.03 -> span 0.04; rel 1e-15
    assert g.span_length(0.03, 0.06, 0.05) == pytest.approx(0.04, rel=1e-15)
    assert g.span_length(0.06, 0.03, 0.05) == pytest.approx(0.04, rel=1e-15)


# --- 5. the small-angle formula ------------------------------------------------------------

def small_angle_center_distance(L, rp, rs, sign=1.0):
    """Root of L = 2C + pi (rp + rs) + sign (rs - rp)^2 / C (larger root of the quadratic)."""
    B = L - math.pi * (rp + rs)
    return (B + math.sqrt(B * B - sign * 8 * (rs - rp) ** 2)) / 4


def test_small_angle_formula_case2(case2):
    # README case 2 says "the small-angle formula puts the centre distance ~6.6 % high".
    # The small-angle formula as usually written, L = 2C + pi (rp + rs) + (rs - rp)^2 / C,
    # does NOT do that: it is accurate to O(d^4 / C^3) and is only 0.020 % high here.
    C_sa = small_angle_center_distance(L2, RP_MIN2, RS_MAX2)
    assert C_sa / case2["C"] - 1 == pytest.approx(2.0e-4, abs=0.05e-4)
    # The README's 6.6 % is reproduced by the same formula with the sign of the correction
    # term flipped, L = 2C + pi (rp + rs) - (rs - rp)^2 / C: 6.57 % high; tolerance half a
    # unit in the printed "6.6" (0.05 percentage points)
    C_flip = small_angle_center_distance(L2, RP_MIN2, RS_MAX2, sign=-1.0)
    assert 100 * (C_flip / case2["C"] - 1) == pytest.approx(6.6, abs=half_unit("6.6"))


def test_small_angle_wrap_differs(case2):
    # where the exact formula does matter: the small-angle wrap pi - 2 d / C is 0.34 deg
    # off at s = 0 in case 2 (0.3 deg is more than the 0.005 deg of the README's digits)
    d = RS_MAX2 - RP_MIN2
    tp, _ = g.wrap_angles(RP_MIN2, RS_MAX2, case2["C"])
    assert abs(math.degrees((math.pi - 2 * d / case2["C"]) - tp)) > 0.3


# --- 6. ratio_range -----------------------------------------------------------------------

def test_ratio_range_case2(case2):
    # README case 2 numbers; primary range from radius_from_travel, secondary min 30 mm
    # (small enough not to bind). Ratios to half a unit in the README's last digit.
    pmax = g.radius_from_travel(SMAX2, RP_MIN2, BETA2, deadzone=DZ2)
    rr = g.ratio_range(L2, case2["C"], RP_MIN2, pmax, 0.03, RS_MAX2)
    assert rr.low_ratio == pytest.approx(2.806, abs=half_unit("2.806"))
    assert rr.high_ratio == pytest.approx(0.8607, abs=half_unit("0.8607"))
    # both stops touch at the low end (C was computed from them): a tie reports the primary
    assert (rr.low_limited_by, rr.high_limited_by) == ("primary", "primary")
    assert rr.low_primary_radius == RP_MIN2
    assert rr.low_secondary_radius == pytest.approx(RS_MAX2, rel=1e-13)
    assert rr.high_secondary_radius == pytest.approx(0.066196, rel=1e-5)  # README case 2
    with pytest.raises(AttributeError):  # frozen
        rr.low_ratio = 1.0  # type: ignore[misc]


# hand-built: C = 0.3 m and a belt that closes exactly on (0.03, 0.09) and, since L is
# symmetric in the radii, also on (0.09, 0.03) -> ratios 3 and 1/3 when the primary binds
C_H = 0.3
L_H = g.belt_length(0.03, 0.09, C_H)


def test_ratio_range_primary_stops_bind():
    rr = g.ratio_range(L_H, C_H, 0.03, 0.09, 0.02, 0.10)
    assert (rr.low_limited_by, rr.high_limited_by) == ("primary", "primary")
    assert rr.low_ratio == pytest.approx(3.0, rel=1e-12)  # round-off of the Newton solve
    assert rr.high_ratio == pytest.approx(1 / 3, rel=1e-12)


def test_ratio_range_secondary_stops_bind():
    rr = g.ratio_range(L_H, C_H, 0.03, 0.09, 0.04, 0.08)
    assert (rr.low_limited_by, rr.high_limited_by) == ("secondary", "secondary")
    assert (rr.low_secondary_radius, rr.high_secondary_radius) == (0.08, 0.04)
    assert 0.03 < rr.low_primary_radius < rr.high_primary_radius < 0.09
    for rp, rs in [(rr.low_primary_radius, 0.08), (rr.high_primary_radius, 0.04)]:
        assert g.belt_length(rp, rs, C_H) == pytest.approx(L_H, rel=1e-13)  # round-off
    assert 1 / 3 < rr.high_ratio < rr.low_ratio < 3


def test_ratio_range_mixed_stops():
    rr = g.ratio_range(L_H, C_H, 0.03, 0.09, 0.04, 0.10)
    assert (rr.low_limited_by, rr.high_limited_by) == ("primary", "secondary")
    rr = g.ratio_range(L_H, C_H, 0.03, 0.09, 0.02, 0.08)
    assert (rr.low_limited_by, rr.high_limited_by) == ("secondary", "primary")


def nums(*values):
    """Regex matching all the given numbers (formatted %.6g) in order in a message."""
    return ".*".join(re.escape(f"{v:.6g}") for v in values)


def test_ratio_range_belt_too_long():
    # at the primary max 0.05 m the secondary needs ~0.07 m > its max 0.06 m
    with pytest.raises(GeometryError, match="belt too long") as info:
        g.ratio_range(L_H, C_H, 0.03, 0.05, 0.02, 0.06)
    msg = str(info.value)
    assert re.search(nums(L_H, C_H, 0.05, 0.06), msg)
    assert re.search(re.escape(f"{0.06 / 0.0254:.4g} in"), msg)  # inches too


def test_ratio_range_belt_too_short():
    # at the primary min 0.03 m the secondary needs 0.09 m < its min 0.095 m
    with pytest.raises(GeometryError, match="belt too short") as info:
        g.ratio_range(L_H, C_H, 0.03, 0.09, 0.095, 0.10)
    assert re.search(nums(L_H, C_H, 0.03, 0.09, 0.095), str(info.value))
    assert f"{0.095 / 0.0254:.4g} in" in str(info.value)


def test_ratio_range_min_above_max():
    with pytest.raises(GeometryError, match=r"primary min radius 0\.05 m.*> max.*0\.04 m"):
        g.ratio_range(L_H, C_H, 0.05, 0.04, 0.02, 0.10)
    with pytest.raises(GeometryError, match=r"secondary min radius 0\.1 m.*0\.02 m"):
        g.ratio_range(L_H, C_H, 0.03, 0.09, 0.10, 0.02)


def test_ratio_range_center_distance_too_small():
    # C = 0.05 m: at r_p = 0.02 the belt needs r_s > r_p + C, at r_s = 0.1 it needs r_p < 0
    with pytest.raises(GeometryError, match="centre distance too small") as info:
        g.ratio_range(0.5, 0.05, 0.02, 0.03, 0.06, 0.10)
    assert re.search(nums(0.5, 0.05, 0.02, 0.03, 0.06, 0.1), str(info.value))


# --- GeometryError from the solvers --------------------------------------------------------

def test_secondary_radius_errors():
    with pytest.raises(GeometryError, match="too short.*" + nums(0.3, 0.25, 0.0362077)):
        g.secondary_radius(0.3, 0.25, 0.0362077)
    with pytest.raises(GeometryError, match="too long.*" + nums(3.0, 0.25, 0.0362077)):
        g.secondary_radius(3.0, 0.25, 0.0362077)
    with pytest.raises(GeometryError, match="too short.*" + nums(0.3, 0.25, 0.1)):
        g.primary_radius(0.3, 0.25, 0.1)
    # arrays: the first failing element is named, with its index
    with pytest.raises(GeometryError, match=r"belt length 0\.3 m.*element \(1,\)"):
        g.secondary_radius([0.9, 0.3], 0.25, 0.0362077)
    # |r_s - r_p| = C exactly at the boundary L = 2 pi (r_p + C) is rejected
    with pytest.raises(GeometryError, match="too long"):
        g.secondary_radius(2 * math.pi * 0.3, 0.25, 0.05)
    assert isinstance(GeometryError("x"), ValueError)


def test_center_distance_and_belt_length_errors():
    # L <= 2 pi max(r_p, r_s) = 0.628 m: the pulleys would overlap
    with pytest.raises(GeometryError, match="too short.*" + nums(0.5, 0.05, 0.1)):
        g.center_distance(0.5, 0.05, 0.1)
    with pytest.raises(GeometryError, match=r"exceeds.*centre distance 0\.02 m"):
        g.belt_length(0.05, 0.1, 0.02)
    with pytest.raises(GeometryError, match="exceeds"):
        g.wrap_angles(0.05, 0.1, 0.02)
    with pytest.raises(GeometryError, match="half angle"):
        g.radius_from_travel(0.01, 0.03, 0.0)


def test_center_distance_near_overlap():
    # C only 1 um above |r_s - r_p|: dL/dC = 2 cos(gamma) ~ 0.013 there, so round-off in C
    # is ~1e-14 m; round trip to rel 1e-12
    rp, rs = 0.03, 0.08
    C = rs - rp + 1e-6
    assert g.center_distance(g.belt_length(rp, rs, C), rp, rs) == pytest.approx(C, rel=1e-12)
    # just above the limit 2 pi max(r) the solution still closes the belt (rel 1e-15) with
    # C > |r_s - r_p| (L - L_min grows like (C - |d|)^1.5, so C - |d| is ~1e-9 m here)
    L = 2 * math.pi * rs * (1 + 1e-12)
    C = g.center_distance(L, rp, rs)
    assert C > rs - rp
    assert g.belt_length(rp, rs, C) == pytest.approx(L, rel=1e-15)


# --- 7. vectorisation ----------------------------------------------------------------------

def test_vectorised_equals_scalar(case2):
    rp = np.linspace(RP_MIN2, case2["rp_full"], 12).reshape(3, 4)
    C = np.array([0.24, 0.25, 0.26, 0.27])  # broadcasts along the last axis
    rs = g.secondary_radius(L2, C, rp)
    assert isinstance(rs, np.ndarray) and rs.shape == (3, 4)
    # the vectorised Newton may stop one iteration apart from the scalar one: rel 1e-13
    for idx in np.ndindex(rp.shape):
        r_scalar = g.secondary_radius(L2, float(C[idx[1]]), float(rp[idx]))
        assert isinstance(r_scalar, float)
        assert rs[idx] == pytest.approx(r_scalar, rel=1e-13)
    for fun, args in [(g.belt_length, (rp, rs, C)), (g.center_distance, (L2, rp, rs)),
                      (g.primary_radius, (L2, C, rs)), (g.span_length, (rp, rs, C)),
                      (g.ratio_from_radii, (rp, rs)), (g.outer_radius, (rp, CORD2)),
                      (g.radius_from_travel, (np.linspace(0, SMAX2, 12), RP_MIN2, BETA2))]:
        out = fun(*args)
        shape = np.broadcast_shapes(*(np.shape(a) for a in args))
        assert isinstance(out, np.ndarray) and out.shape == shape
        b = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
        for idx in np.ndindex(shape):
            scalar = fun(*(float(a[idx]) for a in b))
            assert isinstance(scalar, float)
            assert out[idx] == pytest.approx(scalar, rel=1e-13)
    tp, ts = g.wrap_angles(rp, rs, C)
    assert tp.shape == ts.shape == (3, 4)
    assert tp[1, 2] == g.wrap_angles(float(rp[1, 2]), float(rs[1, 2]), float(C[2]))[0]


def test_scalar_types():
    assert type(g.belt_length(0.03, 0.09, 0.3)) is float
    assert type(g.center_distance(L2, RP_MIN2, RS_MAX2)) is float
    assert type(g.radius_from_travel(0.01, 0.03, 0.2)) is float
    assert type(g.belt_length(np.float64(0.03), 0.09, 0.3)) is float
    assert isinstance(g.belt_length([0.03], 0.09, 0.3), np.ndarray)


def test_docstring_examples_run():
    result = doctest.testmod(g, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 10 and result.failed == 0
