"""The thesis's ten-step tuning procedure (section 3.4), run on a setup.

The thesis lays out ten steps around its Adams models and equations 10-16. cvtlab runs each
one on the setup with the solver that now does the job, and says what it found:

1. the three ratio models (low, 1:1, high) from the belt and pulley stops;
2. the engine's torque curve (the Adams "spline file"): peak torque and power;
3. each fixed-ratio model run at the thesis's constant torque (100 lbf*ft): speeds, the
   torque multiplication;
4. the angular speeds into eq 10 (HP = T omega) at the power peak;
5. the driving clutch: where it engages and what rpm it holds, against the power peak;
6. the pressure spring: eq 15 pretension, eq 14 belt force, what a shim does;
7. the flyweights' equations: eq 4 centrifugal force, eq 12 inertia;
8. the flyweight what-if (the thesis's thought experiment): a gram more or less;
9. the secondary: eq 13 side force, what 2 deg of helix does to the shift and the climb;
10. eq 16 efficiency across the shift: the check of progress.

>>> import cvtlab
>>> steps = cvtlab.procedure("thesis-arctic-cat-2004")
>>> len(steps["step"]), steps.findings(1)[0].startswith("low ratio")
(10, True)
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.constants import INCH, LBF, LBF_FT, RPM
from cvtlab.results import Result

TITLES = (
    "the three ratio models", "the engine's torque curve", "the fixed-ratio runs",
    "angular speeds into eq 10", "the driving clutch: what to change",
    "the pressure spring (eq 14, 15)", "the flyweights' equations (eq 4, 10-12)",
    "flyweight what-if", "the secondary: side force and helix (eq 13)",
    "efficiency (eq 16)")


class ProcedureResult(Result):
    """One row per step: ``step``, ``title``, ``text`` (the findings, ``" | "``-joined).
    :meth:`findings` gives a step's findings as a list."""

    def findings(self, step: int) -> list[str]:
        return getattr(self, "_steps", {}).get(step, [])


