"""Zero JacobianFactors, made once and rewritten in place through their buffers (``getA``, ``getb``).

Shared by the LM's linear system (6-dimensional poses) and the chordal guess's systems (d-dimensional
rows of rotations, translations).
"""

from __future__ import annotations

import gtsam
import numpy as np

__all__ = ["zero_jacobian_factors"]


def zero_jacobian_factors(keys: np.ndarray, dim: int, heights: np.ndarray | None = None) -> list[gtsam.JacobianFactor]:
    """Zero JacobianFactors on the ``dim``-dimensional variables ``keys`` (J, q), ``heights`` (J,) blocks of
    ``dim`` rows apiece (None: one each): one wrapper call each for up to three keys (the zero blocks and
    the unit model shared per height)."""
    q = keys.shape[1]
    if heights is None:
        heights = np.ones(len(keys), dtype=int)
    if q > 3:
        return [_jacobian_factor(k, dim * int(h), dim) for k, h in zip(keys, heights.tolist())]
    out: list = [None] * len(keys)
    make = gtsam.JacobianFactor
    for height in sorted(set(heights.tolist())):
        at = np.flatnonzero(heights == height)
        rows = dim * int(height)
        unit = gtsam.noiseModel.Unit.Create(rows)
        zeros_a, zeros_b = np.zeros((rows, dim)), np.zeros(rows)
        if q == 1:
            made = [make(a, zeros_a, zeros_b, unit) for a in keys[at, 0].tolist()]
        elif q == 2:
            made = [make(a, zeros_a, b, zeros_a, zeros_b, unit) for a, b in keys[at].tolist()]
        else:
            made = [make(a, zeros_a, b, zeros_a, c, zeros_a, zeros_b, unit) for a, b, c in keys[at].tolist()]
        for f, factor in zip(at.tolist(), made):
            out[f] = factor
    return out


def _jacobian_factor(keys: np.ndarray, height: int, dim: int) -> gtsam.JacobianFactor:
    """A zero JacobianFactor of ``height`` rows on more than three ``dim``-dimensional variables ``keys``.

    The wrapper's constructors stop at three keys: one factor holding every row on the first three is
    combined with row-less factors on the others."""
    unit = gtsam.noiseModel.Unit.Create(height)
    zeros_a, zeros_b = np.zeros((height, dim)), np.zeros(height)
    graph = gtsam.GaussianFactorGraph()
    graph.add(gtsam.JacobianFactor(int(keys[0]), zeros_a, int(keys[1]), zeros_a, int(keys[2]), zeros_a, zeros_b, unit))
    empty = gtsam.noiseModel.Unit.Create(0)
    for key in keys[3:]:
        graph.add(gtsam.JacobianFactor(int(key), np.zeros((0, dim)), np.zeros(0), empty))
    ordering = gtsam.Ordering()
    for key in keys:
        ordering.push_back(int(key))
    return gtsam.JacobianFactor(graph, ordering)
