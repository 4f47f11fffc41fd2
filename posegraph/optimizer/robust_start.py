"""A start for GNC robust to outlier edges: GNC with the TLS loss on the chordal relaxation.

The chordal guess (``initialise.chordal``) is a linear least-squares problem over every edge, so a
false loop closure pulls it as hard as a true one.  Here its rotation step is solved with graduated
non-convexity instead, the schedule of :mod:`posegraph.optimizer.gnc` on linear solves:

1. the relaxed rotations with every weight 1; ``r2_k = kappa_k |R_j - R_i Z_k|_F^2`` at their
   projections onto SO(d) (``kappa_k`` the chordal rotation weight: for small angles and isotropic
   information ``r2 = theta^2 / sigma^2``, the rotation part of the whitened residual);
2. ``mu0`` from those residuals (``gnc.initial_mu``), then repeat: TLS weights (``gnc.tls_weights``),
   known inliers at 1; the relaxation again with ``kappa_k`` scaled by the weights; until the weights
   are binary (within ``weights_tol``), the weighted cost changes by less than ``relative_cost_tol``,
   or ``max_iterations`` stages; ``mu <- mu_step mu`` (the ``GncParams`` of the run);
3. the chordal translations with the edges kept (weight >= 0.5) only.

The threshold on ``r2`` is the GNC threshold scaled to the rotation's degrees of freedom,
``c2 chi2_inv(0.99, r) / chi2_inv(0.99, f)`` with ``r, f = 3, 6`` (3D) or ``1, 3`` (2D): 11.3449 and 6.6349 at
the defaults.  The linear solves hold the edges of nonzero weight and a spanning forest of all edges, the
forest's rejected edges at weight ``FLOOR`` so that a vertex held only by rejected edges stays determinate;
they are rebuilt as GNC's solver is (``gnc.REBUILD_ZEROS``).  The weights are a start only: GNC on the full
problem decides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from posegraph.graph import PoseGraph
from posegraph.graph.algorithms import tree_edges

from .gnc import (
    CHI2_99,
    COST_FLOOR,
    MU_MIN,
    REBUILD_ZEROS,
    GncParams,
    edge_dof,
    initial_mu,
    tls_weights,
    weights_binary,
)
from .initialise import EdgeSystem, chordal, chordal_rotations, rotation_weights

__all__ = [
    "FLOOR",
    "RobustStart",
    "rotation_threshold",
    "rotation_r2",
    "robust_chordal",
    "forest_edges",
    "kept_chordal",
]

FLOOR = 1e-9  # the weight a rejected edge keeps in the linear solves


@dataclass(frozen=True)
class RobustStart:
    """Start poses (n, d+1, d+1), the rotation stage's weights (m,) and its stage count."""

    poses: np.ndarray
    weights: np.ndarray
    stages: int


def rotation_threshold(c2: float, dim: int) -> float:
    """The threshold on the chordal rotation residual for GNC's ``c2`` on a graph of ``dim`` 2 or 3."""
    return c2 * CHI2_99[3 if dim == 3 else 1] / CHI2_99[edge_dof(dim)]


def rotation_r2(graph: PoseGraph, rotations: np.ndarray, kappa: np.ndarray | None = None) -> np.ndarray:
    """``kappa_k |R_j - R_i Z_k|_F^2`` (m,) at rotations (n, d, d)."""
    d = graph.dim
    kappa = rotation_weights(graph) if kappa is None else kappa
    diff = rotations[graph.edge_j] - rotations[graph.edge_i] @ graph.measured[:, :d, :d]
    return kappa * np.einsum("kab,kab->k", diff, diff)


