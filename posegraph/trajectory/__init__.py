"""Trajectories: the model (``Trajectory``), synthetic motions with noise, and metrics (APE, RPE).

The file formats are in ``posegraph.io.trajectory``; smoothing in ``posegraph.smoothing``.
"""

from . import metrics, motions
from .metrics import ALIGNMENTS, Errors, Stats, associate, evaluate
from .model import Trajectory

__all__ = ["Trajectory", "evaluate", "associate", "ALIGNMENTS", "Errors", "Stats", "metrics", "motions"]
