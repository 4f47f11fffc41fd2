"""The least-squares problem of a pose graph: its edges as the sheet's factors, and its cost.

Costs are GTSAM's: ``0.5 sum e^T Omega e`` (or the robust loss), the graph's
edges plus any extra factor sets over the same vertex indices.  A cost that is
not finite (an overflow: a pose or measurement far too large for its
information) is an input error naming the edge to blame (:func:`cost_error`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from factors import BetweenFactors, FactorSet
from factors.loss import RobustLoss
from posegraph.errors import InputError
from posegraph.graph import PoseGraph
from posegraph.lie.rotations import homogeneous_inverse, se2_log

__all__ = ["between_factors", "edge_r2", "graph_cost", "edge_costs", "cost_error"]


def between_factors(graph: PoseGraph, loss: RobustLoss | None = None) -> BetweenFactors:
    """The graph's edges as the sheet's batched between factors (3D)."""
    return BetweenFactors(
        i=graph.edge_i, j=graph.edge_j, measured=graph.measured, sqrt_information=graph.sqrt_information(), loss=loss
    )


def edge_r2(graph, poses: np.ndarray | None = None) -> np.ndarray:
    """Squared whitened residuals ``e^T Omega e`` (m,) of the graph's edges at ``poses`` (default the graph's);
    3D the sheet's between residual, 2D GTSAM's ``Pose2`` between error (``Logmap(Z^-1 T_i^-1 T_j)``)."""
    poses = graph.poses if poses is None else np.asarray(poses, dtype=float)
    if graph.dim == 3:
        e = between_factors(graph).residuals(poses)
    else:
        e = se2_log(homogeneous_inverse(poses[graph.edge_i] @ graph.measured) @ poses[graph.edge_j])
    return np.einsum("mi,mij,mj->m", e, graph.information, e)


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
    return float(np.sum(edge_costs(graph, poses, loss)))


def edge_costs(graph: PoseGraph, poses: np.ndarray | None = None, loss: RobustLoss | None = None) -> np.ndarray:
    """The cost of each edge (m,) at ``poses`` (default: the graph's), GTSAM's convention."""
    poses = graph.poses if poses is None else poses
    with np.errstate(all="ignore"):
        if graph.dim == 3:
            return between_factors(graph, loss).costs(poses)
        r2 = edge_r2(graph, poses)  # GTSAM's Pose2 between error, in numpy
        return 0.5 * r2 if loss is None else loss.loss(np.sqrt(r2))


def cost_error(
    graph: PoseGraph,
    poses: np.ndarray | None,
    where: str,
    loss: RobustLoss | None = None,
    factors: Sequence[FactorSet] = (),
) -> InputError:
    """The InputError for a cost that is not finite at ``poses`` (``where``: "the file's poses", ...),
    naming the first edge whose own cost is not finite (file:line when the graph was read), else the
    extra factors, else the largest edge (the sum overflowed)."""
    costs = edge_costs(graph, poses, loss)
    bad = np.flatnonzero(~np.isfinite(costs))
    source = graph.source or "graph"
    if not bad.size and factors:
        with np.errstate(all="ignore"):
            if not np.isfinite(sum(f.cost(graph.poses if poses is None else poses) for f in factors)):
                return InputError(source, None, f"the extra factors' cost at {where} is not finite")
    k = int(bad[0]) if bad.size else int(np.argmax(costs))
    lines = graph.edge_lines
    line = int(lines[k]) if lines is not None and len(lines) == graph.num_edges and lines[k] > 0 else None
    ids = np.asarray(graph.ids)
    what = "is not finite" if bad.size else f"({costs[k]:.3g}) makes the total overflow"
    return InputError(
        source,
        line,
        f"the cost of edge {ids[graph.edge_i[k]]} -> {ids[graph.edge_j[k]]} at {where} {what}: "
        "a pose or measurement too large for its information",
    )
