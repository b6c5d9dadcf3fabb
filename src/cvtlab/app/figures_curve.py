"""Plotly figures of the quasi-static results: the shift curve (thesis Figures 3 and 13 style,
the same phases and colours as :mod:`cvtlab.plotting.shift_curve`) and the clutch force map.
They read result columns only: no physics, no solver here.
"""

from __future__ import annotations

import numpy as np

from cvtlab.constants import MPH, RPM
from cvtlab.plotting.shift_curve import OVERLAY_COLORS, PHASE_COLORS

LAYOUT = dict(template="plotly_white", margin=dict(l=60, r=20, t=50, b=50),
              legend=dict(orientation="h", yanchor="top", y=-0.18, x=0), height=460)


def placeholder_figure(text: str):
    """An empty figure that says what to do to fill it."""
    import plotly.graph_objects as go

    figure = go.Figure()
    figure.add_annotation(text=text, showarrow=False, font=dict(size=16, color="#666"),
                          xref="paper", yref="paper", x=0.5, y=0.5)
    figure.update_layout(template="plotly_white", height=220, xaxis=dict(visible=False),
                         yaxis=dict(visible=False), margin=dict(l=20, r=20, t=20, b=20))
    return figure


def _ratio_line(figure, curve, ratio, label, v_max):
    wheel_radius, reduction = curve.meta.get("wheel_radius_m"), curve.meta.get("reduction")
    if not (ratio and wheel_radius and reduction):
        return
    v = np.array([0.0, v_max])
    rpm = ratio * v * reduction / wheel_radius / RPM
    figure.add_scatter(x=v / MPH, y=rpm, mode="lines", line=dict(color="black", width=1),
                       name=label, hoverinfo="skip", showlegend=False)
    figure.add_annotation(x=v_max / MPH, y=rpm[-1], text=label, showarrow=False,
                          xanchor="right", yanchor="bottom", font=dict(size=10))


def shift_curve_figure(curve, *, overlays=(), labels=(), title=None):
    """Engine rpm vs vehicle speed (mph): power band, ratio lines, each phase in its colour,
    the held shift speed, and ``overlays`` (other curves) dashed.

    Parameters
    ----------
    curve : ShiftCurve
    overlays : sequence of ShiftCurve
    labels : sequence of str
        One per overlay.
    title : str, optional

    Returns
    -------
    plotly.graph_objects.Figure
    """
    import plotly.graph_objects as go

    s = curve.summary
    figure = go.Figure()
    speeds = [curve["vehicle_speed_mps"].max()] + [o["vehicle_speed_mps"].max() for o in overlays]
    v_max = float(max(speeds)) * 1.05
    if s.get("power_band_low_rpm"):
        figure.add_hrect(y0=s["power_band_low_rpm"], y1=s["power_band_high_rpm"],
                         fillcolor="gold", opacity=0.25, line_width=0, layer="below")
        figure.add_hline(y=s["power_peak_speed_rpm"], line=dict(color="darkorange", dash="dash",
                                                                width=1),
                         annotation_text=f"power peak {s['power_peak_speed_rpm']:.0f} rpm",
                         annotation_position="top left", annotation_font_size=10)
    _ratio_line(figure, curve, curve.meta.get("ratio_low"), "low ratio", v_max)
    _ratio_line(figure, curve, curve.meta.get("ratio_high"), "high ratio", v_max)
    v, w, phase = curve["vehicle_speed_mps"] / MPH, curve["engine_speed_rpm"], curve["phase"]
    starts = np.flatnonzero(np.r_[True, phase[1:] != phase[:-1]])
    ends = np.r_[starts[1:], len(v)]
    shown = set()
    for lo, hi in zip(starts, ends, strict=True):
        name = str(phase[lo])
        stop = min(hi + 1, len(v))  # joined to the next point: one continuous line
        figure.add_scatter(x=v[lo:stop], y=w[lo:stop], mode="lines", name=name,
                           legendgroup=name, showlegend=name not in shown,
                           line=dict(color=PHASE_COLORS.get(name, "black"), width=3),
                           hovertemplate="%{x:.1f} mph, %{y:.0f} rpm<extra>" + name + "</extra>")
        shown.add(name)
    for k, other in enumerate(overlays):
        label = labels[k] if k < len(labels) else other.meta.get("setup", f"curve {k + 2}")
        figure.add_scatter(x=other["vehicle_speed_mps"] / MPH, y=other["engine_speed_rpm"],
                           mode="lines", name=label,
                           line=dict(color=OVERLAY_COLORS[k % len(OVERLAY_COLORS)], width=2,
                                     dash="dash"))
    held = s.get("held_shift_speed_rpm")
    shifting = phase == "shift"
    if held and shifting.any():
        figure.add_scatter(x=[v[shifting].min(), v[shifting].max()], y=[held, held],
                           mode="lines", line=dict(color=PHASE_COLORS["shift"], dash="dot",
                                                   width=1), showlegend=False, hoverinfo="skip")
        figure.add_annotation(x=0.5 * (v[shifting].min() + v[shifting].max()), y=held,
                              text=f"held shift {held:.0f} rpm", yshift=12, showarrow=False,
                              font=dict(color=PHASE_COLORS["shift"], size=11),
                              bgcolor="rgba(255,255,255,0.8)")
    top = max(float(w.max()), s.get("power_band_high_rpm") or 0.0) * 1.15
    figure.update_layout(**LAYOUT, title=title or f"shift curve: {curve.meta.get('setup', '')}")
    figure.update_xaxes(title="vehicle speed (mph)", range=[0, v_max / MPH])
    figure.update_yaxes(title="engine speed (rpm)", range=[0, top])
    return figure


