"""The least-squares problem of a pose graph: its edges as the sheet's factors, and its cost.

Costs are GTSAM's: ``0.5 sum e^T Omega e`` (or the robust loss), the graph's
edges plus any extra factor sets over the same vertex indices.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from factors import BetweenFactors, FactorSet
from factors.loss import RobustLoss
from posegraph.graph import PoseGraph

__all__ = ["between_factors", "graph_cost"]


def between_factors(graph: PoseGraph, loss: RobustLoss | None = None) -> BetweenFactors:
    """The graph's edges as the sheet's batched between factors (3D)."""
    return BetweenFactors(
        i=graph.edge_i, j=graph.edge_j, measured=graph.measured, sqrt_information=graph.sqrt_information(), loss=loss
    )


def graph_cost(
    graph: PoseGraph,
    poses: np.ndarray | None = None,
    loss: RobustLoss | None = None,
    factors: Sequence[FactorSet] = (),
) -> float:
    """GTSAM's cost of the graph's edges (and of ``factors``) at ``poses`` (default: the graph's)."""
    poses = graph.poses if poses is None else poses
    if graph.dim == 3:
        return between_factors(graph, loss).cost(poses) + float(sum(f.cost(poses) for f in factors))
    from posegraph.bridge import to_gtsam

    edges, values = to_gtsam(graph.with_poses(poses), loss=loss)
    return float(edges.error(values))
