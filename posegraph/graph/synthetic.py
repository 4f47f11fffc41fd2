"""Synthetic SE(3) pose graphs with ground truth, deterministic by seed.

Shapes (each a path of poses with odometry edges along it, plus loop closures):

- ``sphere``: rings of latitude walked one after the other (as sphere2500);
  loop closures to the same column of the previous ring.
- ``torus``: the same on a torus, rings around the tube.
- ``helix``: a spiral climbing a cylinder, ``PER_TURN`` poses a turn (fewer on
  small graphs); loop closures to the pose one turn below.
- ``grid``: a snake walk through a cubic lattice (as the 3D grid graphs);
  loop closures between lattice neighbours not consecutive on the path.
- ``random_walk``: random body-frame motions; loop closures between poses
  that come back within ``closure_radius`` of an earlier one.

Measurements are ``Z = Z_true exp(n^)`` with ``n ~ N(0, Sigma)`` in the
sheet's order ``[rho, phi]`` and ``Sigma = diag(sigma_trans^2 1, sigma_rot^2 1)``,
so the error ``log(Z^-1 T_i^-1 T_j)`` at the truth is ``-n``.  The initial
guess is dead reckoning: the noisy odometry composed from the first true pose.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..lie import se3
from ..lie.rotations import quaternion_to_matrix
from .model import PoseGraph

__all__ = [
    "SHAPES",
    "SyntheticGraph",
    "compose_chain",
    "make_graph",
    "break_information",
    "loop_closure_edges",
    "random_rotations",
    "add_false_loop_closures",
]

SHAPES = ("sphere", "torus", "helix", "grid", "random_walk")
PER_TURN = 100  # helix poses a turn: a circle of about 1 m steps


@dataclass(frozen=True)
class SyntheticGraph:
    """A noisy graph (initial guess = dead reckoning), its true poses (n, 4, 4) and outlier edges."""

    graph: PoseGraph
    truth: np.ndarray
    outliers: np.ndarray


def compose_chain(t0: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """[T0, T0 Z_0, T0 Z_0 Z_1, ...]: t0 (4, 4), steps (m, 4, 4) -> (m + 1, 4, 4).

    A prefix product by doubling (log2 m batched matrix products), no loop over poses.
    """
    prefix = np.concatenate([t0[None], steps], axis=0)
    shift = 1
    while shift < prefix.shape[0]:
        prefix = np.concatenate([prefix[:shift], prefix[:-shift] @ prefix[shift:]], axis=0)
        shift *= 2
    return prefix


def _frames(positions: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Poses at positions (n, 3), x forward along the path, z close to ``up`` (n, 3)."""
    forward = np.diff(positions, axis=0, append=2 * positions[-1:] - positions[-2:-1])
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    z = up - np.einsum("ni,ni->n", up, forward)[:, None] * forward
    bad = np.linalg.norm(z, axis=1) < 1e-9
    z[bad] = np.cross(forward[bad], [0.3, 0.5, 0.8])
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    y = np.cross(z, forward)
    poses = np.zeros((positions.shape[0], 4, 4))
    poses[:, :3, 0], poses[:, :3, 1], poses[:, :3, 2] = forward, y, z
    poses[:, :3, 3] = positions
    poses[:, 3, 3] = 1.0
    return poses


def _sphere(n: int, rng: np.random.Generator, radius: float = 50.0):
    rings = max(2, round(np.sqrt(n)))
    per_ring = int(np.ceil(n / rings))
    k = np.arange(rings * per_ring)[:n]
    ring, col = k // per_ring, k % per_ring
    lat = np.pi * (ring + 1) / (rings + 1) - np.pi / 2
    lon = 2 * np.pi * (col + ring / rings) / per_ring  # a spiral: each ring starts where the last ended
    pos = radius * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=1)
    poses = _frames(pos, pos / radius)
    prev = k - per_ring
    closures = np.stack([prev[prev >= 0], k[prev >= 0]], axis=1)
    return poses, closures


def _torus(n: int, rng: np.random.Generator, big: float = 30.0, small: float = 10.0):
    rings = max(2, round(np.sqrt(2 * n)))
    per_ring = int(np.ceil(n / rings))
    k = np.arange(rings * per_ring)[:n]
    ring, col = k // per_ring, k % per_ring
    u = 2 * np.pi * (ring + col / per_ring) / rings  # around the big circle
    v = 2 * np.pi * col / per_ring  # around the tube
    centre = np.stack([np.cos(u), np.sin(u), np.zeros_like(u)], axis=1)
    normal = np.cos(v)[:, None] * centre + np.sin(v)[:, None] * np.array([0.0, 0.0, 1.0])
    pos = big * centre + small * normal
    poses = _frames(pos, normal)
    prev = k - per_ring
    closures = np.stack([prev[prev >= 0], k[prev >= 0]], axis=1)
    return poses, closures


