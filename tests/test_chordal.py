"""The chordal rotation step (posegraph.optimizer.initialise.chordal_rotations) against the relaxation solved
whole: the d x d unknowns of every vertex at once, by dense least squares, then projected onto SO(d)."""

from __future__ import annotations

import numpy as np
import pytest

from posegraph.graph import PoseGraph
from posegraph.graph.synthetic import make_graph, random_rotations
from posegraph.lie.rotations import nearest_rotation
from posegraph.optimizer.initialise import EdgeSystem, chordal_rotations, rotation_weights


def _graph_2d(seed: int, n: int = 30) -> PoseGraph:
    """A 2D ring with chords, noisy rotations and unequal rotation information."""
    rng = np.random.default_rng(seed)
    i = np.concatenate([np.arange(n - 1), rng.integers(0, n // 2, 12)])
    j = np.concatenate([np.arange(1, n), rng.integers(n // 2, n, 12)])
    z = np.tile(np.eye(3), (len(i), 1, 1))
    z[:, :2, :2] = random_rotations(rng, len(i), 2)
    z[:, :2, 2] = rng.normal(0, 1, (len(i), 2))
    info = np.zeros((len(i), 3, 3))
    info[:, [0, 1, 2], [0, 1, 2]] = rng.uniform(1, 100, (len(i), 3))
    return PoseGraph(
        dim=2,
        ids=np.arange(n),
        poses=np.tile(np.eye(3), (n, 1, 1)),
        edge_i=i,
        edge_j=j,
        measured=z,
        information=info,
    )


def _dense_relaxation(graph: PoseGraph) -> np.ndarray:
    """argmin sum_k kappa_k |R_j - R_i Z_k|_F^2 over unconstrained d x d matrices, vertex 0 held: (n, d, d)."""
    d, n = graph.dim, graph.num_vertices
    w = np.sqrt(rotation_weights(graph))
    z = graph.measured[:, :d, :d]
    rows, rhs = [], []
    held = graph.poses[0, :d, :d]
    for k, (a, b) in enumerate(zip(graph.edge_i, graph.edge_j)):
        # vec(R_j - R_i Z) row by row: R_j[r, :] - R_i[r, :] Z
        block = np.zeros((d * d, n * d * d))
        target = np.zeros(d * d)
        for r in range(d):
            for c in range(d):
                out = r * d + c
                block[out, b * d * d + r * d + c] += w[k]
                block[out, a * d * d + r * d : a * d * d + r * d + d] -= w[k] * z[k][:, c]
        rows.append(block)
        rhs.append(target)
    big, rhs = np.concatenate(rows), np.concatenate(rhs)
    rhs -= big[:, : d * d] @ held.ravel()
    x = np.linalg.lstsq(big[:, d * d :], rhs, rcond=None)[0]
    out = np.concatenate([held.ravel(), x]).reshape(n, d, d)
    return nearest_rotation(out)


@pytest.mark.parametrize("case", ["2d-0", "2d-1", "3d-sphere", "3d-grid"])
def test_chordal_rotations_solve_the_whole_relaxation(case):
    if case.startswith("2d"):
        graph = _graph_2d(int(case[-1]))
    else:
        graph = make_graph(case[3:], n_poses=40, seed=2).graph
    free = np.ones(graph.num_vertices, dtype=bool)
    free[0] = False
    system = EdgeSystem(graph.num_vertices, graph.dim, free, graph.edge_i, graph.edge_j)
    ours = chordal_rotations(graph, system)
    np.testing.assert_allclose(ours, _dense_relaxation(graph), atol=1e-10, rtol=0)


@pytest.mark.parametrize("seed", [0, 2])
def test_badly_scaled_2d_rotations_are_solved_not_regularised(seed):
    """30% of the edges 1e-10 as informative: multifrontal Cholesky calls this well-posed system
    indeterminate, sequential elimination solves it; the regularised QR path (a note, and a pull towards
    the file's poses that moved the answer by 0.3-0.7 here) is for systems neither can solve.  The
    tolerance allows for the dense solve's own error at this conditioning (weights spanning ten decades)."""
    from dataclasses import replace

    graph = _graph_2d(seed, 60)
    weak = np.random.default_rng(seed).choice(graph.num_edges, int(0.3 * graph.num_edges), replace=False)
    information = graph.information.copy()
    information[weak] *= 1e-10
    graph = replace(graph, information=information)
    free = np.ones(graph.num_vertices, dtype=bool)
    free[0] = False
    notes: list[str] = []
    ours = chordal_rotations(graph, EdgeSystem(graph.num_vertices, 2, free, graph.edge_i, graph.edge_j), notes)
    assert notes == []
    np.testing.assert_allclose(ours, _dense_relaxation(graph), atol=1e-5, rtol=0)
