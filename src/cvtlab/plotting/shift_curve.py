"""Shift-curve plots: the thesis's engine-rpm-vs-speed figure, the clutch force map, and
belt tension / slip margin vs speed. They read result columns only; no physics here.
"""

from __future__ import annotations

import numpy as np

from cvtlab.constants import MPH, RPM
from cvtlab.plotting.output import check_path, new_figure, save_figure

PHASE_COLORS = {"free": "#7f7f7f", "slip": "#d62728", "low": "#1f77b4", "shift": "#2ca02c",
                "overdrive": "#9467bd", "governor": "#8c564b"}
#: Colours of overlaid curves: none of them is a phase's colour.
OVERLAY_COLORS = ("#17becf", "#e377c2", "#000000", "#bcbd22", "#a05195", "#ff7f0e")


def _ratio_line(ax, curve, ratio, label, v_max):
    meta = curve.meta
    factor = meta.get("wheel_radius_m"), meta.get("reduction")
    if None in factor:
        return
    wheel_radius, reduction = factor
    v = np.array([0.0, v_max])
    rpm = ratio * v * reduction / wheel_radius / RPM
    ax.plot(v / MPH, rpm, color="black", linewidth=1.0)
    ax.annotate(label, xy=(v_max / MPH, rpm[-1]), xytext=(-6, 4), textcoords="offset points",
                ha="right", fontsize=8)


def plot_shift_curve(curve, path=None, *, overlays=(), labels=(), title=None, ax=None):
    """Engine speed (rpm) vs vehicle speed (mph), thesis Figures 3 and 13 style.

    Low and high ratio lines, the power band shaded, the power peak dashed, each phase
    of the curve in its own colour; ``overlays`` are further :class:`ShiftCurve` or
    gearbox results (any result with ``vehicle_speed_mps`` and ``engine_speed_rpm``)
    drawn dashed, named by ``labels``.
    """
    check_path(path)
    fig, ax = new_figure() if ax is None else (ax.figure, ax)
    s = curve.summary
    v_max = max([curve["vehicle_speed_mps"].max()] + [o["vehicle_speed_mps"].max()
                                                      for o in overlays]) * 1.05
    if s.get("power_band_low_rpm"):
        ax.axhspan(s["power_band_low_rpm"], s["power_band_high_rpm"], color="gold", alpha=0.25,
                   label="power band (>= 95 % of peak)")
        ax.axhline(s["power_peak_speed_rpm"], color="darkorange", linestyle="--",
                   linewidth=1.0, label=f"power peak {s['power_peak_speed_rpm']:.0f} rpm")
    _ratio_line(ax, curve, curve.meta.get("ratio_low", 0), "low ratio", v_max)
    _ratio_line(ax, curve, curve.meta.get("ratio_high", 0), "high ratio", v_max)
    v, w, phase = curve["vehicle_speed_mps"] / MPH, curve["engine_speed_rpm"], curve["phase"]
    starts = np.flatnonzero(np.r_[True, phase[1:] != phase[:-1]])
    ends = np.r_[starts[1:], len(v)]
    labelled = set()
    for lo, hi in zip(starts, ends, strict=True):
        name = str(phase[lo])
        # each run of one phase, joined to the next point so the line is continuous
        ax.plot(v[lo:min(hi + 1, len(v))], w[lo:min(hi + 1, len(v))],
                color=PHASE_COLORS.get(name, "black"), linewidth=2.5,
                label=None if name in labelled else name)
        labelled.add(name)
    for k, (other, label) in enumerate(zip(overlays, list(labels) + [None] * len(overlays),
                                           strict=False)):
        ax.plot(other["vehicle_speed_mps"] / MPH, other["engine_speed_rpm"], linestyle="--",
                linewidth=1.5, color=OVERLAY_COLORS[k % len(OVERLAY_COLORS)],
                label=label or other.meta.get("setup", "other"))
    held = s.get("held_shift_speed_rpm")
    shifting = phase == "shift"
    if held and shifting.any():
        # the label sits above the middle of the shift, clear of the ratio lines
        middle = 0.5 * (v[shifting].min() + v[shifting].max())
        ax.hlines(held, v[shifting].min(), v[shifting].max(), color=PHASE_COLORS["shift"],
                  linewidth=0.8, linestyle=":")
        ax.annotate(f"held shift {held:.0f} rpm", xy=(middle, held), xytext=(0, 10),
                    textcoords="offset points", ha="center", fontsize=8,
                    color=PHASE_COLORS["shift"],
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none",
                          "alpha": 0.8})
    ax.set_xlim(0, v_max / MPH)
    ax.set_ylim(0, max(w.max(), s.get("power_band_high_rpm") or 0) * 1.15)
    ax.set_xlabel("vehicle speed (mph)")
    ax.set_ylabel("engine speed (rpm)")
    ax.set_title(title or f"shift curve: {curve.meta.get('setup', '')}")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="lower right", fontsize=8)
    if path is not None:
        save_figure(fig, path, title=ax.get_title(), summary=s)
    return fig


