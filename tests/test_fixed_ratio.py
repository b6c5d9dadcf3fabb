"""Fixed-ratio rigid-body solver (thesis sections 3.2.3 and 4.2.2).

Sources:
- thesis = <repo>/../shared/seed/000_70f30f007db9a2c1.txt, sections 3.2.3
  ("Building the Model": three MSC Adams models at low 4:1, 1:1 and high
  ratio, a motor applying a constant 100 lb·ft to the driver, non-slipping
  belt) and 4.2.2 ("Graphical Results": low model settles at driver 153 rpm,
  driven 38.25 rpm).
- <repo>/../shared/validation/README.md, case 1 (the same numbers).
- Closed forms: a first-order linear ODE J dw/dt = T - c w has
  w(t) = (T/c)(1 - exp(-c t / J)); a non-slipping belt at ratio R reflects
  J_s as J_s / R^2 and c (on the driven shaft) as c / R^2.

The inertias are not in the thesis; the values used are estimates.
"""

from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest
from scipy.optimize import brentq

from cvtlab.errors import OutputError, SetupError, SolverError
from cvtlab.solvers import (
    FixedRatioModel,
    FixedRatioResult,
    equilibrium_damping,
    settled_duration,
    simulate_fixed_ratio,
)
from cvtlab.units import to_si

RPM = 60.0 / (2.0 * math.pi)  # rad/s -> rpm

# Thesis section 3.2.3 / 4.2.2: constant 100 lb·ft on the driver, low ratio 4:1, 153 rpm.
THESIS_TORQUE = to_si("100 lbf*ft", "torque")
THESIS_DRIVER_SPEED = to_si("153 rpm", "angular_speed")
THESIS_RATIO = 4.0
# Estimates (not in the thesis): engine + primary, and secondary + driveline.
DRIVER_INERTIA = 0.05  # kg m^2, estimated
DRIVEN_INERTIA = 0.1  # kg m^2, estimated


def thesis_low_model(**overrides) -> FixedRatioModel:
    fields = dict(
        ratio=THESIS_RATIO,
        driver_inertia=DRIVER_INERTIA,
        driven_inertia=DRIVEN_INERTIA,
        engine_torque=THESIS_TORQUE,
        driven_damping=equilibrium_damping(THESIS_RATIO, THESIS_TORQUE, THESIS_DRIVER_SPEED),
        name="low",
    )
    fields.update(overrides)
    return FixedRatioModel(**fields)


# --- 1. thesis low-ratio run ---------------------------------------------------------

def test_equilibrium_damping_thesis_value():
    # Brief/thesis: R = 4, T = 100 lbf·ft = 135.58 N·m, 153 rpm -> about 135.4 N·m·s/rad.
    assert THESIS_TORQUE == pytest.approx(135.5818, rel=1e-6)
    c = equilibrium_damping(THESIS_RATIO, THESIS_TORQUE, THESIS_DRIVER_SPEED)
    assert c == pytest.approx(THESIS_RATIO ** 2 * THESIS_TORQUE / THESIS_DRIVER_SPEED,
                              rel=1e-15)
    assert c == pytest.approx(135.4, abs=0.05)


def test_thesis_low_ratio_settles_at_153_and_38_25_rpm():
    # Thesis 4.2.2: "153 RPMs and 38.25 RPMs for the driven once the system has reached
    # equilibrium"; validation/README.md case 1.
    model = thesis_low_model()
    tau = model.effective_inertia * THESIS_RATIO ** 2 / model.driven_damping
    result = simulate_fixed_ratio(model, duration=30 * tau)  # 30 time constants
    s = result.summary
    assert isinstance(result, FixedRatioResult)
    assert s["final_driver_speed_rpm"] == pytest.approx(153.0, rel=1e-4)
    assert s["final_driven_speed_rpm"] == pytest.approx(38.25, rel=1e-4)
    assert s["equilibrium_driver_speed_rpm"] == pytest.approx(153.0, rel=1e-9)
    assert s["equilibrium_driven_speed_rpm"] == pytest.approx(38.25, rel=1e-9)
    # Thesis: "38.25 RPMs * 4 = 153 RPMs" — the ratio relation holds at every sample.
    np.testing.assert_allclose(result["driver_speed_rpm"],
                               THESIS_RATIO * result["driven_speed_rpm"], rtol=1e-12, atol=0)
    # Steady state: the belt delivers R times the engine torque to the driven pulley.
    assert s["torque_multiplication"] == pytest.approx(THESIS_RATIO, rel=1e-4)
    # Constant torque + viscous c: tau = J_eff R^2 / c.
    assert s["linearised_time_constant_s"] == pytest.approx(tau, rel=1e-12)
    assert s["time_to_63pct_s"] == pytest.approx(tau, rel=1e-5)
    assert result.meta["model"] == "low" and result.meta["ratio"] == THESIS_RATIO


