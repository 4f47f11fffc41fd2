"""The pose pairs of the RPE, in frames, seconds or metres, and the ground-truth gap rule.

Pairs are (p, 2) index arrays (i, j), i < j, into the matched poses (m of them); each unit's rule:

- ``frames`` (evo's ``filter_pairs_by_index``): consecutive ``(0, d), (d, 2d), ...``; all pairs
  ``(i, i + d)`` for every i.
- ``meters`` (evo's ``filter_pairs_by_path``, on the path length ``D`` accumulated along the
  positions): consecutive: from pose 0, the first pose whose path from the last one is at least
  ``delta``, and so on (no tolerance); all pairs: for every i, the first j > i nearest to
  ``D_i + delta``, kept if within ``0.1 delta``.
- ``seconds`` (evo has none): by default every i with the first j at least ``delta`` later
  (``t_j >= t_i + delta - 1e-9``); all pairs: as metres, on the times (nearest ``t_i + delta``
  within ``0.1 delta``).

The gap rule: a pair whose ground-truth span (the raw ground-truth poses between its two matched
ones) holds two consecutive ground-truth stamps more than ``max_gap`` apart is dropped.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "RPE_UNITS",
    "REL_DELTA_TOL",
    "accumulated_distances",
    "pairs_by_index",
    "pairs_by_path",
    "pairs_by_time",
    "nearest_pairs",
    "default_max_gap",
    "spans_gap",
]

RPE_UNITS = ("frames", "seconds", "meters")
REL_DELTA_TOL = 0.1  # evo's --delta_tol: the relative tolerance of all-pairs metres (and seconds)
_TIME_SLACK = 1e-9  # s: "at least delta later" forgives float noise in the stamps


def _pairs(i: np.ndarray, j: np.ndarray) -> np.ndarray:
    return np.stack([np.asarray(i, dtype=np.intp), np.asarray(j, dtype=np.intp)], axis=1).reshape(-1, 2)


def accumulated_distances(positions: np.ndarray) -> np.ndarray:
    """Path length (n,) from the first of positions (n, 3) to each, as evo's ``accumulated_distances``."""
    steps = np.linalg.norm(positions[:-1] - positions[1:], axis=1)
    return np.concatenate([np.zeros(1), np.cumsum(steps)])


def pairs_by_index(n: int, delta: int, all_pairs: bool = False) -> np.ndarray:
    """Pairs of n poses ``delta`` frames apart: consecutive (non-overlapping) or all."""
    if all_pairs:
        i = np.arange(max(n - delta, 0))
        return _pairs(i, i + delta)
    ids = np.arange(0, n, delta)
    return _pairs(ids[:-1], ids[1:])


def _path_ids(steps: np.ndarray, delta: float) -> list[int]:
    """evo's consecutive path rule: the poses where the path summed (from 0, in order) since the last reaches delta.

    One iteration per pair, each summing that pair's steps in the order evo does (so ties fall alike).
    """
    total = np.cumsum(steps)
    ids, r, n = [0], 0, steps.size
    while r < n:
        base = total[r - 1] if r else 0.0
        width = max(int(np.searchsorted(total, base + delta)) - r + 2, 8)
        while True:
            reached = np.cumsum(steps[r : r + width]) >= delta
            if reached.any() or r + width >= n:
                break
            width *= 2
        if not reached.any():
            break
        r += int(np.argmax(reached)) + 1
        ids.append(r)
    return ids


def nearest_pairs(d: np.ndarray, delta: float, tol: float) -> np.ndarray:
    """For every i, the first j > i minimising ``|(d_j - d_i) - delta|``, kept if that is <= tol.

    ``d`` (n,) must not decrease (path lengths, sorted times); evo's all-pairs metres rule.
    """
    n = d.size
    if n < 2:
        return _pairs([], [])
    i = np.arange(n - 1)
    first = np.searchsorted(d, d, side="left")  # the first index of each run of equal values
    after = np.searchsorted(d, d, side="right")  # one past its last

    def gap(j: np.ndarray) -> np.ndarray:  # (d_j - d_i) - delta, as evo computes it
        return (d[np.minimum(j, n - 1)] - d[i]) - delta

    k = np.clip(np.searchsorted(d, d[i] + delta, side="left"), i + 1, n)  # the first j with gap(j) >= 0
    for _ in range(n):  # rounding may put it a run off: a step or two
        left = (k - 1 > i) & (gap(k - 1) >= 0)
        right = (k < n) & (gap(k) < 0)
        if not (left.any() or right.any()):
            break
        k = np.where(left, np.maximum(first[np.maximum(k - 1, 0)], i + 1), k)
        k = np.where(right, after[np.minimum(k, n - 1)], k)
    below = np.where(k - 1 > i, np.abs(gap(k - 1)), np.inf)
    above = np.where(k < n, np.abs(gap(k)), np.inf)
    take_below = below <= above  # a tie goes to the earlier
    j = np.where(take_below, np.maximum(first[np.maximum(k - 1, 0)], i + 1), k)
    keep = np.minimum(below, above) <= tol
    return _pairs(i[keep], j[keep])


def pairs_by_path(positions: np.ndarray, delta: float, all_pairs: bool = False) -> np.ndarray:
    """Pairs of poses ``delta`` metres of path apart along positions (n, 3) (see the module notes)."""
    if all_pairs:
        return nearest_pairs(accumulated_distances(positions), delta, delta * REL_DELTA_TOL)
    if positions.shape[0] < 2:
        return _pairs([], [])
    ids = np.asarray(_path_ids(np.linalg.norm(positions[1:] - positions[:-1], axis=1), delta))
    return _pairs(ids[:-1], ids[1:])


def pairs_by_time(times: np.ndarray, delta: float, all_pairs: bool = False) -> np.ndarray:
    """Pairs of poses ``delta`` seconds apart at sorted times (n,) (see the module notes)."""
    t = np.asarray(times, dtype=float)
    if all_pairs:
        return nearest_pairs(t, delta, delta * REL_DELTA_TOL)
    j = np.maximum(np.searchsorted(t, t + delta - _TIME_SLACK), np.arange(1, t.size + 1))
    i = np.nonzero(j < t.size)[0]
    return _pairs(i, j[i])


def default_max_gap(t_gt: np.ndarray) -> float:
    """The default of ``max_pair_gap``: 10 times the median interval of the raw ground-truth stamps (inf below 2)."""
    t = np.asarray(t_gt, dtype=float)
    return float(10.0 * np.median(np.diff(t))) if t.size >= 2 else float("inf")


def spans_gap(t_gt: np.ndarray, i_gt: np.ndarray, pairs: np.ndarray, max_gap: float) -> np.ndarray:
    """(p,) True for the pairs whose raw ground-truth span holds an interval longer than max_gap seconds.

    ``t_gt`` (N,) the raw ground-truth stamps, ``i_gt`` (m,) the matched ground-truth index of each matched pose.
    """
    big = np.diff(np.asarray(t_gt, dtype=float)) > max_gap
    count = np.concatenate([np.zeros(1, dtype=np.intp), np.cumsum(big, dtype=np.intp)])
    a, b = i_gt[pairs[:, 0]], i_gt[pairs[:, 1]]
    return count[np.maximum(a, b)] - count[np.minimum(a, b)] > 0
