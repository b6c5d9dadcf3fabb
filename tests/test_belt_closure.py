"""Tests of cvtlab.physics.belt (belt tension / sheave clamp closure, torque capacity).

Sources: DESIGN.md "Physics: Belt closure" and "Capacity" (thrust = int (T - T_c) dphi /
(2 tan beta), the no-load rule F_p / theta_p = F_s / theta_s, capacity 2 mu r F / cos beta);
the Euler/capstan creep closure derived in the module docstring of cvtlab.physics.belt,
checked here against a numerical integration of the belt-element equations. Geometry
numbers are validation/README.md case 2 (public Baja model notes: half-angle 11.5 deg, low
ratio r_p = 36.2077 mm, r_s = 101.6 mm, wraps 149.87 / 210.13 deg) and the helix of case 3
(46.04 mm, 33 deg); belt friction 0.3 (cvtlab.parts.Belt default) and 0.3 kg/m are
estimated. Every tolerance is explicit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp

from cvtlab.errors import SetupError
from cvtlab.parts.helix import HelixProfile, secondary_clamp_force
from cvtlab.physics import belt

DEG = math.pi / 180.0
BETA = 0.200712864  # rad, 11.5 deg (validation/README.md case 2)
MU = 0.3  # belt on sheave (Belt.friction default; estimated)
MPL = 0.3  # kg/m (estimated)
RP, RS = 0.0362077, 0.1016  # m, low ratio (case 2)
TP, TS = 149.87 * DEG, 210.13 * DEG  # rad, wraps at s = 0 (case 2)
MU_EFF = MU / math.sin(BETA)

betas = st.floats(9 * DEG, 16 * DEG)
frictions = st.floats(0.15, 0.6)
wraps = st.floats(2.0, 4.3)
clamps = st.floats(10.0, 1.0e4)
fractions = st.floats(0.0, 0.999)  # share of the secondary's gross-slip pull
centrifugals = st.floats(0.0, 500.0)


def gross_slip_difference(clamp, friction=MU, half_angle=BETA):
    """T1 - T2 that makes alpha = theta: 2 mu' tan(beta) F."""
    return 2 * friction / math.sin(half_angle) * math.tan(half_angle) * clamp


# --- elementary pieces -------------------------------------------------------------------

def test_centrifugal_tension_hand_value():
    assert belt.centrifugal_tension(0.3, 20.0) == pytest.approx(120.0, rel=1e-15)
    np.testing.assert_allclose(belt.centrifugal_tension(0.3, [0.0, 10.0]), [0.0, 30.0])


def test_effective_friction_of_a_vee():
    # mu' = mu / sin(beta): 0.3 / sin(11.5 deg) = 0.3 / 0.199368 = 1.50476
    assert belt.effective_friction(MU, BETA) == pytest.approx(1.50476, abs=5e-6)


@settings(max_examples=100, deadline=None)
@given(t=st.floats(100.0, 3000.0), tc=st.floats(1e-3, 99.0), th=wraps, b=betas)
def test_centrifugal_tension_reduces_thrust_for_the_same_tension(t, tc, th, b):
    f0 = belt.thrust_from_tension(t, th, b, 0.0)
    f1 = belt.thrust_from_tension(t, th, b, tc)
    assert f1 == pytest.approx((t - tc) * th / (2 * math.tan(b)), rel=1e-14)
    assert f1 < f0


# --- no-load limit -----------------------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(f=clamps, tp=wraps, ts=wraps, b=betas, mu=frictions, v=st.floats(0.0, 40.0))
def test_no_load_thrust_per_wrap_is_equal(f, tp, ts, b, mu, v):
    # DESIGN.md: with no load F_p / theta_p = F_s / theta_s
    c = belt.closure(0.0, 0.05, 0.08, tp, ts, v, MPL, b, mu, f)
    assert c.active_arc == 0.0 and c.tight_tension == c.slack_tension
    assert c.primary_clamp / tp == pytest.approx(f / ts, rel=1e-12)
    assert c.slip_margin == 1.0


# --- the closure against the belt-element equations --------------------------------------