def _helix(n: int, rng: np.random.Generator, rise: float = 2.0):
    per_turn = min(PER_TURN, max(8, n // 3))  # at least three turns
    radius = per_turn / (2 * np.pi)  # steps of about 1 m
    k = np.arange(n)
    angle = 2 * np.pi * k / per_turn
    pos = np.stack([radius * np.cos(angle), radius * np.sin(angle), rise * k / per_turn], axis=1)
    poses = _frames(pos, np.broadcast_to([0.0, 0.0, 1.0], pos.shape).copy())
    below = k - per_turn
    return poses, np.stack([below[below >= 0], k[below >= 0]], axis=1)


def _grid(n: int, rng: np.random.Generator, spacing: float = 1.0):
    side = max(2, int(np.ceil(n ** (1 / 3))))
    k = np.arange(n)
    z, rem = k // (side * side), k % (side * side)
    yi, xi_ = rem // side, rem % side
    y = np.where(z % 2 == 0, yi, side - 1 - yi)  # boustrophedon: rows reverse each layer,
    x = np.where((z * side + yi) % 2 == 0, xi_, side - 1 - xi_)  # cells reverse each row
    cells = np.stack([x, y, z], axis=1)
    pos = spacing * cells.astype(float)
    # orientations: random yaw per pose (the grid graphs turn at every cell)
    yaw = rng.uniform(-np.pi, np.pi, n)
    xi = np.zeros((n, 6))
    xi[:, 5] = yaw
    poses = se3.exp(xi)
    poses[:, :3, 3] = pos
    index = -np.ones((side, side, side), dtype=int)
    index[x, y, z] = k
    pairs = []
    for axis in range(3):
        d = np.zeros(3, dtype=int)
        d[axis] = 1
        nb = cells + d
        ok = np.all(nb < side, axis=1)
        other = np.full(n, -1)
        other[ok] = index[nb[ok, 0], nb[ok, 1], nb[ok, 2]]
        keep = (other >= 0) & (np.abs(other - k) > 1)
        pairs.append(np.stack([np.minimum(k, other)[keep], np.maximum(k, other)[keep]], axis=1))
    return poses, np.concatenate(pairs, axis=0)


def _random_walk(n: int, rng: np.random.Generator, closure_radius: float = 3.0):
    steps = np.zeros((n - 1, 6))
    steps[:, 0] = 1.0  # 1 m forward, a little sideways, mostly turning about z
    steps[:, 1:3] = rng.normal(0.0, 0.1, (n - 1, 2))
    steps[:, 3:5] = rng.normal(0.0, 0.05, (n - 1, 2))
    steps[:, 5] = rng.normal(0.0, 0.5, n - 1)
    poses = compose_chain(np.eye(4), se3.exp(steps))
    pos = poses[:, :3, 3]
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    i, j = np.nonzero((d < closure_radius) & (np.arange(n)[None] - np.arange(n)[:, None] > 10))
    return poses, np.stack([i, j], axis=1)


def make_graph(
    shape: str,
    n_poses: int = 200,
    seed: int = 0,
    sigma_trans: float = 0.05,
    sigma_rot: float = 0.01,
    n_outliers: int = 0,
) -> SyntheticGraph:
    """A synthetic pose graph of ``shape`` with about ``n_poses`` poses (see the module docstring).

    ``n_outliers`` loop closures get a gross error (a random pose with up to 2 m and 1 rad), for tests
    of robust losses; their edge indices are in ``outliers``.
    """
    if shape not in SHAPES:
        raise ValueError(f"unknown shape {shape!r}: expected one of {', '.join(SHAPES)}")
    if n_poses < 3:
        raise ValueError("a synthetic graph needs at least 3 poses")
    rng = np.random.default_rng(seed)
    makers = {"sphere": _sphere, "torus": _torus, "helix": _helix, "grid": _grid, "random_walk": _random_walk}
    truth, closures = makers[shape](n_poses, rng)
    n = truth.shape[0]
    odometry = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)
    pairs = np.concatenate([odometry, closures.reshape(-1, 2)], axis=0).astype(np.intp)
    i, j = pairs[:, 0], pairs[:, 1]
    sigma = np.array([sigma_trans] * 3 + [sigma_rot] * 3)
    noise = rng.normal(size=(len(pairs), 6)) * sigma
    measured = se3.inverse(truth[i]) @ truth[j] @ se3.exp(noise)
    outliers = np.array([], dtype=np.intp)
    if n_outliers:
        candidates = np.arange(n - 1, len(pairs))
        outliers = np.sort(rng.choice(candidates, size=min(n_outliers, len(candidates)), replace=False))
        gross = np.concatenate([rng.uniform(-2, 2, (len(outliers), 3)), rng.uniform(-1, 1, (len(outliers), 3))], 1)
        measured[outliers] = measured[outliers] @ se3.exp(gross)
    information = np.broadcast_to(np.diag(1.0 / sigma**2), (len(pairs), 6, 6)).copy()
    initial = compose_chain(truth[0], measured[: n - 1])
    graph = PoseGraph(
        dim=3,
        ids=np.arange(n),
        poses=initial,
        edge_i=i,
        edge_j=j,
        measured=measured,
        information=information,
        source=f"synthetic:{shape}:{n_poses}:{seed}",
    )
    return SyntheticGraph(graph, truth, outliers)


def break_information(graph: PoseGraph, fraction: float = 1 / 3, seed: int = 0, strength: float = 3.0) -> PoseGraph:
    """The graph with cubicle.g2o's defect on a ``fraction`` of its edges: cross terms at (z, roll) and
    (z, pitch) of ``strength`` times ``sqrt(I_zz I_rr)`` (above 1: the matrix is indefinite), random signs.
    The information stays symmetric; the measurements and poses are unchanged."""
    if graph.dim != 3:
        raise ValueError("break_information is for 3D graphs")
    rng = np.random.default_rng(seed)
    m = graph.num_edges
    chosen = np.sort(rng.choice(m, size=round(fraction * m), replace=False))
    info = graph.information.copy()
    for axis in (3, 4):  # roll, pitch against z
        scale = strength * np.sqrt(info[chosen, 2, 2] * info[chosen, axis, axis])
        value = rng.choice([-1.0, 1.0], size=chosen.size) * scale
        info[chosen, 2, axis] = info[chosen, axis, 2] = value
    return replace(graph, information=info)


def loop_closure_edges(graph: PoseGraph) -> np.ndarray:
    """Indices of the edges that are not odometry (vertex ids not consecutive)."""
    ids = np.asarray(graph.ids)
    return np.flatnonzero(np.abs(ids[graph.edge_j] - ids[graph.edge_i]) != 1)


def random_rotations(rng: np.random.Generator, k: int, dim: int) -> np.ndarray:
    """k uniform rotations (k, dim, dim): angles uniform in 2D, unit quaternions from a normal in 3D."""
    if dim == 2:
        t = rng.uniform(-np.pi, np.pi, k)
        return np.stack([np.stack([np.cos(t), -np.sin(t)], 1), np.stack([np.sin(t), np.cos(t)], 1)], 1)
    q = rng.normal(size=(k, 4))  # [w, x, y, z], normalised: uniform on the sphere of unit quaternions
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return quaternion_to_matrix(q[:, [1, 2, 3, 0]])


def add_false_loop_closures(graph: PoseGraph, rate: float, seed: int = 0) -> tuple[PoseGraph, np.ndarray]:
    """The graph with ``round(rate * loop closures)`` false loop closures appended (at least one), and their
    edge indices (k,).

    Between random pose pairs whose indices are not consecutive, with a uniform random rotation, a
    translation uniform in the graph's extent (each axis in +-1/2 of it) and the information of a randomly
    drawn true loop closure (the first edges' when there is none).  The file's records are dropped: the
    result is written from its arrays."""
    rng = np.random.default_rng(seed)
    loops = loop_closure_edges(graph)
    k = max(1, round(rate * loops.size))
    n, d = graph.num_vertices, graph.dim
    i = rng.integers(0, n, size=4 * k)
    j = rng.integers(0, n, size=4 * k)
    ok = np.abs(i - j) > 1
    i, j = i[ok][:k], j[ok][:k]
    pos = graph.poses[:, :d, d]
    extent = np.ptp(pos, axis=0)
    z = np.zeros((k, d + 1, d + 1))
    z[:, :d, :d] = random_rotations(rng, k, d)
    z[:, :d, d] = rng.uniform(-0.5, 0.5, (k, d)) * extent
    z[:, d, d] = 1.0
    info = graph.information[rng.choice(loops, size=k)] if loops.size else graph.information[:k]
    m = graph.num_edges
    out = replace(
        graph,
        edge_i=np.concatenate([graph.edge_i, i]).astype(np.intp),
        edge_j=np.concatenate([graph.edge_j, j]).astype(np.intp),
        measured=np.concatenate([graph.measured, z]),
        information=np.concatenate([graph.information, info]),
        edge_lines=None,
        edge_tags=None,
        edge_params=None,
        source_text=None,
    )
    return out, np.arange(m, m + k)
