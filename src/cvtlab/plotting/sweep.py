"""Sweep plots: a metric over two varied keys, as a heatmap (grid) or a contour (samples).

PNG with matplotlib (the ``plot`` extra); HTML with plotly when it is installed (an
interactive heatmap or contour), else the house HTML page with the PNG embedded. Columns only,
no physics.
"""

from __future__ import annotations

import numpy as np

from cvtlab.errors import SetupError
from cvtlab.plotting.output import check_path, new_figure, save_figure


def _pick(result, metric, x, y):
    axes = result.meta["axes"]
    if len(axes) < 2 and (x is None or y is None):
        raise SetupError("a sweep plot needs two varied keys", key="--plot",
                         value=result.meta.get("keys"))
    x = x or axes[0]
    y = y or axes[1]
    for name in (x, y, metric):
        if name not in result.columns:
            raise SetupError(f"no such column (have {', '.join(result.column_names)})",
                             key="--plot-metric" if name == metric else "--plot-axes",
                             value=name)
    keep = np.ones(len(result), bool)
    for other in axes:  # more than two keys: the slice at each other key's median value
        if other not in (x, y):
            values = result[other]
            middle = np.unique(values)[len(np.unique(values)) // 2]
            keep &= np.isclose(values, middle)
    return x, y, keep


def _on_grid(xs, ys):
    ux, uy = np.unique(xs), np.unique(ys)
    return ux.size * uy.size == xs.size, ux, uy


def plot_sweep(result, path=None, *, metric: str = "held_shift_speed_rpm", x=None, y=None,
               title=None):
    """``metric`` over the columns ``x`` and ``y`` (default the first two varied keys; other
    keys at their median value). Writes ``path`` (.png, or .html: plotly if installed)."""
    suffix = check_path(path)
    x, y, keep = _pick(result, metric, x, y)
    xs, ys, zs = result[x][keep], result[y][keep], result[metric][keep]
    title = title or f"{metric} over {x} and {y}: {result.meta.get('setup', '')}"
    if suffix == ".html":
        try:
            import plotly.graph_objects as go  # noqa: F401
        except ImportError:
            pass
        else:
            return _plotly(xs, ys, zs, x, y, metric, title, path)
    fig, ax = new_figure(size=(7.5, 5.5))
    grid, ux, uy = _on_grid(xs, ys)
    if grid:
        order = np.lexsort((xs, ys))
        Z = zs[order].reshape(uy.size, ux.size)
        mesh = ax.pcolormesh(ux, uy, Z, shading="nearest", cmap="viridis")
        if ux.size > 1 and uy.size > 1 and np.isfinite(Z).sum() > 3:
            lines = ax.contour(ux, uy, Z, colors="white", linewidths=0.8)
            ax.clabel(lines, fontsize=7, fmt="%.0f")
    else:
        ok = np.isfinite(zs)
        mesh = ax.tricontourf(xs[ok], ys[ok], zs[ok], levels=14, cmap="viridis")
        ax.plot(xs, ys, "k.", markersize=2, alpha=0.5)
    fig.colorbar(mesh, ax=ax, label=metric)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(title, fontsize=9)
    if path is not None:
        save_figure(fig, path, title=title, summary=result.summary)
    return fig


def _plotly(xs, ys, zs, x, y, metric, title, path):
    import plotly.graph_objects as go

    from cvtlab.atomic import write_text

    grid, ux, uy = _on_grid(xs, ys)
    if grid:
        order = np.lexsort((xs, ys))
        trace = go.Heatmap(x=ux, y=uy, z=zs[order].reshape(uy.size, ux.size),
                           colorbar={"title": metric})
    else:
        trace = go.Contour(x=xs, y=ys, z=zs, colorbar={"title": metric})
    fig = go.Figure(trace, layout={"title": title, "xaxis_title": x, "yaxis_title": y})
    write_text(path, fig.to_html(include_plotlyjs="cdn"))
    return fig