@pytest.mark.parametrize("name, ratio", [
    ("low", 4.0),     # thesis 3.2.3: low 4:1
    ("mid", 1.0),     # thesis 3.2.3: 1:1
    ("high", 0.75),   # thesis 3.2.3 diameters: secondary min 6 in / primary max 8 in
])
def test_three_thesis_models_ratio_relation(name, ratio):
    c = equilibrium_damping(THESIS_RATIO, THESIS_TORQUE, THESIS_DRIVER_SPEED)
    model = thesis_low_model(ratio=ratio, name=name, driven_damping=c)
    result = simulate_fixed_ratio(model, duration=0.3)
    driver, driven = result["driver_speed_rpm"], result["driven_speed_rpm"]
    np.testing.assert_allclose(driver, ratio * driven, rtol=1e-12, atol=0)
    # Same damper on the driven shaft: equilibrium driver speed R^2 T / c.
    expected = ratio ** 2 * THESIS_TORQUE / c * RPM
    assert result.summary["equilibrium_driver_speed_rpm"] == pytest.approx(expected, rel=1e-9)
    # Thesis 4.2.2: driver faster than driven in low, equal at 1:1, slower in high.
    end = -1
    if ratio > 1:
        assert driver[end] > driven[end]
    elif ratio == 1:
        assert driver[end] == driven[end]
    else:
        assert driver[end] < driven[end]


# --- 2. analytic spin-up ---------------------------------------------------------------

def test_spin_up_matches_closed_form_at_ratio_one():
    T, c, J_p, J_s = 20.0, 2.0, 0.3, 0.2  # N·m, N·m·s/rad, kg m^2 (arbitrary)
    J = J_p + J_s
    model = FixedRatioModel(ratio=1.0, driver_inertia=J_p, driven_inertia=J_s,
                            engine_torque=T, driven_damping=c)
    result = simulate_fixed_ratio(model, duration=5 * J / c)
    t = result["time_s"][1:]
    exact = (T / c) * (1.0 - np.exp(-c * t / J)) * RPM
    np.testing.assert_allclose(result["driver_speed_rpm"][1:], exact, rtol=1e-4, atol=0)
    assert result["driver_speed_rpm"][0] == 0.0
    assert result.summary["linearised_time_constant_s"] == pytest.approx(J / c, rel=1e-12)
    # a linear model's own 63 % time is its time constant (to the integrator's tolerance)
    assert result.summary["time_constant_s"] == pytest.approx(J / c, rel=1e-7)
    # the default duration shows the whole spin-up: 1.5 x the 99 % time, ln(100) J / c
    assert settled_duration(model) == pytest.approx(1.5 * math.log(100) * J / c, rel=1e-6)


def test_spin_up_matches_closed_form_with_reflected_inertia_and_damping():
    T, c, J_p, J_s, R = 20.0, 8.0, 0.05, 0.4, 2.5
    J_eff, c_eff = J_p + J_s / R ** 2, c / R ** 2
    model = FixedRatioModel(ratio=R, driver_inertia=J_p, driven_inertia=J_s,
                            engine_torque=T, driven_damping=c)
    result = simulate_fixed_ratio(model, duration=6 * J_eff / c_eff)
    t = result["time_s"][1:]
    exact = (T / c_eff) * (1.0 - np.exp(-c_eff * t / J_eff)) * RPM
    np.testing.assert_allclose(result["driver_speed_rpm"][1:], exact, rtol=1e-4, atol=0)
    np.testing.assert_allclose(result["driven_speed_rpm"][1:], exact / R, rtol=1e-4, atol=0)
    assert result.summary["linearised_time_constant_s"] == pytest.approx(J_eff / c_eff, rel=1e-12)
    assert result.summary["effective_inertia_kg_m2"] == pytest.approx(J_eff, rel=1e-15)


