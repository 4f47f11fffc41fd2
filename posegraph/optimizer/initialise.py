"""Initial guesses: the file's poses, a spanning tree of the edges, or the chordal relaxation.

Chordal (as SE-Sync and GTSAM's ``InitializePose3`` do, but with one isotropic
rotation weight per edge, so that a connected graph never makes the rotation
system singular; for badly scaled information see below):

1. Rotations: minimise ``sum_k kappa_k |R_j - R_i Z_k|_F^2`` over unconstrained
   d x d matrices, the anchors held at their poses' rotations, a linear least
   squares problem; then project each result onto SO(d) (nearest rotation by
   SVD).  Row ``a`` of ``R_j - R_i Z`` is ``r_j^a - Z^T r_i^a`` (``r^a`` the
   rows as columns): the d rows are d separate problems with the same matrix
   and different right-hand sides (from the anchors), so the matrix is
   factored once (``R^T R = A^T A``, GTSAM's sequential elimination of the
   d-dimensional system) and each row solved by two triangular solves,
   ``x = R^-1 R^-T A^T b``.  In 2D one solve does: with ``J`` the quarter
   turn, row 1 of a rotation is ``J`` row 0, and ``J`` commutes with every
   ``Z^T``, so ``J x`` solves row 1's problem when ``x`` solves row 0's (the
   anchors' rows are related by ``J`` too).  ``kappa_k = dof / (2 tr(Sigma_R,k))`` with
   ``Sigma_R,k`` the inverse of the edge's rotation information block (SE-Sync's
   information-divergence-minimising isotropic weight; dof = 3 in 3D, 1 in 2D).
2. Translations, rotations fixed: minimise ``sum_k |L_k (R_i^T (t_j - t_i) - t_k)|^2``
   with ``L_k^T L_k`` the edge's translation information block.

Both steps batch the per-edge numbers with numpy and share one factor graph
(a JacobianFactor per edge, built once, its numbers rewritten in place); the
sparse solves are GTSAM's.

Weak or very unequal information (an edge with information 1e-6 I among edges
of 1e2 I) is valid but makes the systems badly scaled: GTSAM's Cholesky
elimination then refuses them as indeterminate (it flags a pivot 2^12 times
smaller than the one before it), and where the information is below double
precision relative to the rest (1e-20 I among 1e2 I) some directions are
numerically open.  Such a system is solved again, with a note, by QR
elimination (``gtsam.EliminateQR``), regularised: every free vertex is pulled
towards its pose in the file, ``PULL * s^2 |x_v - x_file|^2`` with ``s`` the
largest coefficient of the system (``PULL = 1e-12``), so that the open
directions stay where the file has them and the others move by about 1e-12
relative.  Should a guess still come out non-finite, :func:`chordal_or_tree`
composes the edges along the spanning tree instead, with a note.  The bundled
datasets take neither path: their chordal guess is the unregularised one.
"""

from __future__ import annotations

import gtsam
import numpy as np

from posegraph.graph import PoseGraph, compose_from_edges
from posegraph.lie.rotations import nearest_rotation

from .linear import zero_jacobian_factors

__all__ = ["PULL", "EdgeSystem", "rotation_weights", "chordal", "chordal_rotations", "spanning_tree", "chordal_or_tree"]

PULL = 1e-12  # weight of the pull towards the file's poses, relative to the largest weight (fallback only)
_QUARTER_TURN = np.array([[0.0, -1.0], [1.0, 0.0]])  # J: row 1 of a 2D rotation is J times row 0


def _known_moved(
    free: np.ndarray, i: np.ndarray, j: np.ndarray, a_i: np.ndarray, a_j: np.ndarray, b: np.ndarray | None, known
) -> np.ndarray:
    """The right-hand side (m, d) of ``a_i x_i + a_j x_j = b`` (b None: zero) with the known ends (the
    vertices not ``free``, ``known`` (n, d)) moved to it."""
    rhs = np.zeros((len(i), a_i.shape[1])) if b is None else np.array(b, dtype=float)
    fixed_i, fixed_j = ~free[i], ~free[j]
    rhs[fixed_i] -= np.einsum("kab,kb->ka", a_i[fixed_i], known[i[fixed_i]])
    rhs[fixed_j] -= np.einsum("kab,kb->ka", a_j[fixed_j], known[j[fixed_j]])
    return rhs