def force_map_figure(force_map, *, title=None):
    """Primary available clamp (solid) vs the clamp the belt needs (dashed) across the sheave
    travel, one colour per engine speed; where they cross, the clutch sits at that rpm."""
    import plotly.graph_objects as go
    from plotly.colors import qualitative

    figure = go.Figure()
    travel = force_map["primary_travel_mm"]
    for k, rpm in enumerate(force_map.meta["engine_speeds_rpm"]):
        color = qualitative.Plotly[k % len(qualitative.Plotly)]
        figure.add_scatter(x=travel, y=force_map[f"available_{rpm:.0f}rpm_n"], mode="lines",
                           name=f"{rpm:.0f} rpm available", legendgroup=str(k),
                           line=dict(color=color))
        figure.add_scatter(x=travel, y=force_map[f"required_{rpm:.0f}rpm_n"], mode="lines",
                           name=f"{rpm:.0f} rpm needed", legendgroup=str(k),
                           line=dict(color=color, dash="dash"))
    figure.add_hline(y=0, line=dict(color="black", width=1))
    figure.update_layout(**LAYOUT, title=title or "clutch force map: solid = flyweights - "
                                                  "spring, dashed = belt needs")
    figure.update_xaxes(title="primary sheave travel (mm)")
    figure.update_yaxes(title="primary clamp force (N)")
    return figure


def compare_runs_figure(runs, labels):
    """Engine rpm and vehicle speed against time of several simulations (A solid, B dashed).

    Returns
    -------
    plotly.graph_objects.Figure
    """
    from plotly.subplots import make_subplots

    figure = make_subplots(rows=1, cols=2, subplot_titles=("engine rpm vs time",
                                                           "vehicle speed vs time"))
    for k, (run, label) in enumerate(zip(runs, labels, strict=True)):
        dash = "solid" if k == 0 else "dash"
        color = "#1f77b4" if k == 0 else OVERLAY_COLORS[(k - 1) % len(OVERLAY_COLORS)]
        figure.add_scatter(x=run["time_s"], y=run["engine_speed_rpm"], mode="lines",
                           name=f"{label}: engine", line=dict(color=color, dash=dash),
                           row=1, col=1)
        figure.add_scatter(x=run["time_s"], y=run["vehicle_speed_mps"] / MPH, mode="lines",
                           name=f"{label}: speed", line=dict(color=color, dash=dash),
                           row=1, col=2)
    figure.update_layout(**{**LAYOUT, "height": 420}, title="launch, A against B")
    figure.update_xaxes(title="time (s)")
    figure.update_yaxes(title="engine speed (rpm)", row=1, col=1)
    figure.update_yaxes(title="vehicle speed (mph)", row=1, col=2)
    return figure


__all__ = ["LAYOUT", "compare_runs_figure", "force_map_figure", "placeholder_figure",
           "shift_curve_figure"]