def test_initial_speed_above_equilibrium_spins_down():
    model = thesis_low_model()
    start = 2 * THESIS_DRIVER_SPEED
    result = simulate_fixed_ratio(model, duration=0.3, initial_driver_speed=start)
    assert result["driver_speed_rpm"][0] == pytest.approx(306.0, rel=1e-12)
    assert result.summary["final_driver_speed_rpm"] == pytest.approx(153.0, rel=1e-4)
    tau = result.summary["linearised_time_constant_s"]
    # Step from 306 down to 153 rpm covers 1 - 1/e of the way in one time constant.
    assert result.summary["time_to_63pct_s"] == pytest.approx(tau, rel=1e-5)
    assert abs(result.summary["energy_balance_residual"]) < 1e-6


# --- 3. belt inertia -----------------------------------------------------------------

def test_belt_mass_adds_m_rp_squared():
    m, r_p = 0.6, 0.0254  # kg (estimated belt), m (thesis primary minimum 2 in diameter)
    plain = thesis_low_model()
    belted = thesis_low_model(belt_mass=m, primary_radius=r_p)
    assert belted.effective_inertia - plain.effective_inertia == pytest.approx(m * r_p ** 2,
                                                                               rel=1e-12)
    c = plain.driven_damping
    expected_tau = (DRIVER_INERTIA + m * r_p ** 2 + DRIVEN_INERTIA / 16) * 16 / c
    result = simulate_fixed_ratio(belted, duration=0.2)
    assert result.summary["linearised_time_constant_s"] == pytest.approx(expected_tau, rel=1e-12)
    assert result.summary["time_to_63pct_s"] == pytest.approx(expected_tau, rel=1e-5)
    # Belt inertia does not move the equilibrium.
    assert result.summary["equilibrium_driver_speed_rpm"] == pytest.approx(153.0, rel=1e-9)
    # The belt's own inertia is on the driver side: during spin-up the belt takes
    # T_e - (J_p + m r_p^2) dw/dt, so less than without the belt mass at the same speed.
    early = simulate_fixed_ratio(belted, duration=1e-3, samples=3)
    accel = THESIS_TORQUE / belted.effective_inertia  # at rest, no damping torque yet
    assert early["belt_torque_driver_nm"][0] == pytest.approx(
        THESIS_TORQUE - (DRIVER_INERTIA + m * r_p ** 2) * accel, rel=1e-12)


# --- 4. energy balance ---------------------------------------------------------------

def test_energy_balance_viscous():
    result = simulate_fixed_ratio(thesis_low_model(), duration=0.1)
    s = result.summary
    assert abs(s["energy_balance_residual"]) < 1e-6
    assert s["driver_work_j"] > 0 and s["damping_work_j"] > 0
    assert s["kinetic_energy_j"] == pytest.approx(
        0.5 * s["effective_inertia_kg_m2"] * (s["final_driver_speed_rpm"] / RPM) ** 2,
        rel=1e-12)
    # Constant torque: engine work = T * angle turned, which is T * integral of w dt.
    t, w = result["time_s"], result["driver_speed_rpm"] / RPM
    angle = np.sum(np.diff(t) * (w[1:] + w[:-1]) / 2)  # trapezoid rule, 401 samples
    assert s["driver_work_j"] == pytest.approx(THESIS_TORQUE * angle, rel=1e-4)


# --- 5. torque curve -----------------------------------------------------------------