def plot_force_map(force_map, path=None, *, title=None):
    """Primary available clamp vs the clamp the belt needs, across travel, at several rpm.

    Where an rpm's available line crosses its required line the sheaves balance: that
    travel is where the clutch sits at that engine speed.
    """
    check_path(path)
    fig, ax = new_figure()
    travel = force_map["primary_travel_mm"]
    speeds = force_map.meta["engine_speeds_rpm"]
    colors = [f"C{i}" for i in range(len(speeds))]
    for rpm, color in zip(speeds, colors, strict=True):
        ax.plot(travel, force_map[f"available_{rpm:.0f}rpm_n"], color=color,
                label=f"{rpm:.0f} rpm available")
        ax.plot(travel, force_map[f"required_{rpm:.0f}rpm_n"], color=color, linestyle="--")
    ax2 = ax.secondary_xaxis("top", functions=(
        lambda x: np.interp(x, travel, force_map["cvt_ratio"]),
        lambda r: np.interp(r, force_map["cvt_ratio"][::-1], travel[::-1])))
    ax2.set_xlabel("ratio")
    ax.axhline(0, color="black", linewidth=0.6)
    ax.set_xlabel("primary sheave travel (mm)")
    ax.set_ylabel("primary clamp force (N)")
    ax.set_title(title or "clutch force map: solid = flyweights - spring, dashed = belt needs")
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize=8)
    if path is not None:
        save_figure(fig, path, title=ax.get_title(), summary=force_map.summary)
    return fig


def plot_belt(curve, path=None, *, title=None):
    """Belt tensions and slip margin vs vehicle speed."""
    check_path(path)
    fig, (top, bottom) = new_figure(2, 1, size=(8, 6.5))
    bottom.sharex(top)  # one speed axis for both panels
    v = curve["vehicle_speed_mps"] / MPH
    top.set_xlim(0, float(v.max()) * 1.02)
    top.plot(v, curve["tight_tension_n"], label="tight span T1")
    top.plot(v, curve["slack_tension_n"], label="slack span T2")
    top.plot(v, curve["centrifugal_tension_n"], label="centrifugal m' v^2", linestyle=":")
    top.plot(v, curve["secondary_clamp_n"], label="secondary clamp", linestyle="--")
    top.set_ylabel("force (N)")
    top.legend(fontsize=8)
    top.grid(True, alpha=0.4)
    bottom.plot(v, curve["slip_margin"], color="C3")
    bottom.axhline(0, color="black", linewidth=0.8)
    bottom.set_ylabel("slip margin (1 - active arc / wrap)")
    bottom.set_xlabel("vehicle speed (mph)")
    bottom.grid(True, alpha=0.4)
    top.set_title(title or f"belt: {curve.meta.get('setup', '')}")
    if path is not None:
        save_figure(fig, path, title=top.get_title(), summary=curve.summary)
    return fig
