"""Pose graphs: the model (``PoseGraph``), graph algorithms, synthetic graphs with ground truth."""

from . import synthetic
from .algorithms import compose_from_edges, connected_components
from .model import PoseGraph

__all__ = ["PoseGraph", "connected_components", "compose_from_edges", "synthetic"]
