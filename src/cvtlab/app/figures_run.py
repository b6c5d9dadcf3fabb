"""Plotly figures of runs in time: the 2x2 of :func:`cvtlab.plotting.simulate.plot_simulation`
with a playback (markers that move along every panel as time runs), the two pulleys and the
belt at each moment of the playback, and logged runs against the model.

The playback is plotly's own animation (frames, a play button and a time slider), so it runs
in the browser without calling the server. Only result columns and the setup's belt geometry
(:meth:`cvtlab.setup.Setup.radii_at_ratio`) are read: no solver here.
"""

from __future__ import annotations

import math

import numpy as np

from cvtlab.app.figures_curve import LAYOUT
from cvtlab.constants import MPH, RPM
from cvtlab.metrics import RATIO_FLOOR_RPM
from cvtlab.plotting.simulate import OVERLAY_PAIRS

#: Moments in a playback.
PLAYBACK_FRAMES = 60


def _frame_indices(time, count: int = PLAYBACK_FRAMES) -> np.ndarray:
    return np.unique(np.searchsorted(time, np.linspace(time[0], time[-1], count)).clip(
        0, len(time) - 1))


def _playback_controls(indices, time, duration_ms: int = 80):
    steps = [dict(method="animate", label=f"{time[i]:.1f}",
                  args=[[f"t{k}"], dict(mode="immediate", frame=dict(duration=0, redraw=False),
                                        transition=dict(duration=0))])
             for k, i in enumerate(indices)]
    play = dict(label="▶ play", method="animate",
                args=[None, dict(frame=dict(duration=duration_ms, redraw=False),
                                 transition=dict(duration=0), fromcurrent=True)])
    pause = dict(label="❚❚ pause", method="animate",
                 args=[[None], dict(mode="immediate", frame=dict(duration=0, redraw=False))])
    return (dict(updatemenus=[dict(type="buttons", buttons=[play, pause], direction="left",
                                   x=0.0, y=-0.09, xanchor="left", yanchor="top",
                                   showactive=False)],
                 sliders=[dict(active=0, steps=steps, x=0.16, y=-0.05, len=0.84,
                               currentvalue=dict(prefix="t = ", suffix=" s"), pad=dict(t=30))]))


def _log_speed_ratio(run, meta):
    """Speed (m/s) and ratio of a logged run from its wheel speed and the run's gearing."""
    columns = getattr(run, "columns", run)
    engine = np.asarray(columns["engine_speed_rpm"], float)
    wheel = np.asarray(columns["wheel_speed_rpm"], float)
    speed = columns.get("vehicle_speed_mps") if "vehicle_speed_mps" in columns else None
    if speed is None and meta.get("wheel_radius_m"):
        speed = wheel * RPM * meta["wheel_radius_m"]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = (np.where(wheel >= RATIO_FLOOR_RPM, engine / (wheel * meta["reduction"]), np.nan)
                 if meta.get("reduction") else None)
    return speed, ratio


