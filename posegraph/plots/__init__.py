"""Figures as PNG (matplotlib's object API, no pyplot state): optimisation and smoothing plots.

matplotlib is imported only when a figure is drawn.
"""

from .graph import plot_cost_curves, plot_optimization
from .trajectory import plot_smoothing

__all__ = ["plot_optimization", "plot_cost_curves", "plot_smoothing"]
