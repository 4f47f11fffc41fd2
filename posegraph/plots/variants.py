"""The convention variants of one graph (``posegraph.conventions.variants``): cost per iteration and distance
from the optimum, as one PNG."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from .figure import figure, save

if TYPE_CHECKING:
    from ..conventions.variants import Comparison

__all__ = ["plot_variants"]


def plot_variants(path: str | os.PathLike, comparison: Comparison, title: str = "") -> None:
    """Left: every variant's cost per iteration (log scale).  Right: each variant's final rotation RMSE
    (rad) and translation RMSE (m) from the reference optimum, as bars on a log scale (a zero, the
    reference's own, as the label 0).  One PNG written atomically."""
    from .graph import draw_cost_curves

    fig = figure(figsize=(13, 4.8), dpi=110)
    costs, bars = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    curves = {v.name: [h.cost for h in v.result.history] for v in comparison.variants}
    labels = {
        v.name: f"{v.name} ({len(v.result.history) - 1} it, {v.result.final_cost:.10g}, {v.result.termination})"
        for v in comparison.variants
    }
    draw_cost_curves(costs, curves, labels)
    costs.set_title(f"cost per iteration (start {comparison.init})")

    x = np.arange(len(comparison.variants))
    rmse = np.array([[v.rot_rmse, v.trans_rmse] for v in comparison.variants], dtype=float)  # (k, 2)
    positive = rmse[rmse > 0]
    bottom = 0.1 * positive.min() if positive.size else 1e-16
    for col, (offset, label) in enumerate(((-0.2, "rotation RMSE (rad)"), (0.2, "translation RMSE (m)"))):
        drawn = rmse[:, col] > 0
        bars.bar(x[drawn] + offset, rmse[drawn, col], width=0.4, bottom=bottom, label=label)
        for k in np.flatnonzero(~drawn):  # zero (the reference itself): a label, no bar
            bars.text(x[k] + offset, bottom, "0", ha="center", va="bottom", fontsize=8)
    bars.set_yscale("log")
    bars.set_ylim(bottom=bottom)
    bars.set_xticks(x, [v.name for v in comparison.variants], rotation=30, ha="right", fontsize=8)
    bars.set_ylabel("RMSE from the exact optimum (log scale)")
    bars.set_title("final poses against the exact variant's")
    bars.grid(alpha=0.3, axis="y", which="both")
    bars.legend(loc="best", fontsize=8)
    save(fig, path, title)
