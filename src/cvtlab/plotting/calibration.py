"""Plot of a calibration: engine rpm against CVT ratio per tune, then measured vs simulated
runs, one row per log.

Columns: engine rpm vs time, wheel rpm vs time, engine rpm vs wheel rpm (the run's path,
the log's shift curve). Measured thin and coloured, simulated dotted black. Only result
columns are used; no physics here.
"""

from __future__ import annotations

import numpy as np

from cvtlab.plotting.output import check_path, save_figure


def plot_calibration(result, path=None, *, title=None):
    """Draw a :class:`~cvtlab.tuning.calibrate.CalibrationResult`.

    Parameters
    ----------
    result : CalibrationResult
    path : str or os.PathLike, optional
        ``*.png`` or ``*.html``; written atomically.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    from cvtlab.plotting.ratio import draw_rpm_vs_ratio, panel_grid

    check_path(path)
    runs = result.runs
    rows = max(len(runs), 1)
    groups = _tune_groups(result)
    _, shape_rows = panel_grid(len(groups))
    fig = Figure(figsize=(14, 3.2 * rows + 4.2 * shape_rows + 0.8), layout="constrained")
    shape, traces = fig.subfigures(2, 1, height_ratios=[4.2 * shape_rows, 3.2 * rows])
    draw_rpm_vs_ratio(shape, groups, reduction=result.meta["reduction"])
    shape.suptitle("engine speed against CVT ratio per tune (markers: bin medians)")
    axes = np.atleast_2d(traces.subplots(rows, 3))
    fitted = ", ".join(result.meta["keys"])
    heading = title or (f"calibration of {fitted} (residual rms "
                        f"{result.summary['residual_rms']:.3g})")
    fig.suptitle(heading)
    for row, (label, log, sim) in zip(axes, runs, strict=False):
        ax_e, ax_w, ax_path = row
        t_end = float(np.nanmax(log["time_s"]))
        keep = sim["time_s"] <= t_end
        ax_e.plot(log["time_s"], log["engine_speed_rpm"], color="C3", linewidth=0.9,
                  label=f"measured {label}")
        ax_e.plot(sim["time_s"][keep], sim["engine_speed_rpm"][keep], color="black",
                  linestyle=":", linewidth=1.8, label="simulated")
        ax_e.set_ylabel("engine speed (rpm)")
        ax_w.plot(log["time_s"], log["wheel_speed_rpm"], color="C0", linewidth=0.9,
                  label=f"measured {label}")
        ax_w.plot(sim["time_s"][keep], sim["wheel_speed_rpm"][keep], color="black",
                  linestyle=":", linewidth=1.8, label="simulated")
        ax_w.set_ylabel("wheel speed (rpm)")
        for ax in (ax_e, ax_w):
            ax.set_xlabel("time from throttle opening (s)")
            ax.grid(True, alpha=0.4)
            ax.legend(loc="lower right", fontsize=7)
        ax_path.plot(log["wheel_speed_rpm"], log["engine_speed_rpm"], color="C2",
                     linewidth=0.9, label=f"measured {label}")
        ax_path.plot(sim["wheel_speed_rpm"][keep], sim["engine_speed_rpm"][keep],
                     color="black", linestyle=":", linewidth=1.8, label="simulated")
        ax_path.set_xlabel("wheel speed (rpm)")
        ax_path.set_ylabel("engine speed (rpm)")
        ax_path.grid(True, alpha=0.4)
        ax_path.legend(loc="lower right", fontsize=7)
    axes[0][0].set_title("engine rpm vs time")
    axes[0][1].set_title("wheel speed vs time")
    axes[0][2].set_title("engine rpm vs wheel speed")
    if path is not None:
        summary = {k: v for k, v in result.summary.items() if k not in ("per_log", "per_tune")}
        save_figure(fig, path, title=heading, summary=summary)
    return fig


def _tune_groups(result) -> dict:
    """Per tune: its logs and the model's run of its first log (runs of one tune differ
    only in idle, which the shape hardly sees)."""
    by_label = {label: (log, sim) for label, log, sim in result.runs}
    groups = {}
    for tune, labels in result.meta["tunes"].items():
        groups[tune] = {"logs": [(label, by_label[label][0]) for label in labels],
                        "model": [("model", by_label[labels[0]][1])]}
    return groups
