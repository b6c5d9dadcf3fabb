"""Plots of a time-domain simulation (:class:`~cvtlab.solvers.simulate.SimulationResult`).

A 2x2 figure: rpm vs time in the style of thesis Figures 31-33 (engine/driver dotted blue,
secondary/driven solid red), vehicle speed and distance vs time, the CVT ratio (and sheave
travel) vs time, and the run's engine-rpm-vs-speed path drawn over the quasi-static shift
curve of the same setup when the caller passes it. Only result columns are read: no physics,
no solver here.
"""

from __future__ import annotations

import numpy as np

from cvtlab.constants import MPH, RPM
from cvtlab.plotting.output import check_path, new_figure, save_figure

#: (engine, wheel) colours of overlaid runs: apart from each other and from this run's blue
#: engine and red/dark-red secondary and wheel.
OVERLAY_PAIRS = (("#ff7f0e", "#2ca02c"), ("#9467bd", "#17becf"), ("#e377c2", "#bcbd22"),
                 ("#000000", "#7f7f7f"))


def _shade_slip(ax, result):
    """Grey bands where the belt slips while clamped (engagement, overload)."""
    time = result["time_s"]
    slipping = (result["belt_locked"] == 0) & (result["primary_capacity_nm"] > 0)
    if not slipping.any():
        return
    edges = np.flatnonzero(np.diff(np.concatenate(([0], slipping.astype(int), [0]))))
    for k, (start, stop) in enumerate(zip(edges[::2], edges[1::2], strict=True)):
        ax.axvspan(time[start], time[min(stop, time.size - 1)], color="0.85", zorder=0,
                   label="belt slipping" if k == 0 else None)


def _overlay_columns(run, meta):
    """Time, engine rpm, wheel rpm, speed (m/s) and ratio of an overlaid run: another
    simulation, or a logged run (speed and ratio then from the wheel speed and the plotted
    setup's wheel radius and reduction, the ratio only where the wheel turns at 50 rpm+)."""
    columns = getattr(run, "columns", run)
    time = np.asarray(columns["time_s"], float)
    engine = np.asarray(columns["engine_speed_rpm"], float)
    wheel = np.asarray(columns["wheel_speed_rpm"], float)
    speed = columns.get("vehicle_speed_mps") if hasattr(columns, "get") else None
    if speed is None and meta.get("wheel_radius_m"):
        speed = wheel * RPM * meta["wheel_radius_m"]
    ratio = columns.get("cvt_ratio") if hasattr(columns, "get") else None
    if ratio is None and meta.get("reduction"):
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(wheel >= 50.0, engine / (wheel * meta["reduction"]), np.nan)
    return time, engine, wheel, speed, ratio