def element_thrust(entry_tension, wrap, active, tc, sign):
    """Integrate dT/dphi and dF/dphi along the wrap from the entry (solve_ivp, DOP853).

    Idle arc first (dT = 0), then the active arc dT/dphi = sign * mu' (T - T_c); the thrust
    grows as dF/dphi = (T - T_c) / (2 tan beta). Returns (exit tension, thrust).
    """
    def rhs(_, y, creeping):
        return [sign * MU_EFF * (y[0] - tc) if creeping else 0.0,
                (y[0] - tc) / (2 * math.tan(BETA))]

    y = [entry_tension, 0.0]
    for a, b, creeping in ((0.0, wrap - active, False), (wrap - active, wrap, True)):
        if b > a:
            y = solve_ivp(rhs, (a, b), y, args=(creeping,), method="DOP853", rtol=1e-13,
                          atol=1e-12).y[:, -1]
    return y


@pytest.mark.parametrize("torque", [5.0, 15.0, 25.4])
def test_closed_form_equals_integrated_element_equations(torque):
    tc = belt.centrifugal_tension(MPL, 15.0)
    fs = 1656.6  # N, about the case-3 side force
    st_ = belt.solve_tensions(fs, torque / RP, TS, BETA, MU, tc)
    t1, t2, a = st_.tight_tension, st_.slack_tension, st_.active_arc
    assert 0.0 < a < TP
    # driver: enters from the tight span (idle arc at T1), tension falls to T2 at exit
    exit_p, fp_num = element_thrust(t1, TP, a, tc, -1.0)
    # driven: enters from the slack span (idle arc at T2), tension rises to T1 at exit
    exit_s, fs_num = element_thrust(t2, TS, a, tc, +1.0)
    assert exit_p == pytest.approx(t2, rel=1e-10)
    assert exit_s == pytest.approx(t1, rel=1e-10)
    assert fs_num == pytest.approx(fs, rel=1e-9)
    fp = belt.primary_clamp_required(t1, t2, a, TP, BETA, MU, tc)
    assert fp_num == pytest.approx(fp, rel=1e-9)
    # the placement of the idle arc matters: at the exit side it would give another thrust
    wrong = belt.thrust_from_tension(t2, TP, BETA, tc, active_arc=a, tension_difference=t1 - t2,
                                     friction=MU)
    assert abs(wrong - fp) > 0.05 * fp


def test_closed_form_equals_quadrature_of_the_tension_profile():
    tc, t2, ratio_arc = 40.0, 300.0, 1.3
    t1 = tc + (t2 - tc) * math.exp(MU_EFF * ratio_arc)

    def driver(phi):  # idle at T1 from the entry, exponential fall over the last alpha
        return t1 if phi < TP - ratio_arc else tc + (t1 - tc) * math.exp(
            -MU_EFF * (phi - (TP - ratio_arc)))

    def driven(phi):  # idle at T2 from the entry, exponential rise over the last alpha
        return t2 if phi < TS - ratio_arc else tc + (t2 - tc) * math.exp(
            MU_EFF * (phi - (TS - ratio_arc)))

    for profile, wrap, idle in ((driver, TP, t1), (driven, TS, t2)):
        num, _ = quad(lambda p, f=profile: f(p) - tc, 0.0, wrap, points=[wrap - ratio_arc],
                      epsabs=0.0, epsrel=1e-13)
        closed = belt.thrust_from_tension(idle, wrap, BETA, tc, active_arc=ratio_arc,
                                          tension_difference=t1 - t2, friction=MU)
        assert num / (2 * math.tan(BETA)) == pytest.approx(closed, rel=1e-9)


# --- the solve ---------------------------------------------------------------------------

def bisect_active_arc(S, D, theta, mu_eff):
    """Independent reference: bisection on the (decreasing) thrust residual in alpha."""
    lo, hi = np.zeros_like(S), np.array(theta, dtype=float)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        res = D / np.expm1(mu_eff * mid) * (theta - mid) + D / mu_eff - S
        lo, hi = np.where(res > 0, mid, lo), np.where(res > 0, hi, mid)
    return 0.5 * (lo + hi)


