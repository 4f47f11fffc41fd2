"""PoseGraph.with_edges: the kept edges in order, their records with them, ``repaired`` renumbered."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from posegraph.graph.synthetic import make_graph


def test_with_edges_keeps_the_edges_in_order_with_their_records():
    graph = make_graph("grid", n_poses=27, seed=0).graph
    m = graph.num_edges
    graph = replace(graph, edge_lines=np.arange(1, m + 1) * 10, repaired=np.array([1, 3, m - 1]))
    keep = np.ones(m, dtype=bool)
    keep[[0, 1, 5]] = False
    out = graph.with_edges(keep)
    assert out.num_edges == m - 3 and out.num_vertices == graph.num_vertices
    for name in ("edge_i", "edge_j", "measured", "information", "edge_lines"):
        np.testing.assert_array_equal(getattr(out, name), getattr(graph, name)[keep])
    # repaired edges 1 (dropped), 3 and m-1 (kept): 3 is now the second edge, m-1 the last
    np.testing.assert_array_equal(out.repaired, [1, m - 4])
    # indices give the same graph as the mask, and a slice too
    np.testing.assert_array_equal(graph.with_edges(np.flatnonzero(keep)).edge_lines, out.edge_lines)
    np.testing.assert_array_equal(graph.with_edges(slice(4)).edge_j, graph.edge_j[:4])
