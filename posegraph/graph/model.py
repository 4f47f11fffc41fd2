"""The pose-graph model: vertices with poses, relative-pose edges with information.

Conventions (see the project's design notes): a vertex's pose is the pose of
the body in the world frame, ``T_wb``; an edge from ``i`` to ``j`` measures
``Z = T_i^-1 T_j``.  Information matrices are in the sheet's tangent order,
``[rho, phi]`` (translation first) for SE(3) and ``[x, y, theta]`` for SE(2),
and weigh the Lie-algebra error ``log(Z^-1 T_i^-1 T_j)``: the cost is GTSAM's,
``0.5 sum_k e_k^T Omega_k e_k``.

3D graphs hold poses ``(n, 4, 4)`` and information ``(m, 6, 6)``; 2D graphs
poses ``(n, 3, 3)`` (homogeneous SE(2)) and information ``(m, 3, 3)``.

Gauge: a graph with several connected components has one free gauge per
component.  The policy here is to fix one pose per component
(:meth:`PoseGraph.gauge_vertices`: the component's FIX vertices if it has
any, else its first vertex); readers report the components in a warning.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .algorithms import connected_components

__all__ = ["PoseGraph"]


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
        return np.union1d(fixed, first[free]).astype(np.intp)

    def sqrt_information(self) -> np.ndarray:
        """Upper-triangular R with R^T R = Omega, (m, k, k), by batched Cholesky."""
        lower = np.linalg.cholesky(self.information)
        return np.swapaxes(lower, -1, -2)