@settings(max_examples=300, deadline=None)
@given(f=clamps, frac=fractions, th=wraps, b=betas, mu=frictions, tc=centrifugals)
def test_solve_tensions_residual_and_reference(f, frac, th, b, mu, tc):
    mu_eff = mu / math.sin(b)
    d = frac * gross_slip_difference(f, mu, b)
    s = belt.solve_tensions(f, d, th, b, mu, tc)
    assert not s.secondary_slips
    # closure (3) holds to 1e-12 and the tension ratio is exp(mu' alpha)
    back = belt.thrust_from_tension(s.slack_tension, th, b, tc, active_arc=s.active_arc,
                                    tension_difference=s.tight_tension - s.slack_tension,
                                    friction=mu)
    assert back == pytest.approx(f, rel=1e-12)
    assert s.tight_tension - s.slack_tension == pytest.approx(d, rel=1e-12, abs=1e-9)
    if d > 0:
        # the test's own T - T_c loses ~T_c / (T2 - T_c) ulps to cancellation
        cancellation = 1.0 + tc / (s.slack_tension - tc)
        assert (s.tight_tension - tc) / (s.slack_tension - tc) == pytest.approx(
            math.exp(mu_eff * s.active_arc), rel=1e-12 * cancellation)
        assume(s.active_arc > 1e-3)  # bisection resolves alpha to ~1e-16 rad absolute
        ref = bisect_active_arc(2 * math.tan(b) * f, d, th, mu_eff)
        assert s.active_arc == pytest.approx(float(ref), rel=1e-11)


