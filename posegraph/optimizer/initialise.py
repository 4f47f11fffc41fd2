"""Initial guesses: the file's poses, a spanning tree of the edges, or the chordal relaxation.

Chordal (as SE-Sync and GTSAM's ``InitializePose3`` do, but with isotropic
weights so that it never meets an indeterminate system on a connected graph):

1. Rotations: minimise ``sum_k kappa_k |R_j - R_i Z_k|_F^2`` over unconstrained
   d x d matrices, the anchors held at their poses' rotations, a linear least
   squares problem in ``vec(R)`` (row-major: ``vec(R_i Z) = (1 kron Z^T) vec(R_i)``)
   solved by GTSAM's sparse elimination; then project each result onto SO(d)
   (nearest rotation by SVD).  ``kappa_k = dof / (2 tr(Sigma_R,k))`` with
   ``Sigma_R,k`` the inverse of the edge's rotation information block (SE-Sync's
   information-divergence-minimising isotropic weight; dof = 3 in 3D, 1 in 2D).
2. Translations, rotations fixed: minimise ``sum_k |L_k (R_i^T (t_j - t_i) - t_k)|^2``
   with ``L_k^T L_k`` the edge's translation information block.

Both steps batch the per-edge numbers with numpy; the sparse solve is GTSAM's.
"""

from __future__ import annotations

import gtsam
import numpy as np

from posegraph.graph import PoseGraph, compose_from_edges
from posegraph.lie.rotations import nearest_rotation

__all__ = ["rotation_weights", "chordal", "spanning_tree"]


def _solve_linear(
    n: int,
    dim: int,
    free: np.ndarray,
    known: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
    a_i: np.ndarray,
    a_j: np.ndarray,
    b: np.ndarray,
) -> np.ndarray:
    """Least squares for x (n, dim): sum_k |a_i[k] x_i + a_j[k] x_j - b[k]|^2, with x = known where not free."""
    variable = np.full(n, -1, dtype=np.int64)
    variable[free] = np.arange(int(free.sum()))
    unit = gtsam.noiseModel.Unit.Create(b.shape[1])
    # move the known ends to the right-hand side
    b = b - np.where(~free[i], 1.0, 0.0)[:, None] * np.einsum("kab,kb->ka", a_i, known[i])
    b = b - np.where(~free[j], 1.0, 0.0)[:, None] * np.einsum("kab,kb->ka", a_j, known[j])
    graph = gtsam.GaussianFactorGraph()
    vi, vj = variable[i], variable[j]
    for k in range(len(i)):
        if vi[k] >= 0 and vj[k] >= 0 and vi[k] != vj[k]:
            graph.push_back(gtsam.JacobianFactor(int(vi[k]), a_i[k], int(vj[k]), a_j[k], b[k], unit))
        elif vi[k] >= 0 and vj[k] < 0:
            graph.push_back(gtsam.JacobianFactor(int(vi[k]), a_i[k], b[k], unit))
        elif vj[k] >= 0 and vi[k] < 0:
            graph.push_back(gtsam.JacobianFactor(int(vj[k]), a_j[k], b[k], unit))
    x = known.copy()
    if free.any():
        solution = graph.optimize(gtsam.Ordering.ColamdGaussianFactorGraph(graph))
        x[free] = solution.vector().reshape(-1, dim)
    return x


def rotation_weights(graph: PoseGraph) -> np.ndarray:
    """kappa_k = dof / (2 tr(Sigma_R,k)) per edge (m,)."""
    d = graph.dim
    rot = graph.information[:, d:, d:]
    dof = 3 if d == 3 else 1
    return dof / (2.0 * np.trace(np.linalg.inv(rot), axis1=1, axis2=2))


def chordal(graph: PoseGraph, anchors: np.ndarray | None = None) -> np.ndarray:
    """Chordal initial poses (n, d+1, d+1); the anchors (default: the fixed poses, else the first) keep theirs."""
    d = graph.dim
    n = graph.num_vertices
    free = np.ones(n, dtype=bool)
    if anchors is None:
        anchors = np.array(graph.fixed if graph.fixed else [0])
    free[anchors] = False
    i, j = graph.edge_i, graph.edge_j
    eye_d = np.eye(d)
    z_rot = graph.measured[:, :d, :d]
    w = np.sqrt(rotation_weights(graph))[:, None, None]
    # vec(R_i Z) = kron(1, Z^T) vec(R_i) for row-major vec
    a_i = -w * np.einsum("ab,kcd->kadbc", eye_d, z_rot).reshape(-1, d * d, d * d)
    a_j = w * np.broadcast_to(np.eye(d * d), a_i.shape)
    known = graph.poses[:, :d, :d].reshape(n, d * d)
    r = _solve_linear(n, d * d, free, known, i, j, a_i, np.ascontiguousarray(a_j), np.zeros((len(i), d * d)))
    rotations = nearest_rotation(r.reshape(n, d, d))
    rotations[~free] = graph.poses[~free, :d, :d]

    trans_info = graph.information[:, :d, :d]
    l = np.swapaxes(np.linalg.cholesky(trans_info), 1, 2)  # L^T L = Omega_tt
    lr = l @ np.swapaxes(rotations[i], 1, 2)  # L R_i^T
    t = _solve_linear(
        n, d, free, graph.poses[:, :d, d].copy(), i, j, -lr, lr, np.einsum("kab,kb->ka", l, graph.measured[:, :d, d])
    )
    poses = np.zeros_like(graph.poses)
    poses[:, :d, :d] = rotations
    poses[:, :d, d] = t
    poses[:, d, d] = 1.0
    return poses


def spanning_tree(graph: PoseGraph, gauge: np.ndarray) -> np.ndarray:
    """Poses composed along a spanning tree of the edges (n, d+1, d+1), from the gauge vertices.

    The gauge vertices (every FIX vertex, and one vertex of each component without
    one) keep their poses exactly; every other pose is composed along the tree of
    the earliest edges reaching it from them.  On a graph without loop closures
    this is the optimum.
    """
    n = graph.num_vertices
    gauge = np.asarray(gauge, dtype=np.intp)
    order = np.concatenate([gauge, np.setdiff1d(np.arange(n), gauge)])  # the gauge first: compose's known poses
    position = np.empty(n, dtype=np.intp)
    position[order] = np.arange(n)
    tree = compose_from_edges(graph.poses[gauge], n, position[graph.edge_i], position[graph.edge_j], graph.measured)
    out = tree[position]
    out[gauge] = graph.poses[gauge]
    return out
