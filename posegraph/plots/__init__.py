"""Figures as PNG (matplotlib's object API, no pyplot state): optimisation, smoothing and evaluation plots.

matplotlib is imported only when a figure is drawn.
"""

from .evaluation import plot_evaluation
from .graph import plot_cost_curves, plot_optimization
from .trajectory import plot_smoothing

__all__ = ["plot_optimization", "plot_cost_curves", "plot_smoothing", "plot_evaluation"]