def procedure(setup, *, torque="100 lbf*ft") -> ProcedureResult:
    """Run the ten steps on ``setup`` (module docstring); ``torque`` drives step 3."""
    from cvtlab import equations
    from cvtlab.jobs import fixed_ratio, model_of, shift_curve
    from cvtlab.tuning.evaluate import quasi_static
    from cvtlab.tuning.knobs import KNOBS, tuned_setup, value_of

    if isinstance(setup, str):
        from cvtlab.examples import example

        setup = example(setup)
    model = model_of(setup)
    rr = setup.ratio_range
    steps: dict[int, list[str]] = {}
    mid = setup.radii_at_ratio(1.0) if rr.high_ratio <= 1.0 <= rr.low_ratio else None
    steps[1] = [f"low ratio {rr.low_ratio:.3f}: primary {2 * rr.low_primary_radius / INCH:.3f} "
                f"in, secondary {2 * rr.low_secondary_radius / INCH:.3f} in pitch diameter",
                (f"1:1 at {2 * mid[0] / INCH:.3f} in on both" if mid else
                 "no 1:1 inside the ratio range"),
                f"high ratio {rr.high_ratio:.3f}: primary {2 * rr.high_primary_radius / INCH:.3f}"
                f" in, secondary {2 * rr.high_secondary_radius / INCH:.3f} in"]
    engine = model.engine
    peak_torque = float(np.max(engine.torques))
    at = float(engine.speeds[int(np.argmax(engine.torques))])
    steps[2] = [f"peak torque {peak_torque / LBF_FT:.1f} lbf*ft at {at / RPM:.0f} rpm",
                f"peak power {engine.power_peak / 745.69987158227022:.1f} hp at "
                f"{engine.power_peak_speed / RPM:.0f} rpm; power band (>= 95 %) "
                f"{engine.power_band[0] / RPM:.0f}-{engine.power_band[1] / RPM:.0f} rpm"]
    steps[3] = []
    for name in ("low", "mid", "high"):
        try:
            run = fixed_ratio(setup, name, torque=torque, equilibrium_speed="153 rpm",
                              include_vehicle=False)
        except Exception as exc:  # noqa: BLE001 (a step that cannot run says why)
            steps[3].append(f"{name}: {exc}")
            continue
        s = run.summary
        steps[3].append(f"{name} (ratio {s['ratio']:.3f}): driver {s['final_driver_speed_rpm']:.1f}"
                        f" rpm, driven {s['final_driven_speed_rpm']:.2f} rpm, torque x "
                        f"{s['torque_multiplication']:.3f}")
    hp = equations.power(f"{engine.torque(engine.power_peak_speed):.6g} N*m",
                         f"{engine.power_peak_speed:.6g} rad/s")
    steps[4] = [f"eq 10 at the power peak: {engine.torque(engine.power_peak_speed) / LBF_FT:.1f}"
                f" lbf*ft x {engine.power_peak_speed / RPM:.0f} rpm = "
                f"{hp.to('hp').magnitude:.1f} hp"]
    curve = shift_curve(setup)
    cs = curve.summary
    held = cs.get("held_shift_speed_rpm")
    steps[5] = [f"engages at {cs['engagement_speed_rpm']:.0f} rpm, launches (belt slipping) at "
                f"{cs['launch_speed_rpm']:.0f} rpm, shifts out at "
                f"{(cs.get('shift_out_speed_rpm') or math.nan):.0f} rpm",
                f"holds {(held or math.nan):.0f} rpm across the shift against the "
                f"{cs['power_peak_speed_rpm']:.0f} rpm power peak "
                f"({(held or math.nan) - cs['power_peak_speed_rpm']:+.0f} rpm): "
                + ("on the peak" if held and abs(held - cs["power_peak_speed_rpm"]) < 100
                   else "the flyweights are the part to change (step 8)")]
    primary = setup.primary
    steps[6] = []
    if primary.spring_rate is not None:
        pretension = equations.spring_pretension(
            f"{primary.spring_rate:.8g} N/m", f"{primary.spring_free_length:.8g} m",
            f"{primary.spring_installed_length:.8g} m")
        steps[6].append(f"eq 15: {primary.spring_rate / (LBF / INCH):.0f} lbf/in x "
                        f"({primary.spring_free_length / INCH:.3f} - "
                        f"{primary.spring_installed_length / INCH:.3f} in) = "
                        f"{pretension.to('lbf').magnitude:.1f} lbf pretension")
    steps[6].append("eq 14 at engagement: belt force = flyweight force - spring force = 0 at "
                    f"{cs['engagement_speed_rpm']:.0f} rpm (the clutch just closes)")
    base = quasi_static(setup, {})
    for key, label in (("primary.spring_installed_length", "0.06 in of shims"),
                       ("primary.flyweight_mass", "1 g on each arm")):
        value = value_of(setup, key)
        if value is None:
            continue
        moved = quasi_static(setup, {key: np.array([value + KNOBS[key].tuner_step])})
        engage = moved["engagement_speed_rpm"][0] - base["engagement_speed_rpm"][0]
        shift = moved["held_shift_speed_rpm"][0] - base["held_shift_speed_rpm"][0]
        steps.setdefault(6 if key.endswith("length") else 8, []).append(
            f"{label}: engagement {engage:+.0f} rpm, held shift {shift:+.0f} rpm")
    radius = primary.arm_pivot_radius or primary.flyweight_radius_start or 0.05
    force = equations.centrifugal_force(f"{primary.flyweight_mass:.8g} kg", f"{radius:.8g} m",
                                        f"{engine.power_peak_speed:.8g} rad/s")
    total = primary.flyweight_mass * primary.flyweight_count
    inertia = equations.moment_of_inertia(1.0, f"{total:.8g} kg", f"{radius:.8g} m")
    steps[7] = [f"eq 4: {primary.flyweight_mass * 1e3:.1f} g at {radius / INCH:.2f} in "
                f"(the pivot radius) and {engine.power_peak_speed / RPM:.0f} rpm: "
                f"{force.to('lbf').magnitude:.0f} lbf of centrifugal force per weight",
                f"eq 12 (point masses, k = 1): the {primary.flyweight_count} weights add "
                f"{inertia.to('kg*m^2').magnitude:.2e} kg*m^2 to the primary"]
    steps.setdefault(8, []).insert(0, "a gram more on each arm: more flyweight force at "
                                      "every speed; what the model makes of it:")
    secondary = setup.secondary
    side = equations.secondary_side_force(
        f"{peak_torque:.8g} N*m", rr.low_ratio, f"{secondary.helix_radius:.8g} m",
        f"{math.degrees(secondary.helix_profile().angle(0.0)):.8g} deg")
    steps[9] = [f"eq 13 at peak torque in low: SF = {peak_torque / LBF_FT:.1f} lbf*ft x "
                f"{rr.low_ratio:.2f} / (2 x {secondary.helix_radius / INCH:.2f} in x tan "
                f"{math.degrees(secondary.helix_profile().angle(0.0)):.0f} deg) = "
                f"{side.to('lbf').magnitude:.0f} lbf"]
    angle = value_of(setup, "secondary.helix_angle")
    if angle is not None:
        steeper = shift_curve(tuned_setup(setup, {"secondary.helix_angle": angle
                                                  + 2 * math.pi / 180})).summary
        shift = (steeper.get("held_shift_speed_rpm") or math.nan) - (held or math.nan)
        top = steeper["top_vehicle_speed_mps"] - cs["top_vehicle_speed_mps"]
        steps[9].append(f"2 deg steeper helix: held shift {shift:+.0f} rpm, top speed "
                        f"{top:+.2f} m/s")
    shifting = curve["phase"] == "shift"
    if shifting.any():
        driven = float(np.mean(curve["ground_power_kw"][shifting]))
        driver = float(np.mean(curve["engine_power_kw"][shifting]))
        eta = equations.efficiency(f"{driven:.8g} kW", f"{driver:.8g} kW")
        steps[10] = [f"eq 16 across the shift: {driven:.1f} kW at the ground / {driver:.1f} kW "
                     f"from the engine = {eta.to('').magnitude:.1%} (driveline included)",
                     f"power-band share 0..top speed: {cs['power_band_share']:.0%}"]
    else:
        steps[10] = ["the curve never shifts: no efficiency across the shift"]
    columns = {"step": np.arange(1, 11), "title": np.array(TITLES, dtype=object),
               "text": np.array([" | ".join(steps.get(i, [])) for i in range(1, 11)],
                                dtype=object)}
    result = ProcedureResult(columns=columns, summary={"setup": setup.name,
                                                       "torque": str(torque)},
                             meta={"solver": "procedure", "setup": setup.name})
    result._steps = steps
    return result