def plot_simulation(result, path=None, *, shift_curve=None, title=None, overlays=(),
                    labels=()):
    """Draw a simulation result as a 2x2 figure (module docstring).

    Parameters
    ----------
    result : SimulationResult
    path : str or os.PathLike, optional
        ``*.png`` or ``*.html`` (PNG embedded with the summary table); written atomically.
    shift_curve : ShiftCurve, optional
        The quasi-static curve for the last panel (:func:`cvtlab.api.shift_curve` of the same
        setup and load); without it the panel shows the run's path alone.
    title : str, optional
    overlays : sequence, optional
        Further runs drawn over this one: simulations or logged runs
        (:class:`~cvtlab.io.logs.LogRun`; anything with ``time_s``, ``engine_speed_rpm``,
        ``wheel_speed_rpm`` columns).
    labels : sequence of str, optional
        One label per overlay.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    OutputError
        Unsupported extension (nothing is written) or the file cannot be written.
    """
    check_path(path)
    labels = list(labels) + [f"run {k + 2}" for k in range(len(labels), len(overlays))]
    fig, axes = new_figure(2, 2, size=(12, 8.5))
    (ax_rpm, ax_speed), (ax_ratio, ax_path) = axes
    meta, summary = result.meta, result.summary
    time = result["time_s"]
    if title is None:
        title = (f"{meta.get('scenario', meta.get('name', 'simulation'))}: "
                 f"{meta.get('setup', '')} ({meta.get('shift_model', '')} shift model)")
    fig.suptitle(title)

    # rpm vs time, thesis Figures 31-33: driver dotted blue, driven solid red
    _shade_slip(ax_rpm, result)
    ax_rpm.plot(time, result["engine_speed_rpm"], linestyle=":", color="blue", linewidth=2.0,
                label="engine / primary")
    ax_rpm.plot(time, result["secondary_speed_rpm"], linestyle="-", color="red", linewidth=1.5,
                label="secondary")
    ax_rpm.plot(time, result["wheel_speed_rpm"], linestyle="--", color="darkred",
                linewidth=1.0, label="wheel")
    held = summary.get("held_shift_speed_rpm")
    if held:
        ax_rpm.axhline(held, color="gray", linewidth=0.7, linestyle="--")
        ax_rpm.annotate(f"held shift {held:.0f} rpm", xy=(time[-1], held), xytext=(-4, 3),
                        textcoords="offset points", ha="right", fontsize=8, color="gray")
    ax_rpm.set_xlabel("time (s)")
    ax_rpm.set_ylabel("angular speed (rpm)")
    ax_rpm.set_title("RPM vs time")
    ax_rpm.grid(True, alpha=0.4)
    ax_rpm.legend(loc="lower right", fontsize=8)

    # speed and distance
    ax_speed.plot(time, result["vehicle_speed_mps"], color="C0", label="speed")
    ax_speed.set_xlabel("time (s)")
    ax_speed.set_ylabel("vehicle speed (m/s)", color="C0")
    ax_dist = ax_speed.twinx()
    ax_dist.plot(time, result["distance_m"], color="C2", linestyle="--", label="distance")
    ax_dist.set_ylabel("distance (m)", color="C2")
    if summary.get("elapsed_time_s") is not None:
        ax_speed.annotate(f"{summary.get('drag_distance_m', result['distance_m'][-1]):.0f} m in "
                          f"{summary['elapsed_time_s']:.2f} s, trap "
                          f"{summary['trap_speed_mps']:.2f} m/s", xy=(0.02, 0.95),
                          xycoords="axes fraction", va="top", fontsize=8)
    ax_speed.set_title("speed and distance")
    ax_speed.grid(True, alpha=0.4)

    # ratio (and sheave travel)
    ax_ratio.plot(time, result["cvt_ratio"], color="C4", label="ratio")
    ax_ratio.set_xlabel("time (s)")
    ax_ratio.set_ylabel("CVT ratio (secondary / primary)", color="C4")
    ax_travel = ax_ratio.twinx()
    ax_travel.plot(time, result["sheave_travel_mm"], color="0.45", linestyle=":",
                   label="primary sheave travel")
    ax_travel.set_ylabel("primary sheave travel (mm)", color="0.45")
    ax_ratio.set_title("ratio vs time")
    ax_ratio.grid(True, alpha=0.4)

    # path over the quasi-static shift curve (given by the caller: a plot runs no solver)
    v = result["vehicle_speed_mps"] / MPH
    if shift_curve is not None and shift_curve is not False:
        ax_path.plot(shift_curve["vehicle_speed_mps"] / MPH, shift_curve["engine_speed_rpm"],
                     color="black", linewidth=2.5, alpha=0.35, label="quasi-static (accelerate)")
    v_max = max(float(v.max()), 1e-3) * 1.05
    for key, label in (("ratio_low", "low"), ("ratio_high", "high")):
        ratio = meta.get(key)
        if ratio and meta.get("wheel_radius_m"):
            line = np.array([0.0, v_max * MPH])
            rpm = ratio * line * meta["reduction"] / meta["wheel_radius_m"] / RPM
            ax_path.plot(line / MPH, rpm, color="gray", linewidth=0.8)
            ax_path.annotate(f"{label} {ratio:.2f}", xy=(v_max, rpm[-1]), xytext=(-4, 3),
                             textcoords="offset points", ha="right", fontsize=7)
    ax_path.plot(v, result["engine_speed_rpm"], color="blue", linestyle=":", linewidth=1.8,
                 label="this run")
    for k, (run, label) in enumerate(zip(overlays, labels, strict=False)):
        color, wheel_color = OVERLAY_PAIRS[k % len(OVERLAY_PAIRS)]
        t_o, engine_o, wheel_o, speed_o, ratio_o = _overlay_columns(run, meta)
        ax_rpm.plot(t_o, engine_o, color=color, linewidth=1.0, label=f"{label}: engine")
        ax_rpm.plot(t_o, wheel_o, color=wheel_color, linewidth=0.9, linestyle="--",
                    label=f"{label}: wheel")
        if speed_o is not None:
            ax_speed.plot(t_o, speed_o, color=color, linewidth=1.0, label=label)
            ax_path.plot(np.asarray(speed_o) / MPH, engine_o, color=color, linewidth=1.0,
                         label=label)
            v_max = max(v_max, float(np.nanmax(speed_o)) / MPH * 1.05)
        if ratio_o is not None:
            ax_ratio.plot(t_o, ratio_o, color=color, linewidth=1.0, label=label)
    if overlays:
        ax_rpm.legend(loc="lower right", fontsize=7)
        ax_speed.legend(loc="lower right", fontsize=8)
        ax_ratio.legend(loc="upper right", fontsize=8)
        ax_rpm.set_xlim(left=min(0.0, float(time[0])))
    ax_path.set_xlim(0, v_max)
    ax_path.set_ylim(0, float(result["engine_speed_rpm"].max()) * 1.15)
    ax_path.set_xlabel("vehicle speed (mph)")
    ax_path.set_ylabel("engine speed (rpm)")
    ax_path.set_title("engine rpm vs speed over the shift curve")
    ax_path.grid(True, alpha=0.4)
    ax_path.legend(loc="lower right", fontsize=8)
    if path is not None:
        save_figure(fig, path, title=title, summary=summary)
    return fig
