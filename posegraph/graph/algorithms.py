"""Graph algorithms on vertex indices: connected components, poses composed along a spanning tree.

Batched numpy (hooking and pointer jumping), no loop over edges except the
depth-first walk of the chosen tree.
"""

from __future__ import annotations

import numpy as np

from posegraph.lie.rotations import homogeneous_inverse

__all__ = ["connected_components", "compose_from_edges", "tree_edges"]


def connected_components(n: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """(n,) labels 0 .. c-1 of the connected components of the graph with edges (i[k], j[k]).

    Batched min-label hooking with pointer jumping (no loop over edges);
    components are numbered in the order of their smallest vertex index.
    """
    labels = np.arange(n, dtype=np.intp)
    i = np.asarray(i, dtype=np.intp)
    j = np.asarray(j, dtype=np.intp)
    if n == 0 or i.size == 0:
        return labels
    while True:
        li, lj = labels[i], labels[j]
        low = np.minimum(li, lj)
        hooked = labels.copy()
        np.minimum.at(hooked, li, low)
        np.minimum.at(hooked, lj, low)
        while True:  # pointer jumping: every vertex to its root
            jumped = hooked[hooked]
            if np.array_equal(jumped, hooked):
                break
            hooked = jumped
        if np.array_equal(hooked, labels):
            break
        labels = hooked
    return np.unique(labels, return_inverse=True)[1].astype(np.intp)


def compose_from_edges(
    known: np.ndarray, n: int, edge_i: np.ndarray, edge_j: np.ndarray, measured: np.ndarray
) -> np.ndarray:
    """Poses (n, d+1, d+1): the first ``len(known)`` given, the others composed along a spanning tree.

    The tree is the minimum spanning tree with the edges weighted by their
    position in the file, with the given vertices merged into one root (found
    by batched Boruvka rounds); a component without a given vertex is rooted
    at its first vertex, at the identity.  The compositions ``T_j = T_i Z``
    (or ``T_i = T_j Z^-1``) are done by batched pointer jumping.
    """
    k, m = known.shape[0], edge_i.size
    size = measured.shape[-1] if m else known.shape[-1]
    chosen = tree_edges(n, k, edge_i, edge_j)
    parent = np.arange(n, dtype=np.intp)
    rel = np.broadcast_to(np.eye(size), (n, size, size)).copy()
    adjacency: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for e in np.nonzero(chosen)[0].tolist():
        a, b = int(edge_i[e]), int(edge_j[e])
        adjacency[a].append((b, e))
        adjacency[b].append((a, ~e))
    seen = np.zeros(n, dtype=bool)
    forward, backward, fchild, bchild = [], [], [], []
    for root in range(n):  # the given vertices first, then each remaining component's first vertex
        if seen[root]:
            continue
        seen[root] = True
        stack = [root]
        while stack:
            v = stack.pop()
            for w, e in adjacency[v]:
                if not seen[w]:
                    seen[w] = True
                    parent[w] = v
                    (forward if e >= 0 else backward).append(e if e >= 0 else ~e)
                    (fchild if e >= 0 else bchild).append(w)
                    stack.append(w)
    if fchild:
        rel[fchild] = measured[forward]
    if bchild:
        rel[bchild] = homogeneous_inverse(measured[backward])
    anc = parent
    while True:  # pointer jumping: rel[v] becomes the pose of v relative to its root
        todo = np.nonzero(anc[anc] != anc)[0]
        if not todo.size:
            break
        up = anc[todo]
        rel[todo] = rel[up] @ rel[todo]
        anc[todo] = anc[up]
    base = np.broadcast_to(np.eye(size), (n, size, size)).copy()
    base[:k] = known
    return base[anc] @ rel


def tree_edges(n: int, k: int, edge_i: np.ndarray, edge_j: np.ndarray) -> np.ndarray:
    """(m,) mask of the minimum spanning forest's edges, weighted by position, with vertices
    0 .. k-1 merged into one root (batched Boruvka rounds)."""
    m = edge_i.size
    comp = np.arange(n, dtype=np.intp)
    comp[:k] = 0
    comp[k:] = np.arange(1 if k else 0, n - k + (1 if k else 0))
    chosen = np.zeros(m, dtype=bool)
    edges = np.arange(m)
    while m:
        ci, cj = comp[edge_i], comp[edge_j]
        cross = ci != cj
        if not cross.any():
            break
        best = np.full(int(comp.max()) + 1, m)
        np.minimum.at(best, ci[cross], edges[cross])
        np.minimum.at(best, cj[cross], edges[cross])
        pick = np.unique(best[best < m])
        chosen[pick] = True
        comp = connected_components(best.size, comp[edge_i[pick]], comp[edge_j[pick]])[comp]
    return chosen
