"""What a tuner reads in a result summary: values as text in their units, grouped rows
with labels.

Shared by the terminal (:mod:`cvtlab.cli.display`), the web app and the tune sheet: each
value in the unit its key names (speeds as m/s and mph, energies in kJ, ratios as
``n : 1``), and nothing (None) for what was not reached instead of ``None`` printed.
"""

from __future__ import annotations

import math

from cvtlab.constants import FOOT, MPH
from cvtlab.metrics import ratio_bin_keys

#: One mechanical horsepower in kW.
HP_KW = 0.745699872


def _speed(value):
    return f"{value:.2f} m/s ({value / MPH:.1f} mph)"


def format_value(key: str, value) -> str | None:
    """A summary value as text in the unit its key names; None when there is nothing.

    Examples
    --------
    >>> format_value("held_shift_speed_rpm", 2979.4), format_value("top_vehicle_speed_mps", 17.2)
    ('2979 rpm', '17.20 m/s (38.5 mph)')
    """
    if value is None or isinstance(value, bool) and not value and key != "target_reached":
        return None
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, str):
        return value
    if isinstance(value, tuple | list):
        return None
    if not math.isfinite(value):
        return None
    if key.endswith("_mps"):
        return _speed(value)
    if key.endswith("_mph"):
        return f"{value:.1f} mph"
    if key.endswith("_rpm"):
        return f"{value:.0f} rpm"
    if key.endswith("_s"):
        return f"{value:.3f} s" if value < 10 else f"{value:.2f} s"
    if key.endswith("_m"):
        return f"{value:.1f} m ({value / FOOT:.0f} ft)"
    if key.endswith("_j"):
        return f"{value / 1e3:.2f} kJ"
    if key.endswith("_kw"):
        return f"{value:.2f} kW ({value / HP_KW:.2f} hp)"
    if key.endswith("_kg_m2"):
        return f"{value:.4g} kg*m^2"
    if key.endswith("_rad"):
        return f"{math.degrees(value):.2f} deg"
    if "ratio" in key:
        return f"{value:.3f} : 1"
    if key.endswith("share") or "_share_" in key:
        return f"{value * 100:.0f} %"
    if key.endswith("residual"):
        return f"{value:.1e}"
    if key.endswith("points"):
        return f"{int(value)}"
    return f"{value:.4g}"


def _group(title, *rows):
    return title, rows


SIMULATION_GROUPS = (
    _group("launch", ("engagement_speed_rpm", "engine when the vehicle starts"),
           ("vehicle_start_time_s", "vehicle starts at"),
           ("launch_speed_rpm", "launch speed (wheels turn)"),
           ("lock_up_time_s", "belt locks at"), ("max_slip_speed_mps", "largest belt slip"),
           ("slip_energy_j", "slip energy")),
    _group("shift", ("shift_out_time_s", "shift-out at"),
           ("held_shift_speed_rpm", "held shift speed"),
           ("held_shift_spread_rpm", "spread (90th - 10th percentile)"),
           ("held_shift_on_governor_s", "time on the governor in the shift"),
           ("shift_end_time_s", "reaches the top ratio at")),
    _group("performance", ("time_to_5_mps_s", "0 - 5 m/s (11 mph)"),
           ("time_to_10_mps_s", "0 - 10 m/s (22 mph)"),
           ("time_to_15_mps_s", "0 - 15 m/s (34 mph)"),
           ("distance_at_1_s_m", "distance at 1 s"), ("distance_at_2_s_m", "distance at 2 s"),
           ("distance_at_5_s_m", "distance at 5 s"), ("distance_at_10_s_m", "distance at 10 s"),
           ("drag_distance_m", "drag distance"), ("elapsed_time_s", "elapsed time"),
           ("trap_speed_mps", "trap speed"), ("target_reached", "target reached"),
           ("max_vehicle_speed_mps", "top speed reached"),
           ("max_engine_speed_rpm", "highest engine speed")),
    _group("load step", ("step_time_s", "step at"),
           ("ratio_before_step", "ratio before"), ("ratio_after_step", "ratio at the end"),
           ("backshift", "backshift (ratio change)"),
           ("engine_speed_before_step_rpm", "engine before"),
           ("engine_speed_after_step_rpm", "engine at the end"),
           ("min_vehicle_speed_after_step_mps", "slowest after the step")),
    _group("cruise", ("cruise_speed_mps", "target"), ("cruise_speed_error_mps", "mean error"),
           ("cruise_throttle", "throttle"), ("cruise_engine_speed_rpm", "engine"),
           ("cruise_cvt_ratio", "ratio")),
    _group("end of the run", ("final_time_s", "time"),
           ("final_vehicle_speed_mps", "vehicle speed"),
           ("final_engine_speed_rpm", "engine speed"), ("final_cvt_ratio", "ratio"),
           ("final_distance_m", "distance")),
    _group("shift shape (engine rpm by CVT ratio, as logged runs are read)",
           ("held_shift_1_3_speed_rpm", "held over ratio 1 to 3"),
           ("time_to_300_wheel_rpm_from_move_s", "wheels 20 -> 300 rpm in"),
           *((key, f"ratio {key.split('_')[2]} to {key.split('_')[3]}")
             for key in ratio_bin_keys())),
    _group("check", ("energy_balance_residual", "energy balance residual (relative)")),
)

