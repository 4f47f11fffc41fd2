"""The pose-graph model: vertices with poses, relative-pose edges with information.

Conventions (see the project's design notes): a vertex's pose is the pose of
the body in the world frame, ``T_wb``; an edge from ``i`` to ``j`` measures
``Z = T_i^-1 T_j``.  Information matrices are in the sheet's tangent order,
``[rho, phi]`` (translation first) for SE(3) and ``[x, y, theta]`` for SE(2),
and weigh the Lie-algebra error ``log(Z^-1 T_i^-1 T_j)``: the cost is GTSAM's,
``0.5 sum_k e_k^T Omega_k e_k``.

3D graphs hold poses ``(n, 4, 4)`` and information ``(m, 6, 6)``; 2D graphs
poses ``(n, 3, 3)`` (homogeneous SE(2)) and information ``(m, 3, 3)``.

Information matrices must be finite, symmetric and positive definite, with no
entry above ``INFORMATION_MAX`` (1e30: a standard deviation under 1e-15, below
what a double resolves on a unit-scale pose, so that the edge's cost would be
rounding noise and its normal equations could overflow);
:func:`information_problem` names the first edge that is not.

Gauge: a graph with several connected components has one free gauge per
component.  The policy here is to fix one pose per component
(:meth:`PoseGraph.gauge_vertices`: the component's FIX vertices if it has
any, else its first vertex); readers report the components in a warning.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .algorithms import connected_components

__all__ = ["PoseGraph", "SourceText", "INFORMATION_MAX", "information_problem"]

INFORMATION_MAX = 1e30


@dataclass(frozen=True)
class SourceText:
    """The text a graph was read from, kept so that a writer can copy unchanged lines byte for byte.

    Attributes:
        text: the decoded file exactly as read (byte-order mark and line ends included).
        starts: (L+1,) int64 offsets into ``text``: line k (0-based) is ``text[starts[k]:starts[k+1]]``,
            its line end included; ``text[:starts[0]]`` is the byte-order mark, if any.
        ids: (L, 2) int64 the vertex ids each line names, as read: ``[id, -1]`` on a vertex line,
            ``[i, j]`` on an edge line, ``[-1, -1]`` on any other line.
    """

    text: str = field(repr=False)
    starts: np.ndarray = field(repr=False)
    ids: np.ndarray = field(repr=False)

    @property
    def num_lines(self) -> int:
        return int(self.starts.shape[0]) - 1

    def line(self, k: int) -> str:
        """Line k (0-based) as read, its line end included."""
        return self.text[self.starts[k] : self.starts[k + 1]]

    @property
    def ends_with_line_end(self) -> bool:
        """Whether the last line has a line end (an empty text counts as one)."""
        return not self.text or self.text[-1] in "\n\r"

    @property
    def line_end(self) -> str:
        """The first line's line end ("\\n" for a one-line text without one): the one new lines get."""
        head = self.text[: self.starts[min(1, self.num_lines)]] if self.num_lines else ""
        for end in ("\r\n", "\n", "\r"):
            if head.endswith(end):
                return end
        return "\n"


def information_problem(information: np.ndarray, symmetric: bool = False) -> tuple[int, str] | None:
    """(index, reason) of the first unusable information matrix of (m, k, k), or None if all are usable.

    Usable: finite, no entry above INFORMATION_MAX in absolute value, symmetric, positive definite
    (a Cholesky factor exists).  ``symmetric=True``: the matrices are symmetric by construction
    (a reader's), not checked again.  Batched (a positive definite matrix's largest entry is on its
    diagonal); the per-matrix search runs only when one is bad.
    """
    info = np.asarray(information, dtype=float)
    if not info.shape[0]:
        return None
    try:
        np.linalg.cholesky(info)  # reads the lower triangle only
        definite = True
    except np.linalg.LinAlgError:
        definite = False
    if definite and np.diagonal(info, axis1=1, axis2=2).max() <= INFORMATION_MAX:
        if symmetric or (info == np.swapaxes(info, 1, 2)).all():
            return None
    for r in range(info.shape[0]):  # error path only
        reason = _matrix_problem(info[r])
        if reason:
            return r, reason
    return None


def _matrix_problem(a: np.ndarray) -> str | None:
    """Why one information matrix is unusable, or None."""
    if not np.isfinite(a).all():
        return f"information matrix has a non-finite entry ({a.flat[np.argmax(~np.isfinite(a))]})"
    top = a.flat[np.argmax(np.abs(a))]
    if abs(top) > INFORMATION_MAX:
        return (
            f"information entry {top:.3g} is above the limit {INFORMATION_MAX:g} (a standard deviation "
            "under 1e-15, below double precision: its cost would be rounding noise and could overflow)"
        )
    if not (a == a.T).all():
        return "information matrix is not symmetric"
    try:
        np.linalg.cholesky(a)
    except np.linalg.LinAlgError:
        low = np.linalg.eigvalsh(a).min()
        return f"information matrix is not symmetric positive definite (smallest eigenvalue {low:.3g})"
    return None


