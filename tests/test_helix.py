"""Tests of cvtlab.parts.helix (the torque-sensing secondary's force law).

Sources: DESIGN.md "Physics: Secondary" (the force law); the thesis
(seed/000_70f30f007db9a2c1.txt) eq 13 (= eq 2) for the side force and section 2.2.3 for the
button friction (~10 % plain, ~5 % Teflon, ~0 rollers); validation/README.md case 3 (Baja GX9
side force, 372 lbf) and case 4 (progressive 40-36 and 38-36-34 helices). Every tolerance is
explicit: 1e-12 relative where both sides are closed forms of the same algebra.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from cvtlab import equations
from cvtlab.errors import SetupError
from cvtlab.parts.helix import (
    HelixProfile,
    secondary_clamp_force,
    thesis_side_force,
    torsion_torque,
)

LBF = 4.4482216152605  # N, exact
DEG = math.pi / 180.0
REL = 1e-12

NO_SPRINGS = dict(torsion_rate=0.0, torsion_preload=0.0, spring_rate=0.0, spring_preload=0.0)
# a plausible secondary (estimated): 0.32 N*m/rad torsion (0.05 lbf*in/deg) wound 120 deg
# (validation/README.md case 6: ~1/3 turn), a 10 N/mm axial spring with 150 N preload
SPRINGS = dict(torsion_rate=0.32, torsion_preload=120 * DEG, spring_rate=1.0e4,
               spring_preload=150.0)

angles = st.floats(20 * DEG, 50 * DEG)
torques = st.floats(0.0, 500.0)
travels = st.floats(0.0, 0.03)
radii = st.floats(0.02, 0.08)


# --- validation case 3 and thesis eq 13 --------------------------------------------------

def test_case3_thesis_side_force():
    # validation/README.md case 3: 25.4 N*m, ratio 3.9, ramp radius 46.04 mm, 33 deg
    # -> "thesis eq 13 gives 372 lbf"; 3 printed digits -> half a unit = 0.5 lbf
    sf = thesis_side_force(25.4, 3.9, 46.04e-3, 33 * DEG)
    assert sf / LBF == pytest.approx(372.0, abs=0.5)
    # hand calculation: 25.4 * 3.9 / (2 * 0.04604 * tan 33 deg) = 1656.58 N
    assert sf == pytest.approx(25.4 * 3.9 / (2 * 0.04604 * math.tan(33 * DEG)), rel=REL)
    # the unit-aware eq 13 of cvtlab.equations gives the same number
    q = equations.secondary_side_force("25.4 N*m", 3.9, "46.04 mm", "33 deg")
    assert sf == pytest.approx(q.to("N").magnitude, rel=REL)


def test_case3_full_law_reduces_to_eq13():
    # DESIGN.md: SF is the tau_s/2 term alone; tau_s = T * SR, share 0.5, no springs
    helix = HelixProfile(33 * DEG)
    x = np.linspace(0.0, 0.02, 5)
    f = secondary_clamp_force(25.4 * 3.9, x, helix=helix, helix_radius=46.04e-3, **NO_SPRINGS)
    np.testing.assert_allclose(f, thesis_side_force(25.4, 3.9, 46.04e-3, 33 * DEG), rtol=REL)


@settings(max_examples=200, deadline=None)
@given(t=st.floats(0.1, 200.0), sr=st.floats(0.5, 4.5), r=radii, a=angles, x=travels)
def test_full_law_equals_eq13_property(t, sr, r, a, x):
    f = secondary_clamp_force(t * sr, x, helix=HelixProfile(a), helix_radius=r, **NO_SPRINGS)
    assert f == pytest.approx(thesis_side_force(t, sr, r, a), rel=REL)


# --- trends ------------------------------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(a1=angles, da=st.floats(0.5 * DEG, 10 * DEG), tau=st.floats(1.0, 500.0), x=travels,
       mu=st.sampled_from([0.0, 0.05, 0.10]), d=st.sampled_from([1, -1]))
def test_lower_helix_angle_gives_more_clamp(a1, da, tau, x, mu, d):
    # thesis section 2.2.3 / DESIGN.md: lower angle = more clamp (with springs and friction)
    kw = dict(helix_radius=0.05, helix_friction=mu, direction=d, **SPRINGS)
    low = secondary_clamp_force(tau, x, helix=HelixProfile(a1), **kw)
    high = secondary_clamp_force(tau, x, helix=HelixProfile(a1 + da), **kw)
    assert low > high


@pytest.mark.parametrize("mu", [0.10, 0.05])  # thesis 2.2.3: plain buttons, Teflon-coated
def test_button_friction_hysteresis(mu):
    helix, tau, r = HelixProfile(33 * DEG), 100.0, 0.05
    kw = dict(helix=helix, helix_radius=r, helix_friction=mu, **NO_SPRINGS)
    up = secondary_clamp_force(tau, 0.01, direction=1, **kw)
    down = secondary_clamp_force(tau, 0.01, direction=-1, **kw)
    ideal = secondary_clamp_force(tau, 0.01, direction=0, **kw)
    rho = math.atan(mu)
    assert up > ideal > down
    assert up == pytest.approx(0.5 * tau / (r * math.tan(33 * DEG - rho)), rel=REL)
    assert down == pytest.approx(0.5 * tau / (r * math.tan(33 * DEG + rho)), rel=REL)
    # hand values at 33 deg: mu 0.10 -> +25.88 % / -18.97 %, mu 0.05 -> +11.86 % / -10.16 %
    expected = {0.10: (1.2588, 0.8103), 0.05: (1.1186, 0.8984)}[mu]
    assert (up / ideal, down / ideal) == pytest.approx(expected, abs=1e-4)


@settings(max_examples=100, deadline=None)
@given(tau=torques, x=travels, a=angles)
def test_no_friction_opening_equals_closing(tau, x, a):
    kw = dict(helix=HelixProfile(a), helix_radius=0.05, helix_friction=0.0, **SPRINGS)
    up = secondary_clamp_force(tau, x, direction=1, **kw)
    assert up == secondary_clamp_force(tau, x, direction=-1, **kw)  # roller secondary


@settings(max_examples=100, deadline=None)
@given(tau=torques, x=travels, s1=st.floats(0.0, 1.0), s2=st.floats(0.0, 1.0))
def test_torsion_torque_is_not_shared(tau, x, s1, s2):
    # DESIGN.md: T_cam = s tau_s + T_torsion; the torsion term is not halved
    helix, r = HelixProfile((40 * DEG, 36 * DEG), (0.01,)), 0.05
    kw = dict(helix=helix, helix_radius=r, **SPRINGS)
    a = helix.angle(x)
    tors = torsion_torque(x, helix=helix, helix_radius=r, torsion_rate=SPRINGS["torsion_rate"],
                          torsion_preload=SPRINGS["torsion_preload"])
    spring = SPRINGS["spring_preload"] + SPRINGS["spring_rate"] * x
    for s in (s1, s2):
        f0 = secondary_clamp_force(0.0, x, torque_share=s, **kw)
        assert f0 == pytest.approx(tors / (r * math.tan(a)) + spring, rel=REL)
        f = secondary_clamp_force(tau, x, torque_share=s, **kw)
        assert f - f0 == pytest.approx(s * tau / (r * math.tan(a)), rel=1e-9, abs=1e-9)


def test_torsion_preload_adds_kappa_phi0_over_r_tan():
    helix, r, kappa, phi0 = HelixProfile(36 * DEG), 0.05, 5.0, 120 * DEG
    kw = dict(helix=helix, helix_radius=r, torsion_rate=kappa, spring_rate=0.0,
              spring_preload=0.0)
    f1 = secondary_clamp_force(50.0, 0.01, torsion_preload=phi0, **kw)
    f0 = secondary_clamp_force(50.0, 0.01, torsion_preload=0.0, **kw)
    assert f1 - f0 == pytest.approx(kappa * phi0 / (r * math.tan(36 * DEG)), rel=1e-12)


def test_axial_spring_and_negative_cam_torque():
    helix = HelixProfile(36 * DEG)
    kw = dict(helix=helix, helix_radius=0.05, torsion_rate=1.0, torsion_preload=0.5,
              spring_rate=2.0e4, spring_preload=100.0)
    # buttons lift off the ramp when the cam torque would be negative: spring only
    assert secondary_clamp_force(-50.0, 0.01, **kw) == pytest.approx(100.0 + 200.0, rel=REL)


# --- the helix profile -------------------------------------------------------------------

def test_two_segment_twist_hand_calculation():
    # progressive 40-36 (validation/README.md case 4), break at 10 mm, ramp radius 50 mm.
    # Hand: 10 mm / tan 40 = 11.91754 mm and 15 mm / tan 36 = 20.64573 mm of ramp arc
    # -> (0.01191754 + 0.02064573) / 0.05 = 0.651265 rad at 25 mm (6 digits: abs 5e-7).
    h = HelixProfile((40 * DEG, 36 * DEG), (0.010,))
    assert h.twist(0.025, 0.05) == pytest.approx(0.651265, abs=5e-7)
    exact = (0.010 / math.tan(40 * DEG) + 0.015 / math.tan(36 * DEG)) / 0.05
    assert h.twist(0.025, 0.05) == pytest.approx(exact, rel=REL)
    assert h.twist(0.005, 0.05) == pytest.approx(0.005 / math.tan(40 * DEG) / 0.05, rel=REL)
    assert h.angle([0.0, 0.0099, 0.010, 0.03]) == pytest.approx(
        [40 * DEG, 40 * DEG, 36 * DEG, 36 * DEG], rel=REL)  # right-continuous at the break


def test_blended_three_segment_twist_against_quadrature():
    # 38-36-34 (validation/README.md case 4), breaks at 8 and 16 mm, 2 mm linear blends
    h = HelixProfile((38 * DEG, 36 * DEG, 34 * DEG), (0.008, 0.016), transition=0.002)
    assert h.angle(0.008) == pytest.approx(37 * DEG, rel=REL)  # mid-blend
    assert h.angle([0.0069, 0.0091, 0.0171]) == pytest.approx(
        [38 * DEG, 36 * DEG, 34 * DEG], rel=REL)
    r = 0.045
    # blend in closed form: int cot(theta) dx = ln(sin theta_b / sin theta_a) / theta'
    slope = -2 * DEG / 0.002
    blend = math.log(math.sin(36 * DEG) / math.sin(38 * DEG)) / slope
    hand = (0.007 / math.tan(38 * DEG) + blend + 0.005 / math.tan(36 * DEG)) / r
    assert h.twist(0.014, r) == pytest.approx(hand, rel=REL)
    for x in (0.003, 0.0075, 0.0085, 0.012, 0.0165, 0.025):
        num, _ = quad(lambda t: 1.0 / (r * math.tan(h.angle(t))), 0.0, x,
                      points=[p for p in (0.007, 0.009, 0.015, 0.017) if p < x],
                      epsabs=0.0, epsrel=1e-13, limit=200)
        assert h.twist(x, r) == pytest.approx(num, rel=1e-11)


@settings(max_examples=100, deadline=None)
@given(x=st.floats(0.0005, 0.03), tau=torques)
def test_force_law_is_virtual_work_dual_of_twist(x, tau):
    # frictionless: the cam's axial force times dx equals its torque times dphi
    h = HelixProfile((40 * DEG, 36 * DEG), (0.012,), transition=0.003)
    r, t_cam = 0.05, 0.5 * tau + 2.0
    f = secondary_clamp_force(tau, x, helix=h, helix_radius=r, torsion_rate=0.0,
                              torsion_preload=0.0, spring_rate=0.0, spring_preload=0.0)
    dx = 1e-7
    dphi = (h.twist(x + dx, r) - h.twist(x - dx, r)) / (2 * dx)
    assert 0.5 * tau / (r * math.tan(h.angle(x))) == pytest.approx(f, rel=REL)
    assert (0.5 * tau) * dphi == pytest.approx(f, rel=1e-6, abs=1e-9)
    assert t_cam * dphi == pytest.approx(t_cam / (r * math.tan(h.angle(x))), rel=1e-6)


def test_negative_travel_extends_the_first_angle():
    h = HelixProfile((40 * DEG, 36 * DEG), (0.01,), transition=0.002)
    assert h.angle(-0.001) == pytest.approx(40 * DEG, rel=REL)
    assert h.twist(-0.001, 0.05) == pytest.approx(-0.001 / (0.05 * math.tan(40 * DEG)),
                                                  rel=REL)


@pytest.mark.parametrize("kwargs", [
    dict(angles=40.0),  # degrees by mistake
    dict(angles=(40 * DEG, 36 * DEG)),  # break missing
    dict(angles=(40 * DEG, 36 * DEG), breaks=(0.01, 0.02)),  # one break too many
    dict(angles=(40 * DEG, 36 * DEG, 34 * DEG), breaks=(0.02, 0.01)),  # not increasing
    dict(angles=(40 * DEG, 36 * DEG), breaks=(0.01,), transition=0.03),  # blend below 0
    dict(angles=(38 * DEG, 36 * DEG, 34 * DEG), breaks=(0.01, 0.012), transition=0.004),
])
def test_bad_profiles_raise_setup_error(kwargs):
    with pytest.raises(SetupError, match="secondary.helix"):
        HelixProfile(**kwargs)


# --- guards and vectorisation ------------------------------------------------------------

def test_self_locking_cam_raises_with_numbers():
    helix = HelixProfile(5 * DEG)  # below the 5.71 deg friction angle of mu = 0.10
    kw = dict(helix=helix, helix_radius=0.05, helix_friction=0.10, **NO_SPRINGS)
    with pytest.raises(SetupError, match=r"self-locks: angle 5 deg, friction 0.1 .*5.711"):
        secondary_clamp_force([10.0, 20.0], [0.0, 0.01], direction=1, **kw)
    assert secondary_clamp_force(10.0, 0.0, direction=-1, **kw) > 0.0  # closing is fine
    with pytest.raises(SetupError, match="direction"):
        secondary_clamp_force(10.0, 0.0, direction=2, **kw)


def test_vectorised_equals_scalar():
    h = HelixProfile((40 * DEG, 36 * DEG), (0.01,), transition=0.002)
    rng = np.random.default_rng(7)
    tau, x = rng.uniform(0, 300, 1000), rng.uniform(0, 0.025, 1000)
    d = rng.choice([-1, 1], 1000)
    kw = dict(helix=h, helix_radius=0.05, helix_friction=0.05, **SPRINGS)
    vec = secondary_clamp_force(tau, x, direction=d, **kw)
    one = [secondary_clamp_force(t, xi, direction=int(di), **kw)
           for t, xi, di in zip(tau, x, d, strict=True)]
    assert isinstance(one[0], float)
    np.testing.assert_allclose(vec, one, rtol=1e-15)
    assert secondary_clamp_force(tau[:, None], x[None, :3], **kw).shape == (1000, 3)