SHIFT_CURVE_GROUPS = (
    _group("engagement", ("engagement_speed_rpm", "clutch engages"),
           ("launch_speed_rpm", "launch (belt slipping)"),
           ("lock_up_vehicle_speed_mps", "belt holds from")),
    _group("shift", ("shift_out_speed_rpm", "shift-out"),
           ("shift_out_vehicle_speed_mps", "shift-out at"),
           ("held_shift_speed_rpm", "held shift speed"),
           ("held_shift_spread_rpm", "spread (90th - 10th percentile)"),
           ("held_shift_on_governor_s", "time on the governor in the shift"),
           ("shift_end_vehicle_speed_mps", "top ratio from")),
    _group("top speed", ("top_vehicle_speed_mps", "top speed"),
           ("top_speed_engine_rpm", "engine there"), ("ratio_at_top_speed", "ratio there"),
           ("overrev_at_top_speed_rpm", "above the power peak")),
    _group("power band", ("power_peak_speed_rpm", "power peak"),
           ("power_band_low_rpm", "band from (95 % of peak)"),
           ("power_band_high_rpm", "band to"),
           ("power_band_share", "share of the run in the band")),
    _group("belt", ("min_slip_margin", "smallest slip margin (1 = no load, 0 = slip)"),
           ("secondary_slip_points", "points where the secondary slips")),
    _group("check", ("max_force_residual", "largest force-balance residual (relative)")),
)

FIXED_RATIO_GROUPS = (
    _group("equilibrium", ("ratio", "ratio"),
           ("equilibrium_driver_speed_rpm", "driver (engine) speed"),
           ("equilibrium_driven_speed_rpm", "driven speed"),
           ("torque_multiplication", "torque multiplication")),
    _group("spin-up", ("time_constant_s", "time constant (63 % of the way)"),
           ("linearised_time_constant_s", "linearised at equilibrium"),
           ("final_driver_speed_rpm", "driver speed at the end"),
           ("effective_inertia_kg_m2", "inertia at the driver")),
    _group("check", ("energy_balance_residual", "energy balance residual (relative)")),
)


GEARBOX_GROUPS = (
    _group("speeds", ("common_top_speed_mps", "top speed both reach"),
           ("gearbox_time_to_common_speed_s", "gearbox reaches it at"),
           ("locked_from_speed_mps", "both drives locked from")),
    _group("gearbox", ("gearbox_launch_speed_rpm", "launch clutch holds the engine at"),
           ("gearbox_shift_speed_rpm", "upshifts at"),
           ("gearbox_time_to_10_mps_s", "0 - 10 m/s (22 mph)")),
    _group("engine in its power band, share of the speed range",
           ("power_band_low_rpm", "band from (95 % of peak)"), ("power_band_high_rpm", "band to"),
           ("cvt_power_band_share", "CVT"), ("gearbox_power_band_share", "gearbox"),
           ("cvt_power_band_share_locked", "CVT, once locked"),
           ("gearbox_power_band_share_locked", "gearbox, once locked"),
           ("gearbox_power_band_share_time", "gearbox, share of the run's time")),
    _group("mean power at the ground over the speed range",
           ("cvt_mean_ground_power_kw", "CVT (quasi-static)"),
           ("gearbox_mean_ground_power_kw", "gearbox (steady)"),
           ("gearbox_mean_wheel_power_dynamic_kw", "gearbox (in the run)"),
           ("cvt_mean_ground_power_locked_kw", "CVT, once locked"),
           ("gearbox_mean_ground_power_locked_kw", "gearbox, once locked")),
)


def label_of(key: str) -> str:
    """The row label of a summary key in the groups above (the key itself if none)."""
    for groups in (SHIFT_CURVE_GROUPS, SIMULATION_GROUPS):
        for _, rows in groups:
            for row_key, label in rows:
                if row_key == key:
                    return label
    return key


def format_cell(key: str, value) -> str:
    """A summary value as text in its unit, ``-`` when there is none (a table cell)."""
    text = format_value(key, value)
    return "-" if text is None else text