def test_solve_converges_far_past_real_belts():
    # mu' theta_s up to 25 (real belts ~5) and loads from 1e-12 of capacity to 1 - 1e-12
    rng = np.random.default_rng(11)
    n = 20000
    th = rng.uniform(0.5, 2 * np.pi - 0.1, n)
    mu_eff = rng.uniform(0.02, 25.0, n) / th
    b = 12 * DEG
    f = 10 ** rng.uniform(0, 4, n)
    frac = np.concatenate([10 ** rng.uniform(-12, 0, n // 2), 1 - 10 ** rng.uniform(-12, 0,
                                                                                      n // 2)])
    d = frac * 2 * mu_eff * math.tan(b) * f
    mu = mu_eff * math.sin(b)
    s = belt.solve_tensions(f, d, th, b, mu)
    back = belt.thrust_from_tension(s.slack_tension, th, b, active_arc=s.active_arc,
                                    tension_difference=s.tight_tension - s.slack_tension,
                                    friction=mu)
    np.testing.assert_allclose(back, f, rtol=1e-12)
    ratio = s.tight_tension / s.slack_tension
    np.testing.assert_allclose(np.log(ratio), mu_eff * s.active_arc, rtol=1e-12, atol=1e-14)


def test_capacity_equals_closure_at_full_active_arc():
    # DESIGN.md capacity 2 mu r F / cos(beta) is the closure's alpha = theta limit
    fs = 1656.6
    d = gross_slip_difference(fs)
    s = belt.solve_tensions(fs, d, TS, BETA, MU, 30.0)
    assert not s.secondary_slips
    assert s.active_arc == pytest.approx(TS, rel=1e-12)
    assert d * RS == pytest.approx(belt.torque_capacity(RS, fs, MU, BETA), rel=1e-12)
    # the primary at alpha = theta_p: the clamp it needs is the capacity relation inverted
    t1, t2 = 30.0 + d * 2.0, 30.0 + d
    fp = belt.primary_clamp_required(t1, t2, TP, TP, BETA, MU, 30.0)
    assert belt.torque_capacity(RP, fp, MU, BETA) == pytest.approx(d * RP, rel=1e-12)
    # just past the limit the secondary slips and returns the limiting state
    over = belt.solve_tensions(fs, d * 1.01, TS, BETA, MU, 30.0)
    assert over.secondary_slips and over.active_arc == TS
    assert over.tight_tension - over.slack_tension == pytest.approx(d, rel=1e-12)


def test_slip_is_flagged_and_limits_the_transmitted_torque():
    c = belt.closure(np.array([10.0, 60.0]), RP, RS, TP, TS, 10.0, MPL, BETA, MU, 600.0)
    assert list(c.secondary_slips) == [False, True]
    assert c.transmitted_torque[0] == pytest.approx(10.0, rel=1e-12)
    assert c.transmitted_torque[1] == pytest.approx(c.secondary_capacity[1] * RP / RS,
                                                    rel=1e-12)
    assert c.slip_margin[1] < 0.0 and c.primary_slips[1]  # alpha = theta_s > theta_p


def test_slip_margin_values():
    assert belt.slip_margin(0.0, TP, TS) == 1.0
    assert belt.slip_margin(TP, TP, TS) == 0.0
    assert belt.slip_margin(TS, TP, TS) < 0.0
    np.testing.assert_allclose(belt.slip_margin([0.5, 1.0], 3.0, 2.0), [0.75, 0.5])


# --- torque balance, monotonicity, centrifugal offset ------------------------------------

@settings(max_examples=200, deadline=None)
@given(tau=st.floats(0.0, 60.0), rp=st.floats(0.03, 0.08), rs=st.floats(0.05, 0.11),
       f=st.floats(500.0, 8000.0), v=st.floats(0.0, 30.0))
def test_tension_difference_times_radius_is_the_torque(tau, rp, rs, f, v):
    c = belt.closure(tau, rp, rs, TP, TS, v, MPL, BETA, MU, f)
    assume(not c.secondary_slips)
    d = c.tight_tension - c.slack_tension
    assert d * rp == pytest.approx(tau, rel=1e-12, abs=1e-12)
    assert d * rs == pytest.approx(tau * rs / rp, rel=1e-12, abs=1e-12)  # secondary torque
    assert c.transmitted_torque == pytest.approx(tau, rel=1e-12, abs=1e-12)


def test_more_secondary_clamp_means_less_slip_and_more_primary_clamp():
    fs = np.linspace(400.0, 6000.0, 200)
    c = belt.closure(20.0, RP, RS, TP, TS, 12.0, MPL, BETA, MU, fs)
    ok = ~c.secondary_slips
    assert ok[-150:].all()
    assert np.all(np.diff(c.active_arc[ok]) < 0)
    assert np.all(np.diff(c.slip_margin[ok]) > 0)
    assert np.all(np.diff(c.primary_clamp[ok]) > 0)


def test_more_torque_means_more_slip_and_higher_thrust_ratio_on_the_low_line():
    fs = 1656.6
    tau = np.linspace(0.0, 0.999 * belt.torque_capacity(RS, fs, MU, BETA) * RP / RS, 400)
    c = belt.closure(tau, RP, RS, TP, TS, 12.0, MPL, BETA, MU, fs)
    assert np.all(np.diff(c.active_arc) > 0) and np.all(np.diff(c.slip_margin) < 0)
    assert c.clamp_ratio[0] == pytest.approx(TP / TS, rel=1e-12)  # no-load rule
    # F_p / F_s rises with torque over the upper half of the slip margin ...
    upper = c.slip_margin >= 0.5
    assert upper.sum() > 50 and np.all(np.diff(c.clamp_ratio[upper]) > 0)
    print(f"\nlow line, F_s {fs} N: F_p/F_s from {c.clamp_ratio[0]:.4f} to "
          f"{c.clamp_ratio[upper][-1]:.4f} at slip margin 0.5, max {c.clamp_ratio.max():.4f}")


def test_thrust_ratio_peaks_then_returns_to_one_at_gross_slip():
    # a property of this closure (see the module docstring): with equal wraps the ratio
    # starts at 1, peaks near half the active arc, and ends at 1 where both sheaves need
    # (T1 - T2) / (2 mu' tan beta)
    fs, th = 2000.0, math.pi
    d = gross_slip_difference(fs) * np.linspace(0.0, 1.0, 2001)
    s = belt.solve_tensions(fs, d, th, BETA, MU)
    fp = belt.primary_clamp_required(s.tight_tension, s.slack_tension, s.active_arc, th,
                                     BETA, MU)
    q = fp / fs
    peak = int(np.argmax(q))
    assert q[0] == pytest.approx(1.0, rel=1e-12) and q[-1] == pytest.approx(1.0, rel=1e-9)
    assert np.all(np.diff(q[:peak + 1]) > 0) and np.all(np.diff(q[peak:]) < 0)
    margin = 1 - s.active_arc[peak] / th
    assert 0.3 < margin < 0.7
    print(f"\nequal wraps pi, mu' {MU_EFF:.4f}: peak F_p/F_s {q[peak]:.4f} at slip margin "
          f"{margin:.3f}")


def test_centrifugal_tension_only_offsets_the_tensions():
    # for the same clamp and torque T - T_c is the same, so thrusts and alpha do not change
    slow = belt.closure(20.0, RP, RS, TP, TS, 0.0, MPL, BETA, MU, 2000.0)
    fast = belt.closure(20.0, RP, RS, TP, TS, 30.0, MPL, BETA, MU, 2000.0)
    assert fast.centrifugal_tension == pytest.approx(MPL * 900.0, rel=1e-15)
    assert fast.slack_tension - slow.slack_tension == pytest.approx(270.0, rel=1e-12)
    assert fast.tight_tension - slow.tight_tension == pytest.approx(270.0, rel=1e-12)
    assert fast.active_arc == pytest.approx(slow.active_arc, rel=1e-14)
    assert fast.primary_clamp == pytest.approx(slow.primary_clamp, rel=1e-12)


# --- the helix and the closure together, vectorisation, errors ----------------------------

def test_case2_low_ratio_with_case3_helix():
    # secondary torque from 25.4 N*m at the case-2 low ratio; helix of case 3, no springs
    tau_p = 25.4
    fs = secondary_clamp_force(tau_p * RS / RP, 0.0, helix=HelixProfile(33 * DEG),
                               helix_radius=46.04e-3, torsion_rate=0.0, torsion_preload=0.0,
                               spring_rate=0.0, spring_preload=0.0)
    c = belt.closure(tau_p, RP, RS, TP, TS, 10.0, MPL, BETA, MU, fs)
    assert not c.secondary_slips and not c.primary_slips and 0 < c.slip_margin < 1
    assert c.secondary_capacity > tau_p * RS / RP  # the helix clamp holds the torque
    print(f"\ncase 2 low ratio + case 3 helix: F_s {fs:.1f} N, T1 {c.tight_tension:.1f} N, "
          f"T2 {c.slack_tension:.1f} N, alpha {c.active_arc / DEG:.2f} deg, F_p "
          f"{c.primary_clamp:.1f} N, slip margin {c.slip_margin:.4f}")


def test_vectorised_equals_scalar():
    rng = np.random.default_rng(5)
    n = 300
    args = (rng.uniform(0, 40, n), rng.uniform(0.03, 0.08, n), rng.uniform(0.06, 0.1, n),
            rng.uniform(2.4, 3.3, n), rng.uniform(3.0, 3.9, n), rng.uniform(0, 30, n), MPL,
            BETA, MU, rng.uniform(300, 4000, n))
    vec = belt.closure(*args)
    for i in range(0, n, 7):
        one = belt.closure(*(a[i] if np.ndim(a) else a for a in args))
        assert isinstance(one.primary_clamp, float) and isinstance(one.secondary_slips, bool)
        for name in ("tight_tension", "slack_tension", "active_arc", "primary_clamp",
                     "slip_margin", "primary_capacity", "transmitted_torque"):
            assert getattr(vec, name)[i] == pytest.approx(getattr(one, name), rel=1e-13,
                                                          abs=1e-15)
        assert vec.secondary_slips[i] == one.secondary_slips
    grid = belt.closure(np.array([5.0, 10.0])[:, None], RP, RS, TP, TS, 10.0, MPL, BETA, MU,
                        np.array([800.0, 1600.0, 3200.0]))
    assert grid.tight_tension.shape == grid.secondary_clamp.shape == (2, 3)


@pytest.mark.parametrize("kwargs, key", [
    (dict(primary_torque=-1.0), "primary_torque"),
    (dict(friction=0.0), "friction"),
    (dict(half_angle=100 * DEG), "half_angle"),
    (dict(secondary_clamp=-5.0), "secondary_clamp"),
    (dict(secondary_wrap=7.0), "wrap"),
])
def test_bad_inputs_raise_setup_error(kwargs, key):
    base = dict(primary_torque=10.0, primary_radius=RP, secondary_radius=RS, primary_wrap=TP,
                secondary_wrap=TS, belt_speed=10.0, mass_per_length=MPL, half_angle=BETA,
                friction=MU, secondary_clamp=1000.0)
    with pytest.raises(SetupError, match=key):
        belt.closure(**{**base, **kwargs})