class EdgeSystem:
    """Least squares ``sum_k |a_i[k] x_i + a_j[k] x_j - b[k]|^2`` over x (n, d), d rows per edge, on one
    structure: a JacobianFactor per edge with a free end (both free: binary), built once with zeros;
    ``fill`` writes a system's numbers into them in place (the known ends moved to the right-hand side)."""

    def __init__(self, n: int, dim: int, free: np.ndarray, i: np.ndarray, j: np.ndarray) -> None:
        self.dim, self.free, self.i, self.j = dim, free, i, j
        self.variable = np.full(n, -1, dtype=np.int64)
        self.variable[free] = np.arange(int(free.sum()))
        vi, vj = self.variable[i], self.variable[j]
        self.binary = np.flatnonzero((vi >= 0) & (vj >= 0) & (vi != vj))
        self.only_i = np.flatnonzero((vi >= 0) & (vj < 0))
        self.only_j = np.flatnonzero((vj >= 0) & (vi < 0))
        self.graph = gtsam.GaussianFactorGraph()
        pairs = np.stack([vi[self.binary], vj[self.binary]], axis=1)
        singles = np.concatenate([vi[self.only_i], vj[self.only_j]])[:, None]
        binary = zero_jacobian_factors(pairs, dim)
        unary = zero_jacobian_factors(singles, dim)
        self._factors = binary + unary
        self._a = [f.getA() for f in self._factors]
        self._b = [f.getb() for f in self._factors]
        push = self.graph.push_back  # shares each factor, so the views stay its buffers
        for f in self._factors:
            push(f)
        self.rows = np.concatenate([self.binary, self.only_i, self.only_j])  # the edge of each factor
        self._with_known = np.flatnonzero(~free[i[self.rows]] | ~free[j[self.rows]]).tolist()  # factor indices
        self._b_zero = True  # every b buffer without a known end holds zeros (as made)
        self.ordering = gtsam.Ordering.ColamdGaussianFactorGraph(self.graph) if self._factors else None

    def fill(self, a_i: np.ndarray, a_j: np.ndarray, b: np.ndarray | None, known: np.ndarray) -> None:
        """Write the system (a_i, a_j: (m, d, d); b: (m, d) or None for zero) with the known ends (n, d) moved
        to the right-hand side."""
        rhs = _known_moved(self.free, self.i, self.j, a_i, a_j, b, known)
        nb = self.binary.size
        pair = np.concatenate([a_i[self.binary], a_j[self.binary]], axis=2)
        single = np.concatenate([a_i[self.only_i], a_j[self.only_j]])
        for view, a in zip(self._a[:nb], pair):
            view[...] = a
        for view, a in zip(self._a[nb:], single):
            view[...] = a
        if b is None and self._b_zero:  # only the factors with a known end have a right-hand side
            self._write_known(rhs)
            return
        self._b_zero = False  # until every b is written (an interrupted write leaves no false claim)
        for view, r in zip(self._b, rhs[self.rows]):
            view[...] = r
        self._b_zero = b is None

    def refill_known(self, a_i: np.ndarray, a_j: np.ndarray, known: np.ndarray) -> None:
        """``fill(a_i, a_j, None, known)`` for a system already filled with these ``a_i``, ``a_j`` and ``b``
        None: only the right-hand sides of the factors with a known end change."""
        self._write_known(_known_moved(self.free, self.i, self.j, a_i, a_j, None, known))

    def _write_known(self, rhs: np.ndarray) -> None:
        """Write the right-hand sides ``rhs`` (m, d) of the factors with a known end."""
        rows = self.rows
        for f in self._with_known:
            self._b[f][...] = rhs[rows[f]]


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
    notes: list[str] | None = None,
    what: str = "",
) -> np.ndarray:
    """Least squares for x (n, dim): sum_k |a_i[k] x_i + a_j[k] x_j - b[k]|^2, with x = known where not free.

    By GTSAM's default (Cholesky) elimination, or by QR where that finds the system indeterminate
    (``what`` names the system in the note added to ``notes``)."""
    variable = np.full(n, -1, dtype=np.int64)
    variable[free] = np.arange(int(free.sum()))
    unit = gtsam.noiseModel.Unit.Create(b.shape[1])
    b = _known_moved(free, i, j, a_i, a_j, b, known)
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
        ordering = gtsam.Ordering.ColamdGaussianFactorGraph(graph)
        try:
            solution = graph.optimize(ordering)
        except RuntimeError as exc:  # GTSAM's IndeterminantLinearSystemException
            if "ndetermina" not in str(exc):
                raise
            solution = _solve_regularised(graph, ordering, variable, free, known, max(_scale(a_i), _scale(a_j)))
            if notes is not None:
                notes.append(
                    f"chordal: the {what} system is badly scaled for Cholesky elimination (weak or very unequal "
                    f"information); solved by QR elimination with every free pose pulled towards the file's "
                    f"with weight {PULL:g} of the largest (directions the information leaves numerically open "
                    "stay where the file has them)"
                )
        x[free] = solution.vector().reshape(-1, dim)
    return x


