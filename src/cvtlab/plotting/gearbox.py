"""Gearbox plots: thesis Figures 11-12 (engine rpm vs vehicle speed of a stepped gearbox,
optionally against the CVT's shift curve) and engine rpm vs time. Columns only, no physics.
"""

from __future__ import annotations

import numpy as np

from cvtlab.constants import MPH, RPM
from cvtlab.plotting.output import check_path, new_figure, save_figure

_ORDINALS = {1: "1st", 2: "2nd", 3: "3rd"}


def _band(ax, summary):
    low, high = summary.get("power_band_low_rpm"), summary.get("power_band_high_rpm")
    if low and high:
        ax.axhspan(low, high, color="gold", alpha=0.25, label="power band (>= 95 % of peak)")
    peak = summary.get("power_peak_speed_rpm")
    if peak:
        ax.axhline(peak, color="darkorange", linestyle="--", linewidth=1.0,
                   label=f"power peak {peak:.0f} rpm")


def plot_gearbox(run, path=None, *, curve=None, title=None):
    """Engine speed (rpm) vs vehicle speed (mph) of a :class:`GearboxRun`, thesis Figure 11
    style (each gear line thin black, the run's path dashed, the power band shaded), with
    the CVT :class:`ShiftCurve` ``curve`` overlaid as in Figure 12 if given; engine speed
    vs time below. ``path`` ``*.png`` or ``*.html`` (with the summary table), atomic.
    """
    check_path(path)
    fig, (top, bottom) = new_figure(2, 1, size=(8, 8.5))
    s, meta = run.summary, run.meta
    v, w, t = run["vehicle_speed_mps"], run["engine_speed_rpm"], run["time_s"]
    v_max = max(v.max(), curve["vehicle_speed_mps"].max() if curve is not None else 0) * 1.05
    w_top = max(w.max(), s.get("power_band_high_rpm") or 0,
                curve["engine_speed_rpm"].max() if curve is not None else 0) * 1.12
    _band(top, s)
    radius = meta.get("wheel_radius_m")
    for i, reduction in enumerate(meta.get("overall_reductions", []) if radius else [], 1):
        speeds = np.array([0.0, v_max])
        rpm = reduction * speeds / radius / RPM
        top.plot(speeds / MPH, rpm, color="black", linewidth=0.8)
        end = min(1.0, w_top / rpm[-1] * 0.97)  # label where the line leaves the axes
        top.annotate(_ORDINALS.get(i, f"{i}th"), xy=(v_max * end / MPH, rpm[-1] * end),
                     xytext=(-4, 2), textcoords="offset points", ha="right", fontsize=8)
    top.plot(v / MPH, w, color="C0", linestyle="--", linewidth=1.8,
             label=f"{meta.get('gearbox', 'gearbox')} ({s.get('shifts', 0)} shifts)")
    if curve is not None:
        top.plot(curve["vehicle_speed_mps"] / MPH, curve["engine_speed_rpm"], color="C3",
                 linewidth=2.2, label="CVT shift curve")
    top.set_xlim(0, v_max / MPH)
    top.set_ylim(0, w_top)
    top.set_xlabel("vehicle speed (mph)")
    top.set_ylabel("engine speed (rpm)")
    top.set_title(title or f"gearbox vs {'CVT' if curve is not None else 'gear lines'}: "
                  f"{meta.get('setup', meta.get('gearbox', ''))}")
    top.grid(True, alpha=0.4)
    top.legend(loc="lower right", fontsize=8)
    _band(bottom, s)
    share = s.get("power_band_share")
    label = "engine speed" + (f" ({100 * share:.0f} % of the time in the power band)"
                              if share is not None else "")
    bottom.plot(t, w, color="C0", linewidth=1.2, label=label)
    for shift in meta.get("shift_times_s", []):
        bottom.axvline(shift, color="grey", linestyle=":", linewidth=0.8)
    bottom.set_xlim(0, t[-1])
    bottom.set_ylim(0, w_top)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("engine speed (rpm)")
    bottom.grid(True, alpha=0.4)
    bottom.legend(loc="lower right", fontsize=8)
    if path is not None:
        save_figure(fig, path, title=top.get_title(), summary=s)
    return fig