def test_falling_torque_line_equilibrium():
    a, b = 60.0, 0.5  # T_e = a - b w (N·m, N·m·s/rad), arbitrary engine curve
    R, c = 3.0, 9.0

    def torque(w):
        return a - b * w

    model = FixedRatioModel(ratio=R, driver_inertia=0.05, driven_inertia=0.1,
                            engine_torque=torque, driven_damping=c)
    expected = a / (b + c / R ** 2)  # root of a - b w = c w / R^2
    result = simulate_fixed_ratio(model, duration=1.0)
    s = result.summary
    assert s["equilibrium_driver_speed_rpm"] == pytest.approx(expected * RPM, rel=1e-9)
    assert s["final_driver_speed_rpm"] == pytest.approx(expected * RPM, rel=1e-6)
    # Linearised: tau = J_eff / (c / R^2 + b).
    assert s["linearised_time_constant_s"] == pytest.approx(
        model.effective_inertia / (c / R ** 2 + b), rel=1e-6)
    assert "torque" in result.meta["engine_torque"]


def test_torque_curve_alone_without_damping():
    # The falling curve is the only "resistance": equilibrium where T_e = 0, w = a / b.
    model = FixedRatioModel(ratio=2.0, driver_inertia=0.05, driven_inertia=0.1,
                            engine_torque=lambda w: 30.0 - 0.2 * w)
    result = simulate_fixed_ratio(model, duration=0.1)
    assert result.summary["equilibrium_driver_speed_rpm"] == pytest.approx(150.0 * RPM,
                                                                           rel=1e-9)


def test_no_resistance_has_no_equilibrium():
    model = FixedRatioModel(ratio=4.0, driver_inertia=0.05, driven_inertia=0.1,
                            engine_torque=THESIS_TORQUE)
    result = simulate_fixed_ratio(model, duration=0.5)
    s = result.summary
    assert s["equilibrium_driver_speed_rpm"] is None
    assert s["linearised_time_constant_s"] is None and s["time_to_63pct_s"] is None
    # Free acceleration: w = T t / J_eff.
    assert s["final_driver_speed_rpm"] == pytest.approx(
        THESIS_TORQUE * 0.5 / model.effective_inertia * RPM, rel=1e-8)
    assert abs(s["energy_balance_residual"]) < 1e-6
    assert json.loads(result.to_json(include_columns=False))["summary"][
        "equilibrium_driver_speed_rpm"] is None


# --- 6. driven load ------------------------------------------------------------------

def test_quadratic_driven_load_equilibrium():
    k, c, R, T = 0.02, 0.5, 2.0, 40.0  # T_load = k w_s^2 (N·m·s^2/rad^2), arbitrary

    def load(w_s):
        return k * w_s ** 2

    model = FixedRatioModel(ratio=R, driver_inertia=0.05, driven_inertia=0.2,
                            engine_torque=T, driven_damping=c, driven_load=load)
    # Independent root: T = (c w/R + k (w/R)^2) / R over a wide bracket.
    root = brentq(lambda w: T - (c * w / R + k * (w / R) ** 2) / R, 0.0, 1e4, xtol=1e-14)
    result = simulate_fixed_ratio(model, duration=3.0)
    s = result.summary
    assert s["equilibrium_driver_speed_rpm"] == pytest.approx(root * RPM, rel=1e-9)
    assert s["final_driver_speed_rpm"] == pytest.approx(root * RPM, rel=1e-4)
    # Linearised: d(resistance reflected)/dw = (c + 2 k w_s) / R^2.
    tau = model.effective_inertia * R ** 2 / (c + 2 * k * root / R)
    assert s["linearised_time_constant_s"] == pytest.approx(tau, rel=1e-6)
    assert s["load_work_j"] > 0
    assert abs(s["energy_balance_residual"]) < 1e-6


# --- 7. errors -----------------------------------------------------------------------

@pytest.mark.parametrize("field, value", [
    ("ratio", 0.0), ("ratio", -4.0), ("ratio", math.nan),
    ("driver_inertia", 0.0), ("driven_inertia", -0.1),
    ("driven_damping", -1.0), ("belt_mass", -0.1), ("engine_torque", "100 lbf*ft"),
])
def test_bad_model_fields_raise_setup_error(field, value):
    with pytest.raises(SetupError, match=field) as info:
        thesis_low_model(**{field: value})
    assert info.value.key == field
    assert isinstance(info.value, ValueError)