@dataclass(frozen=True)
class PoseGraph:
    """A pose graph; edges refer to vertices by index (row of ``poses``), not by file id.

    Attributes:
        dim: 2 or 3.
        ids: (n,) vertex ids as in the file, in the order of ``poses``.
        poses: (n, d+1, d+1) homogeneous poses T_wb.
        edge_i, edge_j: (m,) vertex indices of each edge.
        measured: (m, d+1, d+1) relative poses Z = T_i^-1 T_j.
        information: (m, k, k) information in the sheet's order (k = 6 or 3).
        fixed: vertex indices held fixed (the file's FIX lines); empty means
            the gauge is fixed by the solver (the first vertex).
        edge_lines: (m,) 1-based line numbers of the edges in the source file (0 if none).
        extra: lines kept verbatim, as (line number, text), written back in order.
        initialised_from_edges: vertex indices whose pose came from composing edges.
        source: where the graph came from (a path or a dataset name), for messages.
        vertex_lines: (n,) 1-based line numbers of the vertices in the source file (0 if none).
        vertex_tags, edge_tags: (n,), (m,) the file's tag of each vertex / edge
            (e.g. ``VERTEX_SE3:QUAT``, ``EDGE2``), or None for a graph not read from g2o.
        vertex_params, edge_params: the numbers after the ids, exactly as read
            (NaN-padded where a tag has fewer), so that a writer can write an
            unchanged vertex or edge with the very same numbers; see
            ``posegraph.io.g2o`` for the layouts.  None when not read from a file.
        warnings: one-line messages about changes made while reading (see
            ``posegraph.errors``).
        information_mode: how the file's information matrices were read (``posegraph.graph.information``:
            clip, strict, block-diagonal, isotropic); ``information`` holds them as read that way.
        repaired: (r,) indices of the edges whose information matrix was not positive definite and was
            repaired by ``information_mode``; None or empty when none was.
        source_text: the text read (:class:`SourceText`), so that a writer can copy every line
            it does not change byte for byte; None for a graph built in memory.  A writer
            trusts a line only after checking it against the arrays (see ``posegraph.io.g2o``),
            so arrays changed with ``dataclasses.replace`` are never written with stale text.
    """

    dim: int
    ids: np.ndarray
    poses: np.ndarray
    edge_i: np.ndarray
    edge_j: np.ndarray
    measured: np.ndarray
    information: np.ndarray
    fixed: tuple[int, ...] = ()
    edge_lines: np.ndarray | None = None
    extra: tuple[tuple[int, str], ...] = ()
    initialised_from_edges: tuple[int, ...] = ()
    source: str = ""
    vertex_lines: np.ndarray | None = field(default=None, repr=False)
    vertex_tags: np.ndarray | None = field(default=None, repr=False)
    vertex_params: np.ndarray | None = field(default=None, repr=False)
    edge_tags: np.ndarray | None = field(default=None, repr=False)
    edge_params: np.ndarray | None = field(default=None, repr=False)
    warnings: tuple[str, ...] = ()
    source_text: SourceText | None = field(default=None, repr=False)
    information_mode: str = "clip"
    repaired: np.ndarray | None = field(default=None, repr=False)

    @property
    def num_vertices(self) -> int:
        return int(self.poses.shape[0])

    @property
    def num_edges(self) -> int:
        return int(self.edge_i.shape[0])

    @property
    def tangent_dim(self) -> int:
        return 6 if self.dim == 3 else 3

    def with_poses(self, poses: np.ndarray) -> PoseGraph:
        """The same graph with other vertex poses (same shape)."""
        poses = np.asarray(poses, dtype=float)
        if poses.shape != self.poses.shape:
            raise ValueError(f"poses must have shape {self.poses.shape}, got {poses.shape}")
        return replace(self, poses=poses)

    def with_edges(self, keep: np.ndarray) -> PoseGraph:
        """The graph with only the edges ``keep`` ((m,) bool mask, or indices in increasing order), in order,
        with their file records (tags, numbers, lines) and ``repaired`` renumbered; the vertices unchanged."""
        mask = np.zeros(self.num_edges, dtype=bool)
        mask[keep] = True
        per_edge = ("edge_i", "edge_j", "measured", "information", "edge_lines", "edge_tags", "edge_params")
        changes = {
            name: getattr(self, name)[mask]
            for name in per_edge
            if getattr(self, name) is not None and len(getattr(self, name)) == self.num_edges
        }
        if self.repaired is not None:
            new_index = np.cumsum(mask) - 1
            repaired = np.asarray(self.repaired, dtype=np.intp)
            changes["repaired"] = new_index[repaired[mask[repaired]]]
        return replace(self, **changes)

    def components(self) -> np.ndarray:
        """(n,) component label of each vertex, 0 .. c-1, numbered by each component's first vertex."""
        return connected_components(self.num_vertices, self.edge_i, self.edge_j)

    def gauge_vertices(self) -> np.ndarray:
        """Vertex indices to hold fixed: the FIX vertices, plus the first vertex of every
        component that has no FIX vertex (one pose per component fixes every gauge)."""
        labels = self.components()
        fixed = np.asarray(self.fixed, dtype=np.intp)
        free = np.ones(int(labels.max(initial=-1)) + 1, dtype=bool)
        free[labels[fixed]] = False
        first = np.unique(labels, return_index=True)[1]
        held = np.zeros(labels.size, dtype=bool)
        held[fixed] = True
        held[first[free]] = True
        return np.flatnonzero(held).astype(np.intp)

    def sqrt_information(self) -> np.ndarray:
        """Upper-triangular R with R^T R = Omega, (m, k, k), by batched Cholesky."""
        lower = np.linalg.cholesky(self.information)
        return np.swapaxes(lower, -1, -2)