def _scale(a: np.ndarray) -> float:
    return float(np.abs(a).max()) if a.size else 1.0


def _solve_regularised(
    graph: gtsam.GaussianFactorGraph,
    ordering: gtsam.Ordering,
    variable: np.ndarray,
    free: np.ndarray,
    known: np.ndarray,
    scale: float,
) -> gtsam.VectorValues:
    """The system with a pull ``|s (x_v - known_v)|^2`` on every free variable, s = sqrt(PULL) * scale
    (scale: the largest coefficient), solved by QR elimination; the pulls are added to ``graph``."""
    s = np.sqrt(PULL) * (scale if np.isfinite(scale) and scale > 0 else 1.0)
    dim = known.shape[1]
    unit = gtsam.noiseModel.Unit.Create(dim)
    eye = s * np.eye(dim)
    for v in np.flatnonzero(free).tolist():  # into the caller's graph, built for this one solve
        graph.push_back(gtsam.JacobianFactor(int(variable[v]), eye, s * known[v], unit))
    return graph.optimize(ordering, gtsam.EliminateQR)


def rotation_weights(graph: PoseGraph) -> np.ndarray:
    """kappa_k = dof / (2 tr(Sigma_R,k)) per edge (m,)."""
    d = graph.dim
    rot = graph.information[:, d:, d:]
    dof = 3 if d == 3 else 1
    return dof / (2.0 * np.trace(np.linalg.inv(rot), axis1=1, axis2=2))


def chordal(
    graph: PoseGraph,
    anchors: np.ndarray | None = None,
    notes: list[str] | None = None,
    weights: np.ndarray | None = None,
    rotations: np.ndarray | None = None,
) -> np.ndarray:
    """Chordal initial poses (n, d+1, d+1); the anchors (default: the fixed poses, else the first) keep theirs.

    ``weights`` (m,) >= 0 scale each edge's terms in both steps (None: 1); ``rotations`` (n, d, d) given
    skip step 1.  A system solved by QR instead of Cholesky adds a note to ``notes`` (see the module
    notes); the poses may be non-finite when a system is singular (:func:`chordal_or_tree` checks)."""
    d = graph.dim
    n = graph.num_vertices
    free = np.ones(n, dtype=bool)
    if anchors is None:
        anchors = np.array(graph.fixed if graph.fixed else [0])
    free[anchors] = False
    i, j = graph.edge_i, graph.edge_j
    system = EdgeSystem(n, d, free, i, j)
    if rotations is None:
        rotations = chordal_rotations(graph, system, notes, weights)
        if rotations is None:
            return np.full_like(graph.poses, np.nan)
    rotations = np.array(rotations, dtype=float)
    rotations[~free] = graph.poses[~free, :d, :d]
    trans_info = graph.information[:, :d, :d]
    l = np.swapaxes(np.linalg.cholesky(trans_info), 1, 2)  # L^T L = Omega_tt
    if weights is not None:
        l = np.sqrt(weights)[:, None, None] * l
    lr = l @ np.swapaxes(rotations[i], 1, 2)  # L R_i^T
    z_t = np.einsum("kab,kb->ka", l, graph.measured[:, :d, d])
    known_t = graph.poses[:, :d, d].copy()
    system.fill(-lr, lr, z_t, known_t)
    t = _solve(system, known_t)
    if t is None:  # badly scaled for Cholesky: the regularised QR path
        t = _solve_linear(n, d, free, known_t, i, j, -lr, lr, z_t, notes, "translation")
    poses = np.zeros_like(graph.poses)
    poses[:, :d, :d] = rotations
    poses[:, :d, d] = t
    poses[:, d, d] = 1.0
    return poses


def _solve(system: EdgeSystem, known: np.ndarray) -> np.ndarray | None:
    """The filled system's solution (n, d) (known where not free), or None when Cholesky finds it
    indeterminate."""
    x = known.copy()
    if system.ordering is None:
        return x
    try:
        x[system.free] = system.graph.optimize(system.ordering).vector().reshape(-1, system.dim)
    except RuntimeError as exc:  # GTSAM's IndeterminantLinearSystemException
        if "ndetermina" not in str(exc):
            raise
        return None
    return x