def test_bad_simulation_arguments():
    model = thesis_low_model()
    with pytest.raises(SetupError, match="duration"):
        simulate_fixed_ratio(model, duration=0.0)
    with pytest.raises(SetupError, match="samples"):
        simulate_fixed_ratio(model, duration=1.0, samples=1)
    with pytest.raises(TypeError):
        simulate_fixed_ratio(model, duration=1.0, tolerance=1e-3)  # unknown keyword
    with pytest.raises(SetupError, match="ratio"):
        equilibrium_damping(0.0, THESIS_TORQUE, THESIS_DRIVER_SPEED)


def test_non_finite_torque_raises_solver_error():
    def broken(w):
        return THESIS_TORQUE if w < 10.0 else math.nan

    model = thesis_low_model(engine_torque=broken)
    with pytest.raises(SolverError, match=r"t = .* s"):
        simulate_fixed_ratio(model, duration=0.1)


def test_integrator_failure_raises_solver_error_with_time():
    # Blow-up w' = w^2 (engine torque growing with speed) has no solution past t = 1/w0.
    model = FixedRatioModel(ratio=1.0, driver_inertia=0.5, driven_inertia=0.5,
                            engine_torque=lambda w: w * w)
    with pytest.raises(SolverError, match="Required step size") as info:
        simulate_fixed_ratio(model, duration=2.0, initial_driver_speed=1.0, method="RK45")
    failed_at = float(re.search(r"failed at t = (\S+) s", str(info.value)).group(1))
    assert failed_at == pytest.approx(1.0, abs=1e-3)  # singularity at t = 1/w0 = 1 s


# --- 8. plots ------------------------------------------------------------------------

def test_plot_png_and_html(tmp_path):
    result = simulate_fixed_ratio(thesis_low_model(), duration=0.1)
    png = tmp_path / "low.png"
    fig = result.plot(png)
    assert png.stat().st_size > 1000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ax = fig.axes[0]
    styles = {line.get_label(): (line.get_linestyle(), line.get_color())
              for line in ax.get_lines() if not line.get_label().startswith("_")}
    # Thesis 4.2.2: "The blue dotted line shows the driver and the solid red line the driven."
    assert styles["driver (primary)"] == (":", "blue")
    assert styles["driven (secondary)"] == ("-", "red")
    assert "rpm" in ax.get_ylabel() and "(s)" in ax.get_xlabel()

    page = tmp_path / "low.html"
    result.plot(page, title="CVT_Low_Ratio")
    text = page.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    assert "data:image/png;base64," in text
    assert "equilibrium_driver_speed_rpm" in text and "CVT_Low_Ratio" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["low.html", "low.png"]


def test_plot_bad_extension_writes_nothing(tmp_path):
    result = simulate_fixed_ratio(thesis_low_model(), duration=0.05, samples=11)
    with pytest.raises(OutputError, match=".pdf"):
        result.plot(tmp_path / "low.pdf")
    assert list(tmp_path.iterdir()) == []


def test_plot_into_existing_axes():
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot()
    result = simulate_fixed_ratio(thesis_low_model(), duration=0.05, samples=11)
    assert result.plot(ax=ax) is fig


# --- 9. CSV and JSON -----------------------------------------------------------------

def test_csv_header_units_and_json_summary(tmp_path):
    result = simulate_fixed_ratio(thesis_low_model(), duration=0.1, samples=21)
    path = tmp_path / "low.csv"
    result.to_csv(path)
    with path.open(newline="") as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert header == ["time_s", "driver_speed_rpm", "driven_speed_rpm", "driver_torque_nm",
                      "belt_torque_driver_nm", "driven_torque_nm", "driver_power_w",
                      "driven_power_w"]
    assert all(name.endswith(("_s", "_rpm", "_nm", "_w")) for name in header)
    assert len(rows) == 22
    data = json.loads(result.to_json(tmp_path / "low.json"))
    assert data["summary"]["equilibrium_driver_speed_rpm"] == pytest.approx(153.0, rel=1e-9)
    assert data["meta"]["model"] == "low"
    assert json.loads((tmp_path / "low.json").read_text())["summary"] == data["summary"]