def simulation_figure(result, *, shift_curve=None, overlays=(), labels=(), title=None):
    """The 2x2 run figure with a playback: rpm vs time (engine dotted blue, secondary solid
    red, wheel dashed), speed and distance, ratio and sheave travel, and the path over the
    quasi-static curve; ``overlays`` are logged runs or other simulations.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    meta, summary = result.meta, result.summary
    time = result["time_s"]
    figure = make_subplots(rows=2, cols=2, vertical_spacing=0.14, horizontal_spacing=0.16,
                           specs=[[{}, {"secondary_y": True}], [{"secondary_y": True}, {}]],
                           subplot_titles=("RPM vs time", "speed and distance", "ratio vs time",
                                           "engine rpm vs speed over the shift curve"))
    engine, speed = result["engine_speed_rpm"], result["vehicle_speed_mps"]
    add = figure.add_scatter
    add(x=time, y=engine, name="engine / primary", line=dict(color="blue", dash="dot", width=2),
        row=1, col=1)
    add(x=time, y=result["secondary_speed_rpm"], name="secondary", line=dict(color="red"),
        row=1, col=1)
    add(x=time, y=result["wheel_speed_rpm"], name="wheel",
        line=dict(color="darkred", dash="dash", width=1), row=1, col=1)
    held = summary.get("held_shift_speed_rpm")
    if held:
        figure.add_hline(y=held, line=dict(color="gray", dash="dash", width=1), row=1, col=1,
                         annotation_text=f"held shift {held:.0f} rpm",
                         annotation_position="bottom right", annotation_font_size=10)
    add(x=time, y=speed, name="speed (m/s)", line=dict(color="#1f77b4"), row=1, col=2)
    add(x=time, y=result["distance_m"], name="distance (m)",
        line=dict(color="#2ca02c", dash="dash"), row=1, col=2, secondary_y=True)
    add(x=time, y=result["cvt_ratio"], name="CVT ratio", line=dict(color="#9467bd"),
        row=2, col=1)
    add(x=time, y=result["sheave_travel_mm"], name="primary sheave travel (mm)",
        line=dict(color="gray", dash="dot"), row=2, col=1, secondary_y=True)
    if shift_curve is not None:
        add(x=shift_curve["vehicle_speed_mps"] / MPH, y=shift_curve["engine_speed_rpm"],
            name="quasi-static (accelerate)", line=dict(color="black", width=4), opacity=0.35,
            row=2, col=2)
    add(x=speed / MPH, y=engine, name="this run", line=dict(color="blue", dash="dot"),
        row=2, col=2)
    for k, run in enumerate(overlays):
        label = labels[k] if k < len(labels) else f"run {k + 2}"
        color, wheel_color = OVERLAY_PAIRS[k % len(OVERLAY_PAIRS)]
        t_o, engine_o = run["time_s"], run["engine_speed_rpm"]
        speed_o, ratio_o = _log_speed_ratio(run, meta)
        add(x=t_o, y=engine_o, name=f"{label}: engine", line=dict(color=color, width=1),
            row=1, col=1)
        add(x=t_o, y=run["wheel_speed_rpm"], name=f"{label}: wheel",
            line=dict(color=wheel_color, width=1, dash="dash"), row=1, col=1)
        if speed_o is not None:
            add(x=t_o, y=speed_o, name=f"{label}: speed", line=dict(color=color, width=1),
                row=1, col=2)
            add(x=np.asarray(speed_o) / MPH, y=engine_o, name=f"{label}: path",
                line=dict(color=color, width=1), row=2, col=2)
        if ratio_o is not None:
            add(x=t_o, y=ratio_o, name=f"{label}: ratio", line=dict(color=color, width=1),
                row=2, col=1)
    indices = _frame_indices(time)
    first = int(indices[0])
    moving = len(figure.data)
    marker = dict(size=11, color="black", symbol="circle-open", line=dict(width=2))
    positions = ((time, engine, 1, 1), (time, speed, 1, 2), (time, result["cvt_ratio"], 2, 1),
                 (speed / MPH, engine, 2, 2))
    for x, y, row, col in positions:
        add(x=[x[first]], y=[y[first]], mode="markers", marker=marker, showlegend=False,
            hoverinfo="skip", row=row, col=col)
    figure.frames = [go.Frame(name=f"t{k}", traces=list(range(moving, moving + 4)),
                              data=[go.Scatter(x=[x[i]], y=[y[i]]) for x, y, _, _ in positions])
                     for k, i in enumerate(indices)]
    if title is None:
        title = f"{meta.get('scenario', meta.get('name', 'run'))}: {meta.get('setup', '')}"
    figure.update_layout(**{**LAYOUT, "height": 820, "legend": dict(orientation="v", x=1.06,
                                                                     y=1.0)},
                         title=title, **_playback_controls(indices, time))
    for row, col in ((1, 1), (1, 2), (2, 1)):
        figure.update_xaxes(title="time (s)", row=row, col=col)
    figure.update_xaxes(title="vehicle speed (mph)", row=2, col=2)
    figure.update_yaxes(title="angular speed (rpm)", row=1, col=1)
    figure.update_yaxes(title="vehicle speed (m/s)", row=1, col=2, secondary_y=False)
    figure.update_yaxes(title="distance (m)", row=1, col=2, secondary_y=True)
    figure.update_yaxes(title="CVT ratio", row=2, col=1, secondary_y=False)
    figure.update_yaxes(title="sheave travel (mm)", row=2, col=1, secondary_y=True)
    figure.update_yaxes(title="engine speed (rpm)", row=2, col=2)
    return figure


def belt_outline(primary_radius: float, secondary_radius: float, center_distance: float,
                 points: int = 61) -> tuple[np.ndarray, np.ndarray]:
    """The pitch line of an open belt round two pulleys (primary at the origin, secondary at
    ``(center_distance, 0)``): the wrap arcs joined by the straight spans (the open-belt
    angle gamma = asin((r_s - r_p) / C), docs/physics.md).

    Examples
    --------
    >>> x, y = belt_outline(0.05, 0.05, 0.2)
    >>> round(float(x.min()), 6), round(float(x.max()), 6), round(float(y.max()), 6)
    (-0.05, 0.25, 0.05)
    """
    gamma = math.asin((secondary_radius - primary_radius) / center_distance)
    top = math.pi / 2 + gamma
    on_primary = np.linspace(top, 2 * math.pi - top, points)
    on_secondary = np.linspace(-top, top, points)
    x = np.concatenate((primary_radius * np.cos(on_primary),
                        center_distance + secondary_radius * np.cos(on_secondary),
                        [primary_radius * math.cos(top)]))
    y = np.concatenate((primary_radius * np.sin(on_primary),
                        secondary_radius * np.sin(on_secondary),
                        [primary_radius * math.sin(top)]))
    return x, y


def _radii(setup, ratio: float) -> tuple[float, float]:
    rr = setup.ratio_range
    return setup.radii_at_ratio(min(max(float(ratio), rr.high_ratio), rr.low_ratio))


def pulley_figure(setup, result):
    """The two pulleys and the belt as the ratio changes in the run, with the same playback
    moments as :func:`simulation_figure` (lengths in mm)."""
    import plotly.graph_objects as go

    time, ratio = result["time_s"], result["cvt_ratio"]
    distance = setup.layout.center_distance
    indices = _frame_indices(time)
    rims = (setup.primary.max_pitch_radius, setup.secondary.max_pitch_radius)

    def traces(i):
        r_p, r_s = _radii(setup, ratio[i])
        x, y = belt_outline(r_p, r_s, distance)
        return [go.Scatter(x=x * 1e3, y=y * 1e3),
                go.Scatter(x=[0.0, distance * 1e3], y=[0.0, 0.0],
                           text=[f"primary r = {r_p * 1e3:.1f} mm",
                                 f"secondary r = {r_s * 1e3:.1f} mm"]),
                go.Scatter(x=[distance * 1e3 / 2], y=[-max(rims) * 1e3 * 1.15],
                           text=[f"t = {time[i]:.2f} s, ratio {ratio[i]:.2f} : 1"])]

    figure = go.Figure()
    circle = np.linspace(0.0, 2 * math.pi, 121)
    for centre, rim, name in ((0.0, rims[0], "primary"), (distance, rims[1], "secondary")):
        figure.add_scatter(x=(centre + rim * np.cos(circle)) * 1e3, y=rim * np.sin(circle) * 1e3,
                           mode="lines", line=dict(color="lightgray"), hoverinfo="skip",
                           name=f"{name} sheave rim")
    belt, centres, caption = traces(int(indices[0]))
    moving = len(figure.data)
    figure.add_scatter(x=belt.x, y=belt.y, mode="lines", line=dict(color="black", width=4),
                       name="belt (pitch line)")
    figure.add_scatter(x=centres.x, y=centres.y, text=centres.text, mode="markers+text",
                       textposition="top center", marker=dict(color="#1f77b4", size=8),
                       showlegend=False)
    figure.add_scatter(x=caption.x, y=caption.y, text=caption.text, mode="text",
                       showlegend=False)
    figure.frames = [go.Frame(name=f"t{k}", traces=list(range(moving, moving + 3)),
                              data=traces(int(i))) for k, i in enumerate(indices)]
    figure.update_layout(**{**LAYOUT, "height": 420}, title="the belt on the pulleys",
                         showlegend=False, **_playback_controls(indices, time))
    span = (-rims[0] * 1.4e3, (distance + rims[1] * 1.4) * 1e3)
    figure.update_xaxes(title="mm", range=span, scaleanchor="y", scaleratio=1, showgrid=False)
    figure.update_yaxes(showgrid=False, zeroline=False, range=[-max(rims) * 1.4e3,
                                                                max(rims) * 1.3e3])
    return figure


def ratio_bin_points(run, reduction: float):
    """Bin centres and median engine rpm of each CVT-ratio bin of a run (the shift-shape
    metric of :func:`cvtlab.metrics.run_metrics`; NaN where a bin has too few samples)."""
    from cvtlab.metrics import RATIO_BIN_EDGES, ratio_bin_keys, run_metrics

    metrics = run_metrics(run, reduction=reduction)
    centres = [(a + b) / 2 for a, b in zip(RATIO_BIN_EDGES[:-1], RATIO_BIN_EDGES[1:],
                                          strict=True)]
    return np.array(centres), np.array([metrics[key] for key in ratio_bin_keys()], float)


def log_overlay_figure(logs, labels, model, reduction: float, *, shift_curve=None):
    """Engine rpm against the CVT ratio: each log and the model run at the same conditions,
    both traced the same way (:func:`cvtlab.plotting.ratio.ratio_trace`: engine / (wheel x
    reduction) while the wheels turn, smoothed as the metrics are) with the median of each
    ratio bin marked; the quasi-static curve as a reference. The x axis runs from low to high
    ratio, as a launch does."""
    import plotly.graph_objects as go

    from cvtlab.plotting.ratio import ratio_trace

    figure = go.Figure()
    if shift_curve is not None:
        figure.add_scatter(x=shift_curve["cvt_ratio"], y=shift_curve["engine_speed_rpm"],
                           mode="lines", name="quasi-static shift curve",
                           line=dict(color="black", width=4), opacity=0.3)
    runs = [(model, "model (same launch)", "blue")] + [
        (log, f"measured {label}", OVERLAY_PAIRS[k % len(OVERLAY_PAIRS)][0])
        for k, (log, label) in enumerate(zip(logs, labels, strict=True))]
    for run, name, color in runs:
        ratio, engine = ratio_trace(run, reduction)
        model_line = run is model
        figure.add_scatter(x=ratio, y=engine, mode="lines", name=name, legendgroup=name,
                           line=dict(color=color, width=2.5 if model_line else 1.2,
                                     dash="dot" if model_line else "solid"))
        centres, medians = ratio_bin_points(run, reduction)
        figure.add_scatter(x=centres, y=medians, mode="markers", name=f"{name}: bin medians",
                           legendgroup=name, showlegend=False,
                           marker=dict(color=color, size=9, symbol="diamond",
                                       line=dict(color="white", width=1)))
    figure.update_layout(**LAYOUT, title="engine rpm against CVT ratio: logs and the model "
                                         "(diamonds: median of each ratio bin)")
    low = (shift_curve.meta.get("ratio_low") if shift_curve is not None else None)
    high = (shift_curve.meta.get("ratio_high") if shift_curve is not None else None)
    axis = dict(range=[1.3 * low, 0.85 * high]) if low and high else dict(autorange="reversed")
    figure.update_xaxes(title="CVT ratio, engine / (wheel x reduction) (low to high; the belt "
                              "slips beyond low)", **axis)
    figure.update_yaxes(title="engine speed (rpm)")
    return figure


def log_time_figure(logs, labels, model):
    """Engine and wheel rpm against time: each log and the model run."""
    import plotly.graph_objects as go

    figure = go.Figure()
    figure.add_scatter(x=model["time_s"], y=model["engine_speed_rpm"], name="model: engine",
                       line=dict(color="blue", dash="dot", width=2))
    figure.add_scatter(x=model["time_s"], y=model["wheel_speed_rpm"], name="model: wheel",
                       line=dict(color="darkred", dash="dash", width=1.5))
    for k, (log, label) in enumerate(zip(logs, labels, strict=True)):
        color, wheel_color = OVERLAY_PAIRS[k % len(OVERLAY_PAIRS)]
        figure.add_scatter(x=log["time_s"], y=log["engine_speed_rpm"],
                           name=f"{label}: engine", line=dict(color=color, width=1))
        if "wheel_speed_rpm" in log.columns:
            figure.add_scatter(x=log["time_s"], y=log["wheel_speed_rpm"],
                               name=f"{label}: wheel", line=dict(color=wheel_color, width=1))
    figure.update_layout(**LAYOUT, title="rpm against time: logs and the model")
    figure.update_xaxes(title="time since the throttle opened (s)")
    figure.update_yaxes(title="angular speed (rpm)")
    return figure


__all__ = ["PLAYBACK_FRAMES", "belt_outline", "log_overlay_figure", "log_time_figure",
           "pulley_figure", "ratio_bin_points", "simulation_figure"]
