"""The picture of ``posegraph evaluate`` (matplotlib on its own Agg canvas, PNG, written atomically).

Left: the ground truth and every estimate, aligned to it, in one plane (``posegraph.plots.planes``:
x-y, x-z, y-z or auto from the truth's extents). Middle: APE translation (m) and rotation (deg) per
matched pose over time. Right: RPE translation and rotation per pair, at its second pose's time.
Time is in seconds from the truth's first time drawn; every line is broken at the gaps of its own
times (``posegraph.plots.gaps``), so no segment spans a dropout.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from .figure import figure, save
from .gaps import broken
from .planes import choose_plane, draw_in_plane, label_plane

__all__ = ["plot_evaluation"]

_TRUTH = "0.15"


def plot_evaluation(
    path: str | os.PathLike,
    runs: Sequence[tuple[str, object]],
    truth: tuple[np.ndarray, np.ndarray],
    rpe_label: str = "RPE",
    plane: str = "auto",
    title: str = "",
) -> None:
    """One PNG of several estimates against one ground truth.

    ``runs``: (label, ``posegraph.trajectory.metrics.Errors``) per estimate (its ``times``, ``aligned``,
    ``ape_*_each``, ``rpe_times``, ``rpe_*_each`` and stats are drawn); ``truth``: (times (n,) s,
    poses (n, 4, 4)) of the ground truth to draw; ``rpe_label``: the RPE panels' name ("RPE 1 s");
    ``plane``: 'xy', 'xz', 'yz' or 'auto'.
    """
    fig = figure(figsize=(17, 9), dpi=100)
    grid = fig.add_gridspec(2, 3, width_ratios=(1.25, 1, 1))
    t_gt, p_gt = truth
    name = choose_plane(p_gt[:, :3, 3], plane)
    ax = fig.add_subplot(grid[:, 0])
    draw_in_plane(ax, t_gt, p_gt, name, color=_TRUTH, lw=1.0, ls="--", label="ground truth")
    for k, (label, e) in enumerate(runs):
        draw_in_plane(ax, e.times, e.aligned, name, color=f"C{k % 10}", lw=0.9, label=label)
    label_plane(ax, name)
    ax.legend(loc="best", fontsize=8)
    t0 = float(t_gt[0]) if len(t_gt) else min(float(e.times[0]) for _, e in runs)
    panels = {
        (0, 1): ("APE translation", "error [m]", "times", "ape_trans_each", "ape_trans", "m"),
        (1, 1): ("APE rotation", "error [deg]", "times", "ape_rot_each", "ape_rot", "deg"),
        (0, 2): (f"{rpe_label} translation", "error [m]", "rpe_times", "rpe_trans_each", "rpe_trans", "m"),
        (1, 2): (f"{rpe_label} rotation", "error [deg]", "rpe_times", "rpe_rot_each", "rpe_rot", "deg"),
    }
    for (row, col), (heading, unit_label, times, each, stats, unit) in panels.items():
        axe = fig.add_subplot(grid[row, col])
        for k, (label, e) in enumerate(runs):
            _draw_series(axe, getattr(e, times) - t0, getattr(e, each), getattr(e, stats), label, unit, f"C{k % 10}")
        axe.set_title(heading)
        axe.set_ylabel(unit_label)
        axe.set_xlabel("time [s]")
        axe.grid(alpha=0.3)
        if axe.get_legend_handles_labels()[0]:
            axe.legend(loc="upper right", fontsize=8)
    save(fig, path, title)


def _draw_series(ax, t: np.ndarray, values: np.ndarray, stats, label: str, unit: str, colour: str) -> None:
    """One error series over time, broken at its gaps; its RMSE in the legend (a dotted line at it)."""
    if np.asarray(values).size == 0:
        ax.plot([], [], color=colour, label=f"{label}: no pairs")
        return
    tb, vb = broken(t, values)
    ax.plot(
        tb,
        vb,
        color=colour,
        lw=0.7,
        marker="." if len(t) < 60 else None,
        ms=3,
        label=f"{label}: RMSE {stats.rmse:.4g} {unit}",
    )
    ax.axhline(stats.rmse, color=colour, lw=0.6, ls=":")
