"""Checks a tuner needs before buying a part: springs, over-rev, launch slip, the air.

:func:`checks` reads a setup's hardware and runs the quasi-static shift curve and a launch:

* **springs** (both clutches): length installed and at full shift, the solid (coil-bind)
  length and the margin to it, the sheave's travel at full shift against its stop, and the
  spring force installed and at full shift (thesis eq 15, F = k (l_free - l)); for the
  secondary also the torsion spring's torque, ``kappa (phi0 + twist(x))``. Full shift is
  the setup's high-ratio end (the belt stops the sheaves there; it may lie short of a
  sheave's own stop), the primary travel ``s`` and the secondary's ``x_s`` that the belt
  gives there;
* **over-rev**: engine speed at top speed on the shift curve against the governed speed
  and the power peak (:func:`cvtlab.shift_curve`);
* **launch slip**: the energy the belt turns into heat while it slips in a full-throttle
  launch from idle, the time integral of slip power ``T_belt (omega_engine - omega_belt)``
  (:func:`cvtlab.simulate` ``"launch"``, its ``slip_energy_j``);
* **air**: when the engine has an altitude or air temperature, the pressure, density and
  the share of rated power (:mod:`cvtlab.parts.air`).

``ok`` is True or False only where there is a hard limit and its number is known (coil bind,
given the solid length); the other rows are information (no published belt limit for slip
energy is used).

>>> import cvtlab
>>> found = cvtlab.checks(cvtlab.example("baja-gx9-ch440"), launch=False)
>>> round(found.summary["primary_spring_force_installed_lbf"], 1)  # 60 lbf/in x 1.125 in
67.5
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cvtlab.constants import INCH, LBF, RPM
from cvtlab.errors import CvtError
from cvtlab.results import Result

LBF_IN = LBF * INCH


@dataclass
class ChecksResult(Result):
    """The checks as rows (columns ``check``, ``label``, ``value``, ``unit``, ``ok``,
    ``note``) and as ``summary`` (``check -> value``, units in the keys)."""

    def failed(self) -> list[str]:
        """Keys of the checks whose hard limit is not met."""
        return [key for key, ok in zip(self.columns["check"], self.columns["ok"], strict=True)
                if ok is False]


def _spring_rows(setup, model) -> list[tuple]:
    from cvtlab.parts.helix import torsion_torque

    primary, secondary, cvt = setup.primary, setup.secondary, model.cvt
    s_full = cvt.high_travel
    x_full = float(cvt.at(cvt.secondary_travel, s_full))
    rows = []
    for side, part, travel, stop in (("primary", primary, s_full, primary.max_travel),
                                     ("secondary", secondary, x_full, secondary.max_travel)):
        installed = part.spring_installed_length
        full = installed - travel
        solid = part.spring_solid_length
        margin = None if solid is None else full - solid
        rows += [
            (f"{side}_spring_installed_length_mm", f"{side} spring installed", installed * 1e3,
             "mm", None, ""),
            (f"{side}_spring_length_full_shift_mm", f"{side} spring at full shift", full * 1e3,
             "mm", None, f"compressed by the {travel * 1e3:.2f} mm of sheave travel"),
            (f"{side}_spring_solid_length_mm", f"{side} spring solid length",
             None if solid is None else solid * 1e3, "mm", None,
             "" if solid is not None else f"not given: set {side}.spring_solid_length"),
            (f"{side}_coil_bind_margin_mm", f"{side} coil-bind margin at full shift",
             None if margin is None else margin * 1e3, "mm",
             None if margin is None else margin > 0.0, "length at full shift - solid length"),
            (f"{side}_travel_full_shift_mm", f"{side} sheave travel at full shift",
             travel * 1e3, "mm", None, ""),
            (f"{side}_travel_margin_mm", f"{side} travel left to the sheave stop",
             (stop - travel) * 1e3, "mm", None,
             f"stop at {stop * 1e3:.2f} mm; 0: the belt shifts it onto its stop"),
        ]
    forces = (("primary", float(primary.spring_force(0.0)), float(primary.spring_force(s_full))),
              ("secondary", secondary.spring_preload,
               secondary.spring_preload + secondary.spring_rate * x_full))
    for side, installed, full in forces:
        for where, force in (("installed", installed), ("full_shift", full)):
            label = f"{side} spring force, {where.replace('_', ' ')}"
            rows += [(f"{side}_spring_force_{where}_lbf", label, force / LBF, "lbf", None, ""),
                     (f"{side}_spring_force_{where}_n", label, force, "N", None, "")]
    torsion = {where: float(torsion_torque(x, helix=secondary.helix_profile(),
                                           helix_radius=secondary.helix_radius,
                                           torsion_rate=secondary.torsion_rate,
                                           torsion_preload=secondary.torsion_preload))
               for where, x in (("installed", 0.0), ("full_shift", x_full))}
    for where, torque in torsion.items():
        label = f"secondary torsion torque, {where.replace('_', ' ')}"
        rows += [(f"secondary_torsion_torque_{where}_lbf_in", label, torque / LBF_IN, "lbf*in",
                  None, "kappa (preload + helix twist)"),
                 (f"secondary_torsion_torque_{where}_n_m", label, torque, "N*m", None, "")]
    return rows


def _overrev_rows(setup, model) -> list[tuple]:
    from cvtlab.solvers.shift_curve import shift_curve

    summary = shift_curve(model).summary
    top = summary["top_speed_engine_rpm"]
    governed = setup.engine.top_speed / RPM
    over = top - governed
    # where the governor starts to cut torque: the governed speed (a limiter's droop above
    # it), or the bottom of a proportional governor's band
    start = governed - (setup.engine.governor_band or 0.0) / RPM
    where = (f"on the governor at top speed ({top - start:.0f} rpm past {start:.0f} rpm, where "
             "it starts to cut torque): top speed is governor-limited" if top > start else
             f"{start - top:.0f} rpm below where the governor starts ({start:.0f} rpm)")
    return [
        ("top_speed_engine_rpm", "engine speed at top speed", top, "rpm", None,
         f"at {summary['top_vehicle_speed_mps']:.2f} m/s, ratio "
         f"{summary['ratio_at_top_speed']:.3f}"),
        ("governed_speed_rpm", "governed speed", governed, "rpm", None, ""),
        ("max_engine_speed_rpm", "end of the governor's droop", setup.engine.max_speed / RPM,
         "rpm", None, ""),
        ("overrev_past_governor_rpm", "over-rev past the governed speed", over, "rpm", None,
         where),
        ("overrev_past_power_peak_rpm", "over-rev past the power peak",
         summary["overrev_at_top_speed_rpm"], "rpm", None,
         f"power peak at {summary['power_peak_speed_rpm']:.0f} rpm"),
    ]


def _launch_rows(model, duration) -> list[tuple]:
    from cvtlab.experiments import named_experiment
    from cvtlab.solvers.simulate import simulate

    try:
        run = simulate(model, named_experiment("launch", duration=duration))
    except CvtError as exc:
        return [("launch_slip_energy_j", "belt slip energy per launch", None, "J", False,
                 f"the launch did not run: {exc}")]
    s = run.summary
    energy = s["slip_energy_j"]
    note = f"full-throttle launch from idle, {s['final_time_s']:.0f} s"
    return [
        ("launch_slip_energy_j", "belt slip energy per launch", energy, "J", None, note),
        ("launch_slip_energy_kj", "belt slip energy per launch", energy / 1e3, "kJ", None, ""),
        ("launch_max_slip_speed_mps", "largest belt slip speed", s["max_slip_speed_mps"],
         "m/s", None, ""),
        ("launch_lock_up_time_s", "belt locks after", s["lock_up_time_s"], "s", None, ""),
    ]


def _air_rows(engine) -> list[tuple]:
    from cvtlab.parts import air

    if not engine.corrected_for_air:
        return []
    altitude = engine.altitude or 0.0
    pressure, temperature = air.isa_pressure(altitude), engine.air_temperature_used
    return [
        ("air_pressure_kpa", "air pressure (standard atmosphere)", pressure / 1e3, "kPa",
         None, f"at {altitude:.0f} m"),
        ("air_temperature_degc", "air temperature", temperature - 273.15, "degC", None,
         "" if engine.air_temperature is not None else "standard atmosphere"),
        ("air_density_kg_m3", "air density", air.air_density(pressure, temperature), "kg/m^3",
         None, "dry air; vehicle.air_density for the aero drag is set separately"),
        ("engine_power_share", "share of rated power", engine.air_correction, "", None,
         f"{engine.cycle}, {engine.aspiration} (docs/altitude.md)"),
    ]


def checks(setup, *, launch: bool = True, launch_duration="30 s") -> ChecksResult:
    """The checks of ``setup`` before buying (module docstring).

    Parameters
    ----------
    setup : Setup or Model
    launch : bool
        Run the launch for its slip energy (a time-domain run, ~0.1-0.7 s).
    launch_duration : float or str
        Length of that launch (the slip ends when the belt locks, within ~1-2 s).

    Returns
    -------
    ChecksResult
    """
    from cvtlab.jobs import model_of

    model = model_of(setup)
    setup = model.setup
    rows = _spring_rows(setup, model) + _overrev_rows(setup, model) + _air_rows(setup.engine)
    if launch:
        rows += _launch_rows(model, launch_duration)
    names = ("check", "label", "value", "unit", "ok", "note")
    arrays = {name: np.array([row[i] for row in rows], dtype=object)
              for i, name in enumerate(names)}
    summary = {row[0]: row[2] for row in rows}
    return ChecksResult(arrays, summary, {"setup": setup.name, "launch": launch})


__all__ = ["ChecksResult", "checks"]
