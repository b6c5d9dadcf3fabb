"""RPM vs time plot of a fixed-ratio run, in the style of thesis Figures 31-33.

The thesis (section 4.2.2) plots the driver as a dotted blue line and the
driven as a solid red line. No physics here: only the result's columns and
summary are read.
"""

from __future__ import annotations

from cvtlab.plotting.output import check_path, new_figure, save_figure


def plot_fixed_ratio(result, path=None, *, ax=None, title=None):
    """Plot driver and driven speed (rpm) against time (s).

    Parameters
    ----------
    result : FixedRatioResult
        From :func:`cvtlab.solvers.simulate_fixed_ratio`.
    path : str or os.PathLike, optional
        ``*.png`` writes a PNG (120 dpi); ``*.html`` writes a self-contained
        page with the PNG embedded and a table of the summary. Both atomic.
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.
    title : str, optional
        Defaults to the model name and ratio.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    OutputError
        ``path`` has another extension (nothing is written), or cannot be written.
    """
    check_path(path)
    if ax is None:
        fig, ax = new_figure()
    else:
        fig = ax.figure
    summary, meta = result.summary, result.meta
    ratio = summary.get("ratio", meta.get("ratio"))
    if title is None:
        title = f"{meta.get('model', 'fixed ratio')}: RPM vs time at ratio {ratio:.4g}:1"
    time = result["time_s"]
    ax.plot(time, result["driver_speed_rpm"], linestyle=":", color="blue", linewidth=2.0,
            label="driver (primary)")
    ax.plot(time, result["driven_speed_rpm"], linestyle="-", color="red", linewidth=1.5,
            label="driven (secondary)")
    for key, color, who in (("equilibrium_driver_speed_rpm", "blue", "driver"),
                            ("equilibrium_driven_speed_rpm", "red", "driven")):
        value = summary.get(key)
        if value is not None:
            ax.axhline(value, color=color, linewidth=0.6, alpha=0.5)
            ax.annotate(f"{who} equilibrium {value:.5g} rpm", xy=(time[-1], value),
                        xytext=(-4, 3), textcoords="offset points", ha="right",
                        va="bottom", color=color, fontsize=8)
    tau = summary.get("time_constant_s")
    if tau is not None and time[0] <= tau <= time[-1]:
        ax.axvline(tau, color="gray", linestyle="--", linewidth=0.8)
        ax.annotate(f"time constant {tau:.4g} s", xy=(tau, 0.0), xytext=(4, 4),
                    textcoords="offset points", xycoords=("data", "axes fraction"),
                    color="gray", fontsize=8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angular speed (rpm)")
    ax.set_title(title)
    ax.grid(True, alpha=0.4)
    ax.legend(loc="center right")

    if path is not None:
        save_figure(fig, path, title=title, summary=summary)
    return fig