class _Rotations:
    """The rotation relaxation over the edges of nonzero weight and a spanning forest of all edges (rejected
    forest edges at ``FLOOR``: every vertex stays determinate), rebuilt when that set changes as
    ``gnc._Problem`` rebuilds its solver: rejected edges between far-apart poses stop filling in."""

    def __init__(self, graph: PoseGraph, free: np.ndarray) -> None:
        self.graph, self.free = graph, free
        self.forest = forest_edges(graph, free)
        self.inside: np.ndarray | None = None

    def solve(self, weights: np.ndarray) -> np.ndarray | None:
        """The projected rotations (n, d, d) at ``weights`` (m,), the held ones the file's; None if singular."""
        active = (weights > 0) | self.forest
        if (
            self.inside is None
            or (active & ~self.inside).any()
            or (~active[self.inside]).sum() > REBUILD_ZEROS * (self.inside.sum())
        ):
            self.inside = active
            self.sub = self.graph.with_edges(active)
            self.system = EdgeSystem(
                self.graph.num_vertices, self.graph.dim, self.free, self.sub.edge_i, self.sub.edge_j
            )
        w = np.maximum(weights[self.inside], FLOOR)
        rotations = chordal_rotations(self.sub, self.system, None, w)
        if rotations is not None:
            d = self.graph.dim
            rotations[~self.free] = self.graph.poses[~self.free, :d, :d]
        return rotations

    def translations(self, weights: np.ndarray, known: np.ndarray, rotations: np.ndarray, anchors) -> np.ndarray:
        """The chordal poses (n, d+1, d+1) with ``rotations`` over the kept edges (weight >= 0.5) and ``known``."""
        kept = weights >= 0.5
        kept[known] = True
        return kept_chordal(self.graph, anchors, kept, rotations, self.forest)


def forest_edges(graph: PoseGraph, free: np.ndarray) -> np.ndarray:
    """(m,) mask of a spanning forest of the edges, rooted at the vertices not ``free``."""
    held = np.flatnonzero(~free)
    order = np.concatenate([held, np.flatnonzero(free)])
    position = np.empty(graph.num_vertices, dtype=np.intp)
    position[order] = np.arange(order.size)
    return tree_edges(graph.num_vertices, held.size, position[graph.edge_i], position[graph.edge_j])


def kept_chordal(
    graph: PoseGraph,
    anchors: np.ndarray,
    kept: np.ndarray,
    rotations: np.ndarray | None = None,
    forest: np.ndarray | None = None,
) -> np.ndarray:
    """The chordal guess (n, d+1, d+1) over the edges ``kept`` (m,) bool only (``rotations`` given: its
    translation step only); the ``anchors`` keep their poses.  The other edges of a spanning forest
    (``forest``, None: :func:`forest_edges`) stay in at weight ``FLOOR``, so that a vertex held by no kept
    edge is still determinate."""
    if forest is None:
        free = np.ones(graph.num_vertices, dtype=bool)
        free[anchors] = False
        forest = forest_edges(graph, free)
    keep = np.flatnonzero(kept | forest)
    return chordal(graph.with_edges(keep), anchors, None, np.where(kept[keep], 1.0, FLOOR), rotations)


def robust_chordal(
    graph: PoseGraph, anchors: np.ndarray, known: np.ndarray, gnc: GncParams | None = None
) -> RobustStart:
    """GNC-TLS on the chordal rotations, then the chordal translations over the kept edges.

    ``anchors``: the vertices that keep their poses; ``known`` (k,): edge indices held at weight 1;
    ``gnc``: the threshold (on the full whitened residual, scaled by :func:`rotation_threshold`) and the
    schedule (None: the defaults).  Poses non-finite where a system is singular (the caller checks)."""
    gnc = GncParams() if gnc is None else gnc
    d, n, m = graph.dim, graph.num_vertices, graph.num_edges
    free = np.ones(n, dtype=bool)
    free[anchors] = False
    relaxation = _Rotations(graph, free)
    kappa = rotation_weights(graph)
    c2_rot = rotation_threshold(gnc.c2(d), d)
    weights = np.ones(m)
    rotations = relaxation.solve(weights)
    stages = 0
    if rotations is None:
        return RobustStart(np.full_like(graph.poses, np.nan), weights, stages)
    r2 = rotation_r2(graph, rotations, kappa)
    mu = initial_mu(r2, c2_rot)
    prev: float | None = None
    while mu >= MU_MIN and stages < gnc.max_iterations:
        trial = tls_weights(r2, mu, c2_rot)
        trial[known] = 1.0
        nxt = relaxation.solve(trial)
        if nxt is None:  # singular: the last solved weights and rotations stand
            break
        weights, rotations, stages = trial, nxt, stages + 1
        r2 = rotation_r2(graph, rotations, kappa)
        cost = float(weights @ r2)
        if weights_binary(weights, gnc.weights_tol):
            break
        if prev is not None and abs(cost - prev) < gnc.relative_cost_tol * max(prev, COST_FLOOR):
            break
        prev, mu = cost, mu * gnc.mu_step
    return RobustStart(relaxation.translations(weights, known, rotations, anchors), weights, stages)
