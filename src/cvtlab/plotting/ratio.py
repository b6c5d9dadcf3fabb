"""Engine rpm against CVT ratio: how a tuner reads a shift, runs of one or more tunes laid
over each other, with the median of each ratio bin (:func:`cvtlab.metrics.ratio_bins`).

The ratio axis runs from low gear (left) to overdrive (right). Logs are thin coloured
lines, model runs black; bin medians are marked at the middle of each bin. Only result
columns and :mod:`cvtlab.metrics` are used: no physics here.
"""

from __future__ import annotations

import numpy as np

from cvtlab.metrics import RATIO_BIN_EDGES, ratio_bin_keys, run_metrics
from cvtlab.plotting.output import check_path, save_figure


def ratio_trace(run, reduction: float, smooth_s: float = 0.1):
    """(ratio, engine rpm) of a run while its wheels turn, smoothed as the metrics are."""
    from cvtlab.metrics import MOVE_THRESHOLD_RPM, moving_median

    t = np.asarray(run["time_s"], float)
    keep = t >= 0
    t = t[keep]
    engine = np.asarray(run["engine_speed_rpm"], float)[keep]
    wheel = np.asarray(run["wheel_speed_rpm"], float)[keep]
    half = int(round(smooth_s / (2 * float(np.median(np.diff(t)))))) if t.size > 1 else 0
    engine, wheel = moving_median(engine, half), moving_median(wheel, half)
    moving = np.isfinite(wheel) & (wheel > MOVE_THRESHOLD_RPM) & np.isfinite(engine)
    return engine[moving] / (wheel[moving] * reduction), engine[moving]


def _bin_points(run, reduction):
    metrics = run_metrics(run, reduction=reduction)
    centres = [(a + b) / 2 for a, b in zip(RATIO_BIN_EDGES[:-1], RATIO_BIN_EDGES[1:],
                                          strict=True)]
    values = [metrics[key] for key in ratio_bin_keys()]
    return np.array(centres), np.array(values, float)


def plot_rpm_vs_ratio(groups, path=None, *, reduction: float, title: str | None = None,
                      ratio_limits=(3.4, 0.75)):
    """Engine rpm against CVT ratio, one panel per group.

    Parameters
    ----------
    groups : dict of str to dict
        ``{panel title: {"logs": [(label, run), ...], "model": [(label, run), ...]}}``;
        either list may be empty. Runs have ``time_s``, ``engine_speed_rpm`` and
        ``wheel_speed_rpm`` columns.
    path : str or os.PathLike, optional
        ``*.png`` or ``*.html``; written atomically.
    reduction : float
        Secondary-to-wheel reduction (for the ratio).
    title : str, optional
    ratio_limits : (float, float)
        Ratio axis from low gear to overdrive.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    check_path(path)
    columns, rows = panel_grid(len(groups))
    fig = Figure(figsize=(5.2 * columns, 4.0 * rows + 0.6), layout="constrained")
    draw_rpm_vs_ratio(fig, groups, reduction=reduction, ratio_limits=ratio_limits)
    fig.suptitle(title or "engine speed against CVT ratio (markers: bin medians)")
    if path is not None:
        save_figure(fig, path, title=title or "engine speed against CVT ratio")
    return fig


def panel_grid(count: int) -> tuple[int, int]:
    """(columns, rows) of the panels for ``count`` groups (at most three a row)."""
    count = max(count, 1)
    columns = min(count, 3)
    return columns, -(-count // columns)


def draw_rpm_vs_ratio(figure, groups, *, reduction: float, ratio_limits=(3.4, 0.75)):
    """Draw the panels of :func:`plot_rpm_vs_ratio` on a figure or subfigure."""
    columns, rows = panel_grid(len(groups))
    axes = np.atleast_1d(figure.subplots(rows, columns, sharey=True)).ravel()
    for ax, (name, group) in zip(axes, groups.items(), strict=False):
        for n, (label, run) in enumerate(group.get("logs", [])):
            ratio, engine = ratio_trace(run, reduction)
            ax.plot(ratio, engine, color=f"C{n % 10}", linewidth=0.8, alpha=0.8, label=label)
            centres, values = _bin_points(run, reduction)
            ax.plot(centres, values, "o", color=f"C{n % 10}", markersize=4)
        for label, run in group.get("model", []):
            ratio, engine = ratio_trace(run, reduction)
            ax.plot(ratio, engine, color="black", linewidth=1.6, linestyle=":", label=label)
            centres, values = _bin_points(run, reduction)
            ax.plot(centres, values, "s", color="black", markersize=5, fillstyle="none")
        for edge in RATIO_BIN_EDGES:
            ax.axvline(edge, color="0.85", linewidth=0.6, zorder=0)
        ax.set_xlim(*ratio_limits)
        ax.set_xlabel("CVT ratio (engine / secondary), low gear to overdrive")
        ax.set_ylabel("engine speed (rpm)")
        ax.set_title(name)
        ax.grid(True, axis="y", alpha=0.4)
        ax.legend(loc="lower left", fontsize=7)
    for ax in axes[len(groups):]:
        ax.set_visible(False)
    return axes
