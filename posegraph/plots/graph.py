"""Pose-graph figures (PNG): the graph before and after, cost per iteration."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from .figure import equal_3d, figure, positions, save

__all__ = ["plot_optimization", "plot_cost_curves", "draw_cost_curves", "cost_limits"]


def plot_optimization(
    path: str | os.PathLike,
    before: np.ndarray,
    after: np.ndarray,
    costs: Sequence[float],
    title: str = "",
    edges: tuple[np.ndarray, np.ndarray] | None = None,
    file_cost: float | None = None,
    rejected: np.ndarray | None = None,
    position_cov: np.ndarray | None = None,
) -> None:
    """Before/after trajectories (3D view and top view for 3D graphs, top view for 2D) and
    the cost per iteration on a log scale, as one PNG written atomically.

    ``before``/``after``: poses (n, d+1, d+1) in vertex order; ``costs``: cost at iterations 0..k;
    ``edges``: (i, j) vertex indices, drawn faintly on the result (loop closures show up);
    ``file_cost``: the cost at the file's poses, when the start differs: a reference line if it falls within
    the curve's range (``cost_limits``), else named in the legend (the iterations keep the axis); the cost
    above the final one is drawn on a second log axis;
    ``rejected``: indices into ``edges`` of the edges GNC rejected, drawn in magenta over the others;
    ``position_cov``: world-frame position covariances (n, d, d) of ``after``: 2-sigma ellipses in the top view.
    """
    three_d = before.shape[-1] == 4
    fig = figure(figsize=(15 if three_d else 11, 5.2), dpi=110)
    pb, pa = positions(before), positions(after)
    panels = 3 if three_d else 2
    col = 1
    if three_d:
        ax3 = fig.add_subplot(1, panels, col, projection="3d")
        ax3.plot(*pb.T, color="tab:red", lw=0.7, alpha=0.6, label="initial")
        ax3.plot(*pa.T, color="tab:blue", lw=0.9, label="optimised")
        equal_3d(ax3, np.concatenate([pa, pb]) if np.ptp(pb) < 20 * max(np.ptp(pa), 1e-9) else pa)
        ax3.set_title("3D view")
        ax3.set_xlabel("x [m]")
        ax3.set_ylabel("y [m]")
        ax3.set_zlabel("z [m]")
        ax3.legend(loc="upper left", fontsize=8)
        col += 1
    ax = fig.add_subplot(1, panels, col)
    if edges is not None:
        _draw_edges(ax, pa, edges, rejected)
    ax.plot(pb[:, 0], pb[:, 1], color="tab:red", lw=0.7, alpha=0.6, label="initial")
    ax.plot(pa[:, 0], pa[:, 1], color="tab:blue", lw=0.9, label="optimised")
    if position_cov is not None:  # world-frame position covariances (n, d, d) of ``after``
        from .ellipses import draw_translation_ellipses

        draw_translation_ellipses(ax, after, position_cov)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("top view (x, y)")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    _draw_costs(fig.add_subplot(1, panels, col + 1), np.asarray(costs, dtype=float), file_cost)
    save(fig, path, title)


def cost_limits(costs: Sequence[float], file_cost: float | None = None) -> tuple[float, float, bool]:
    """(low, high) limits of a log cost axis that hold the curve's positive finite costs (a margin of 5 % of
    the span each side, at least one decade in all), and whether ``file_cost`` lies within them."""
    c = np.asarray(costs, dtype=float)
    c = np.log10(c[np.isfinite(c) & (c > 0)])
    if c.size == 0:
        return 0.1, 10.0, False
    lo, hi = float(c.min()), float(c.max())
    if hi - lo < 1.0:
        mid = 0.5 * (lo + hi)
        lo, hi = mid - 0.5, mid + 0.5
    pad = 0.05 * (hi - lo)
    low, high = 10 ** (lo - pad), 10 ** (hi + pad)
    inside = file_cost is not None and bool(np.isfinite(file_cost)) and low <= file_cost <= high
    return low, high, inside


def _draw_costs(axc, c: np.ndarray, file_cost: float | None) -> None:
    """The cost per iteration on a log axis fitted to the curve; the file's cost as a line within it, else
    named in the legend only (a start far below the file's poses keeps the iterations readable)."""
    from matplotlib.ticker import MaxNLocator

    axc.semilogy(np.arange(c.size), np.maximum(c, np.finfo(float).tiny), "o-", color="tab:green", ms=4, label="cost")
    low, high, inside = cost_limits(c, file_cost)
    axc.set_ylim(low, high)
    if file_cost is not None and c.size and not np.isclose(file_cost, c[0]):
        text = f"at the file's poses ({file_cost:.4g})"
        if inside:
            axc.axhline(file_cost, color="tab:red", ls="--", lw=0.8, label=text)
        else:
            above = not (np.isfinite(file_cost) and file_cost < low)
            side = "above" if above else "below"
            axc.plot([], [], ls="none", marker="^" if above else "v", color="tab:red", label=f"{text}, {side} the axis")
    _draw_excess(axc, c)
    axc.xaxis.set_major_locator(MaxNLocator(integer=True))
    axc.set_title("cost per iteration")
    axc.set_xlabel("iteration")
    axc.set_ylabel("cost (log scale)")
    axc.grid(alpha=0.3, which="both")


def _draw_excess(axc, c: np.ndarray) -> None:
    """The cost above the final one, on a second log axis (right): the late iterations, flat on the cost's
    own scale, stay readable; one legend for both axes."""
    excess = c[:-1] - c[-1] if c.size >= 3 else np.zeros(0)
    handles, labels = axc.get_legend_handles_labels()
    if np.any(excess > 0):
        ax2 = axc.twinx()
        ax2.semilogy(np.arange(excess.size), np.where(excess > 0, excess, np.nan), "s--", color="0.45", ms=3, lw=0.8)
        ax2.set_ylabel("cost - final cost (log scale)", color="0.35")
        handles.append(ax2.get_lines()[0])
        labels.append("cost - final cost (right)")
    if len(handles) > 1:
        axc.legend(handles, labels, loc="upper right", fontsize=8)


def _draw_edges(ax, pa: np.ndarray, edges: tuple[np.ndarray, np.ndarray], rejected: np.ndarray | None) -> None:
    """Loop closures (|i - j| > 1) faintly on the result's top view; the rejected edges in magenta."""
    from matplotlib.collections import LineCollection

    i, j = edges
    loops = np.abs(i - j) > 1
    out = np.zeros(i.shape, dtype=bool)
    if rejected is not None:
        out[np.asarray(rejected, dtype=np.intp)] = True
    kept = loops & ~out
    if kept.any():
        segs = np.stack([pa[i[kept], :2], pa[j[kept], :2]], axis=1)
        ax.add_collection(LineCollection(segs, colors="0.6", linewidths=0.3, alpha=0.5, label="loop closures"))
    if out.any():
        segs = np.stack([pa[i[out], :2], pa[j[out], :2]], axis=1)
        label = f"rejected by GNC ({int(out.sum())})"
        ax.add_collection(LineCollection(segs, colors="magenta", linewidths=0.6, alpha=0.8, label=label))


def draw_cost_curves(ax, curves: dict[str, Sequence[float]], labels: dict[str, str] | None = None) -> None:
    """Cost per iteration of several runs on ``ax``, one line and marker each, on a log scale; the legend
    labels are ``labels`` or ``name (iterations, final cost)``."""
    from matplotlib.ticker import MaxNLocator

    markers = "osd^v<>PX"
    for k, (name, costs) in enumerate(curves.items()):
        c = np.asarray(costs, dtype=float)
        label = labels[name] if labels else f"{name} ({c.size - 1} it, {c[-1]:.10g})"
        tiny = np.maximum(c, np.finfo(float).tiny)
        ax.semilogy(np.arange(c.size), tiny, marker=markers[k % len(markers)], ms=4, lw=1.2, label=label)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("iteration")
    ax.set_ylabel("cost (log scale)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="best", fontsize=8 if labels is None else 7)


def plot_cost_curves(path: str | os.PathLike, curves: dict[str, Sequence[float]], title: str = "") -> None:
    """Cost per iteration of several runs, one line each, on a log scale (left) and as the excess
    over the lowest final cost, also on a log scale (right), as one PNG written atomically."""
    fig = figure(figsize=(13, 4.8), dpi=110)
    from matplotlib.ticker import MaxNLocator

    best = min(float(np.asarray(c, dtype=float)[-1]) for c in curves.values())
    axes = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    draw_cost_curves(axes[0], curves)
    markers = "osd^v<>PX"
    for k, (name, costs) in enumerate(curves.items()):
        c = np.asarray(costs, dtype=float)
        excess = np.maximum(c - best, 1e-16 * max(abs(best), 1.0))
        axes[1].semilogy(np.arange(c.size), excess, marker=markers[k % len(markers)], ms=4, lw=1.2, label=name)
    axes[1].xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[1].set_xlabel("iteration")
    axes[1].grid(alpha=0.3, which="both")
    axes[1].legend(loc="best", fontsize=8)
    axes[0].set_title("cost per iteration")
    axes[1].set_ylabel("cost - lowest final cost (log scale)")
    axes[1].set_title(f"excess over the lowest final cost ({best:.10g})")
    save(fig, path, title)