def chordal_rotations(
    graph: PoseGraph, system: EdgeSystem, notes: list[str] | None = None, weights: np.ndarray | None = None
) -> np.ndarray | None:
    """Step 1: the relaxed rotations projected onto SO(d) (n, d, d), the free ones; None if not finite.
    ``weights`` (m,): each edge's kappa scaled by it (None: 1).

    One factorisation for the d rows (see the module notes); where Cholesky finds it indeterminate, the
    d x d unknowns of every vertex are solved together by the regularised QR path instead."""
    d, n = graph.dim, graph.num_vertices
    i, j = graph.edge_i, graph.edge_j
    z_rot = graph.measured[:, :d, :d]
    kappa = rotation_weights(graph) if weights is None else rotation_weights(graph) * weights
    w = np.sqrt(kappa)[:, None, None]
    a_i = -w * np.swapaxes(z_rot, 1, 2)  # row a of R_j - R_i Z: r_j - Z^T r_i
    a_j = np.ascontiguousarray(np.broadcast_to(w * np.eye(d), a_i.shape))
    known = graph.poses[:, :d, :d]
    r = known.copy()
    system.fill(a_i, a_j, None, known[:, 0])
    solved = system.ordering is None
    if d == 2 and not solved:  # row 1 is row 0 turned by a right angle (see the module notes): one solve
        x = _solve(system, known[:, 0])
        # multifrontal Cholesky can call a badly scaled system indeterminate that sequential elimination solves
        rows = _sequential_rows(system, a_i, a_j, known, 1) if x is None else x[system.free, None]
        if rows is not None:
            row0 = rows[:, 0]
            r[system.free, 0] = row0
            r[system.free, 1] = row0 @ _QUARTER_TURN.T
            solved = True
    elif not solved:
        rows = _sequential_rows(system, a_i, a_j, known, d)
        if rows is not None:
            r[system.free] = rows
            solved = True
    if not solved:
        eye_d = np.eye(d)
        big_i = -w * np.einsum("ab,kcd->kadbc", eye_d, z_rot).reshape(-1, d * d, d * d)
        big_j = np.ascontiguousarray(w * np.broadcast_to(np.eye(d * d), big_i.shape))
        flat = _solve_linear(
            n,
            d * d,
            system.free,
            known.reshape(n, d * d),
            i,
            j,
            big_i,
            big_j,
            np.zeros((len(i), d * d)),
            notes,
            "rotation",
        )
        r = flat.reshape(n, d, d)
    if not np.isfinite(r).all():
        return None
    return nearest_rotation(r)


def _sequential_rows(
    system: EdgeSystem, a_i: np.ndarray, a_j: np.ndarray, known: np.ndarray, rows: int
) -> np.ndarray | None:
    """Rows 0 .. rows-1 of the free rotations (n_free, rows, d) from one sequential factorisation of the
    filled rotation system (the same matrix for every row, the anchors' row on the right); None when
    Cholesky finds it indeterminate."""
    try:
        bayes_net = system.graph.eliminateSequential(system.ordering)
    except RuntimeError as exc:
        if "ndetermina" not in str(exc):
            raise
        return None
    out = np.empty((int(system.free.sum()), rows, system.dim))
    for a in range(rows):
        system.refill_known(a_i, a_j, known[:, a])
        # the normal equations R^T R x = A^T b, with A^T b = -gradientAtZero (GTSAM's, in C++)
        x = bayes_net.backSubstitute(bayes_net.backSubstituteTranspose(system.graph.gradientAtZero()))
        out[:, a] = -x.vector().reshape(-1, system.dim)
    return out


def spanning_tree(graph: PoseGraph, gauge: np.ndarray) -> np.ndarray:
    """Poses composed along a spanning tree of the edges (n, d+1, d+1), from the gauge vertices.

    The gauge vertices (every FIX vertex, and one vertex of each component without
    one) keep their poses exactly; every other pose is composed along the tree of
    the earliest edges reaching it from them.  On a graph without loop closures
    this is the optimum.
    """
    n = graph.num_vertices
    gauge = np.asarray(gauge, dtype=np.intp)
    rest = np.ones(n, dtype=bool)
    rest[gauge] = False
    order = np.concatenate([gauge, np.flatnonzero(rest)])  # the gauge first: compose's known poses
    position = np.empty(n, dtype=np.intp)
    position[order] = np.arange(n)
    tree = compose_from_edges(graph.poses[gauge], n, position[graph.edge_i], position[graph.edge_j], graph.measured)
    out = tree[position]
    out[gauge] = graph.poses[gauge]
    return out


def chordal_or_tree(graph: PoseGraph, gauge: np.ndarray, notes: list[str]) -> tuple[np.ndarray, str]:
    """(poses, "chordal") when the chordal guess is finite, else (the spanning tree, "spanning-tree"),
    with a note in ``notes`` for every way round taken."""
    try:
        guess = chordal(graph, gauge, notes)
        if np.isfinite(guess).all():
            return guess, "chordal"
        reason = "a singular system: some vertex is held by numerically zero information only"
    except (RuntimeError, np.linalg.LinAlgError) as exc:
        reason = " ".join(str(exc).split())[:120]
    notes.append(f"chordal initialisation failed ({reason}); the edges composed along a spanning tree instead")
    return spanning_tree(graph, gauge), "spanning-tree"
