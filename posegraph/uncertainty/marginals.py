"""Marginal covariances of a pose graph's poses, in any chart, and of the relative pose of two.

What is computed: the graph's edges linearised at the given poses, whitened
(3D: the sheet's batched between factors, their left Jacobians made right ones,
``H_right = H_left Ad(T)``, order ``[rho, phi]``; 2D: GTSAM's built-in
``BetweenFactorPose2``, right, ``[x, y, theta]``), the gauge poses left out
(held fixed, as the solver holds them); GTSAM orders (COLAMD) and eliminates
the system (multifrontal) into a Bayes tree; one pass down the tree
(``tree.all_marginals``) gives each pose's block of ``(J^T J)^-1``; and
``posegraph.conventions`` turns it into the chart asked for,
``Sigma_b = M_ab(T) Sigma_a M_ab(T)^T``.

Why right Jacobians inside: they do not depend on where the world's origin is
(a left Jacobian holds ``Ad(T_i^-1)``, which grows with the distance from it),
so the elimination is as well conditioned 1 km from the origin as at it, and
the gtsam chart is a reordering of the result, the barfoot chart one product
with ``Ad(T)``.

Gauge: the gauge poses (``PoseGraph.gauge_vertices()``: one per connected
component, or the file's FIX vertices) are held fixed, so their covariance is
zero and every other covariance is relative to them: the uncertainty of a pose
given that the gauge pose is exactly where it is.  Poses far from the gauge
are uncertain because the path to the gauge is long, not because they are
poorly measured; the covariance of a relative pose ``T_i^-1 T_j`` does not
depend on the choice of gauge (``joint`` / ``joint_marginal``).

Relative pose (``relative_covariance``): with left perturbations (barfoot)
``d_i``, ``d_j``, to first order ``T_ij = T_i^-1 T_j`` moves by
``d_ij = Ad(T_i^-1) (d_j - d_i)``, so

    Sigma_ij = Ad(T_i^-1) (Sigma_ii - Sigma_ij' - Sigma_ji' + Sigma_jj) Ad(T_i^-1)^T

(primes: the cross blocks of the joint); with right ones, ``delta_ij = delta_j -
Ad(T_ij^-1) delta_i``.  Both are the same covariance in two charts.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import gtsam
import numpy as np
from numpy.typing import ArrayLike

from factors.loss import RobustLoss
from posegraph.conventions import charts as ch
from posegraph.graph import PoseGraph
from posegraph.lie import se3
from posegraph.lie.rotations import homogeneous_inverse
from posegraph.optimizer.problem import between_factors

from . import tree as _tree

__all__ = [
    "JointMarginal",
    "PoseMarginals",
    "marginals",
    "joint_marginal",
    "relative_covariance",
    "position_covariances",
    "INTERNAL_CHART",
]

INTERNAL_CHART = ch.CHARTS["sophus"]
"""The chart of the eliminated system: right perturbation, translation first (GTSAM's Pose2 chart in 2D)."""


class JointMarginal(NamedTuple):
    """The joint of two poses and the covariance of their relative pose, in ``chart``.

    Attributes:
        joint: (2k, 2k) ``[[Sigma_ii, Sigma_ij], [Sigma_ji, Sigma_jj]]`` (k = 6, or 3 in 2D), each pose's
            perturbation in the chart at that pose.
        relative: (k, k) covariance of ``T_i^-1 T_j``, in the chart at that relative pose.
        chart: the chart's name.
    """

    joint: np.ndarray
    relative: np.ndarray
    chart: str


def _tangent_map(a: ch.Chart, b: ch.Chart, t: np.ndarray) -> np.ndarray:
    return ch.tangent_map(a, b, t) if t.shape[-1] == 4 else ch.tangent_map_se2(a, b, t)


def _convert(sigma: np.ndarray, a: ch.Chart, b: ch.Chart, t: np.ndarray) -> np.ndarray:
    if t.shape[-1] == 4:
        return ch.convert_covariance(sigma, a, b, t)
    return ch.convert_covariance_se2(sigma, a, b, t)


def _adjoint(t: np.ndarray) -> np.ndarray:
    return se3.adjoint(t) if t.shape[-1] == 4 else ch.adjoint_se2(t)


def _joint_map(a: ch.Chart, b: ch.Chart, ti: np.ndarray, tj: np.ndarray) -> np.ndarray:
    """blockdiag(M_ab(T_i), M_ab(T_j)) (2k, 2k)."""
    k = 6 if ti.shape[-1] == 4 else 3
    m = np.zeros((2 * k, 2 * k))
    m[:k, :k] = _tangent_map(a, b, ti)
    m[k:, k:] = _tangent_map(a, b, tj)
    return m


def relative_covariance(joint: ArrayLike, ti: ArrayLike, tj: ArrayLike, chart: str = "barfoot") -> np.ndarray:
    """Covariance (k, k) of ``T_i^-1 T_j`` from the joint (2k, 2k) of two poses (4, 4) or (3, 3), both in
    ``chart`` (see the module docstring for the formula); first order in the perturbations."""
    c = ch.chart(chart)
    ti, tj = np.asarray(ti, dtype=float), np.asarray(tj, dtype=float)
    k = 6 if ti.shape[-1] == 4 else 3
    m = _joint_map(c, INTERNAL_CHART, ti, tj)
    right = m @ np.asarray(joint, dtype=float) @ m.T
    rel = homogeneous_inverse(ti) @ tj
    # right perturbations: delta_ij = delta_j - Ad(T_ij^-1) delta_i
    a = np.concatenate([-_adjoint(homogeneous_inverse(rel)), np.eye(k)], axis=1)
    out = _convert(a @ right @ a.T, INTERNAL_CHART, c, rel)
    return 0.5 * (out + out.T)


def position_covariances(cov: ArrayLike, poses: ArrayLike, chart: str = "barfoot") -> np.ndarray:
    """World-frame covariances (n, d, d) of the positions of poses (n, d+1, d+1), from their pose
    covariances (n, k, k) in ``chart``: ``C Sigma_vv C^T`` in the right chart (``T exp(d^)`` moves
    the position by ``C rho`` to first order)."""
    poses = np.asarray(poses, dtype=float)
    d = poses.shape[-1] - 1
    right = _convert(np.asarray(cov, dtype=float), ch.chart(chart), INTERNAL_CHART, poses)[..., :d, :d]
    rot = poses[..., :d, :d]
    return rot @ right @ np.swapaxes(rot, -1, -2)


# ------------------------------------------------------------ the linear system ---


def _blocks_3d(graph: PoseGraph, poses: np.ndarray, loss: RobustLoss | None) -> np.ndarray:
    """Whitened right-chart Jacobians (m, 2, 6, 6) of the edges, the sheet's order: H_left Ad(T)."""
    lin = between_factors(graph, loss).linearize(poses)
    return lin.jacobians @ se3.adjoint(poses[lin.keys])


def _blocks_2d(graph: PoseGraph, poses: np.ndarray, loss: RobustLoss | None) -> np.ndarray:
    """Whitened Jacobians (m, 2, 3, 3) of GTSAM's BetweenFactorPose2 (right, [x, y, theta]), read in one
    call from the linearised graph's sparse Jacobian (1-based triplets, 3 rows per edge in edge order,
    3 columns per key in sorted key order, then b)."""
    from posegraph.bridge import to_gtsam

    edges, values = to_gtsam(graph.with_poses(poses), loss=loss)
    rows, cols, vals = edges.linearize(values).sparseJacobian_()
    rows, cols = rows.astype(np.intp) - 1, cols.astype(np.intp) - 1
    ids = np.asarray(graph.ids)
    keys = np.unique(np.concatenate([ids[graph.edge_i], ids[graph.edge_j]]))
    inside = cols < 3 * keys.size
    rows, cols, vals = rows[inside], cols[inside], vals[inside]
    edge = rows // 3
    slot = (keys[cols // 3] != ids[graph.edge_i][edge]).astype(np.intp)
    blocks = np.zeros((graph.num_edges, 2, 3, 3))
    np.add.at(blocks, (edge, slot, rows % 3, cols % 3), vals)
    return blocks


def _factor_graph(var_keys: np.ndarray, blocks: np.ndarray, dim: int) -> gtsam.GaussianFactorGraph:
    """JacobianFactors (b = 0) on the free variables: two keys, or one where the other pose is fixed;
    factors on fixed poses only, and self-loops (constant), are left out."""
    graph = gtsam.GaussianFactorGraph()
    unit, zero = gtsam.noiseModel.Unit.Create(dim), np.zeros(dim)
    a, b = var_keys[:, 0], var_keys[:, 1]
    pair = np.flatnonzero((a >= 0) & (b >= 0) & (a != b))
    for r, ka, kb in zip(pair.tolist(), a[pair].tolist(), b[pair].tolist()):
        graph.push_back(gtsam.JacobianFactor(ka, blocks[r, 0], kb, blocks[r, 1], zero, unit))
    for slot in (0, 1):
        single = np.flatnonzero((var_keys[:, slot] >= 0) & (var_keys[:, 1 - slot] < 0))
        for r, key in zip(single.tolist(), var_keys[single, slot].tolist()):
            graph.push_back(gtsam.JacobianFactor(key, blocks[r, slot], zero, unit))
    return graph


def _eliminate(factors: gtsam.GaussianFactorGraph, count: int) -> gtsam.GaussianBayesTree:
    """GTSAM's COLAMD ordering and multifrontal elimination; ValueError for a singular system."""
    if len(factors.keyVector()) != count:
        raise ValueError("a free pose touches no edge: its marginal is unbounded (fix it, or add its edges)")
    try:
        return factors.eliminateMultifrontal(gtsam.Ordering.ColamdGaussianFactorGraph(factors))
    except RuntimeError as exc:  # GTSAM's IndeterminantLinearSystemException
        if "ndetermina" in str(exc):
            raise ValueError(f"the linearised graph is singular, so the marginals are unbounded: {exc}") from None
        raise


def _gauge(graph: PoseGraph, gauge: Sequence[int] | None) -> np.ndarray:
    """The fixed vertex indices; ValueError if a connected component has none (its covariance is unbounded)."""
    fixed = graph.gauge_vertices() if gauge is None else np.unique(np.asarray(gauge, dtype=np.intp))
    if fixed.size and (fixed.min() < 0 or fixed.max() >= graph.num_vertices):
        raise ValueError(f"gauge: vertex indices must be in 0 .. {graph.num_vertices - 1}")
    labels = graph.components()
    loose = np.setdiff1d(np.unique(labels), labels[fixed])
    if loose.size:
        first = int(np.flatnonzero(labels == loose[0])[0])
        raise ValueError(
            f"gauge: {loose.size} connected component(s) hold no fixed pose (the first has vertex id "
            f"{graph.ids[first]}), so their marginals are unbounded"
        )
    return fixed


# ------------------------------------------------------------------- the API ---


class PoseMarginals:
    """A graph linearised at ``poses`` and eliminated once by GTSAM: marginals of any poses, in any chart.

    ``poses``: (n, d+1, d+1), default the graph's; ``loss``: the robust loss of the solve, whose weights at
    the poses enter as in ``gtsam.Marginals``; ``gauge``: vertex indices held fixed (default
    ``graph.gauge_vertices()``, as ``solve``).  Covariances are (k, k) with k = 6 (3D) or 3 (2D).
    """

    def __init__(
        self,
        graph: PoseGraph,
        poses: ArrayLike | None = None,
        loss: RobustLoss | None = None,
        gauge: Sequence[int] | None = None,
    ) -> None:
        poses = graph.poses if poses is None else np.asarray(poses, dtype=float)
        if poses.shape != graph.poses.shape:
            raise ValueError(f"poses must have shape {graph.poses.shape}, got {poses.shape}")
        self.graph, self.poses, self.dim = graph, poses, graph.tangent_dim
        self.gauge = _gauge(graph, gauge)
        free = np.ones(graph.num_vertices, dtype=bool)
        free[self.gauge] = False
        self._variable = np.full(graph.num_vertices, -1, dtype=np.intp)
        self._variable[free] = np.arange(int(free.sum()))
        self._count = int(free.sum())
        self._tree = None
        if self._count:
            blocks = (_blocks_3d if graph.dim == 3 else _blocks_2d)(graph, poses, loss)
            var_keys = self._variable[np.stack([graph.edge_i, graph.edge_j], axis=1)]
            self._tree = _eliminate(_factor_graph(var_keys, blocks, self.dim), self._count)
        self._all: np.ndarray | None = None

    def indices(self, ids: ArrayLike | None = None) -> np.ndarray:
        """Vertex indices (r,) of vertex ids as in the file (``graph.ids``); None: every vertex."""
        if ids is None:
            return np.arange(self.graph.num_vertices)
        ids = np.atleast_1d(np.asarray(ids))
        if ids.ndim != 1 or (ids.size and not np.issubdtype(ids.dtype, np.integer)):
            raise ValueError("ids must be integer vertex ids (graph.ids)")
        known = np.asarray(self.graph.ids)
        order = np.argsort(known, kind="stable")
        pos = np.minimum(np.searchsorted(known[order], ids), known.size - 1)
        bad = known[order][pos] != ids if known.size else np.ones(ids.size, dtype=bool)
        if bad.any():
            raise ValueError(f"no vertex with id {ids[np.argmax(bad)]}")
        return order[pos]

    def _internal(self) -> np.ndarray:
        """(n, k, k) every vertex's covariance in INTERNAL_CHART (zero at the gauge), computed once."""
        if self._all is None:
            out = np.zeros((self.graph.num_vertices, self.dim, self.dim))
            if self._tree is not None:
                free = self._variable >= 0
                out[free] = _tree.all_marginals(self._tree, self._count, self.dim)[self._variable[free]]
            self._all = out
        return self._all

    def covariances(self, ids: ArrayLike | None = None, chart: str = "barfoot") -> np.ndarray:
        """(r, k, k) marginal covariances of the vertices ``ids`` (default all, in vertex order), each in
        ``chart`` at its pose."""
        target = ch.chart(chart)
        index = self.indices(ids)
        return _convert(self._internal()[index], INTERNAL_CHART, target, self.poses[index])

    def _joint_internal(self, i: int, j: int) -> np.ndarray:
        k, (vi, vj) = self.dim, self._variable[[i, j]].tolist()
        out = np.zeros((2 * k, 2 * k))
        if vi >= 0 and vj >= 0:
            out[...] = _tree.joint_marginal(self._tree, vi, vj, k)
        elif vi >= 0 or vj >= 0:
            block = slice(0, k) if vi >= 0 else slice(k, 2 * k)
            out[block, block] = _tree.joint_marginal(self._tree, max(vi, vj), max(vi, vj), k)[:k, :k]
        return out

    def joint(self, i: int, j: int, chart: str = "barfoot") -> JointMarginal:
        """The joint (2k, 2k) of vertices ``i`` and ``j`` (vertex indices, as ``PoseGraph.edge_i`` /
        ``edge_j``) and the covariance (k, k) of ``T_i^-1 T_j``, in ``chart``."""
        target = ch.chart(chart)
        n = self.graph.num_vertices
        if not all(isinstance(v, (int, np.integer)) and 0 <= v < n for v in (i, j)):
            raise ValueError(f"i and j must be vertex indices in 0 .. {n - 1}, got {i!r} and {j!r}")
        ti, tj = self.poses[i], self.poses[j]
        m = _joint_map(INTERNAL_CHART, target, ti, tj)
        joint = m @ self._joint_internal(int(i), int(j)) @ m.T
        joint = 0.5 * (joint + joint.T)
        return JointMarginal(joint, relative_covariance(joint, ti, tj, target.name), target.name)


def marginals(
    graph: PoseGraph,
    poses: ArrayLike | None = None,
    chart: str = "barfoot",
    ids: ArrayLike | None = None,
    *,
    loss: RobustLoss | None = None,
    gauge: Sequence[int] | None = None,
) -> np.ndarray:
    """Marginal covariances (r, k, k) of the poses with vertex ids ``ids`` (default all, vertex order) at
    ``poses`` (default the graph's), in ``chart`` (barfoot: left, [rho, phi]; gtsam: right, [omega, v];
    sophus = manif = jaxlie: right, [v, omega]; left-rot: left, [omega, v]; 2D: [x, y, theta] but for
    left-rot).  The gauge poses' are zero: the others are relative to them (see the module docstring)."""
    ch.chart(chart)  # an unknown name fails before any work
    return PoseMarginals(graph, poses, loss=loss, gauge=gauge).covariances(ids, chart)


def joint_marginal(
    graph: PoseGraph,
    poses: ArrayLike | None,
    i: int,
    j: int,
    chart: str = "barfoot",
    *,
    loss: RobustLoss | None = None,
    gauge: Sequence[int] | None = None,
) -> JointMarginal:
    """The joint (2k, 2k) of vertices ``i`` and ``j`` (vertex indices) at ``poses`` and the covariance of
    ``T_i^-1 T_j`` (what gating a loop closure between them needs), in ``chart``; see ``marginals``."""
    ch.chart(chart)
    return PoseMarginals(graph, poses, loss=loss, gauge=gauge).joint(i, j, chart)
