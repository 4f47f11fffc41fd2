"""Matching two trajectories by timestamp, by evo's rule (``evo.core.sync``, evo 1.38).

Each stamp of the trajectory with fewer poses (the estimate's when the counts are equal) is
matched to the nearest stamp of the other, if ``|dt| <= max_diff`` (inclusive); a tie goes to the
earlier stamp, and among equal stamps to the last.  The matching is **not one-to-one**: a pose of
the longer trajectory can be matched by several of the shorter.  ``offset`` is added to the
estimate's stamps for the matching only (``t_est + offset ~ t_gt``).  When the searched stamps are
not sorted, each is matched to the first nearest one (a linear search, as evo falls back to).
"""

from __future__ import annotations

import numpy as np

__all__ = ["matching_time_indices", "associate"]

_CHUNK = 1 << 22  # elements of the distance table of the unsorted search, per block


def _empty() -> tuple[np.ndarray, np.ndarray]:
    return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)


def _linear(s1: np.ndarray, s2: np.ndarray, max_diff: float) -> tuple[np.ndarray, np.ndarray]:
    """Unsorted s2: each s1 to argmin |s2 - s1| (the first of equals) if within max_diff."""
    rows = max(1, _CHUNK // s2.size)
    i1, i2 = [], []
    for start in range(0, s1.size, rows):
        d = np.abs(s2[None, :] - s1[start : start + rows, None])
        j = np.argmin(d, axis=1)
        ok = np.nonzero(d[np.arange(j.size), j] <= max_diff)[0]
        i1.append(ok + start)
        i2.append(j[ok])
    return np.concatenate(i1).astype(np.intp), np.concatenate(i2).astype(np.intp)


def matching_time_indices(
    stamps_1: np.ndarray, stamps_2: np.ndarray, max_diff: float = 0.01, offset_2: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """(i1, i2): each stamp of stamps_1 (n1,) to its nearest in stamps_2 + offset_2 (n2,), in stamps_1's order."""
    s1 = np.asarray(stamps_1, dtype=float)
    s2 = np.asarray(stamps_2, dtype=float) + offset_2
    if s1.size == 0 or s2.size == 0:
        return _empty()
    if not np.all(np.diff(s2) >= 0):
        return _linear(s1, s2, max_diff)
    idx = np.minimum(np.searchsorted(s2, s1, side="right"), s2.size - 1)
    diff_ub = s2[idx] - s1
    diff_lb = np.where(idx > 0, s1 - s2[np.maximum(idx - 1, 0)], np.inf)
    inside = ~((s1 < s2[0] - max_diff) | (s1 > s2[-1] + max_diff))
    upper = (diff_ub <= max_diff) & (diff_ub < diff_lb)
    lower = ~upper & (diff_lb <= max_diff) & (diff_lb <= diff_ub)
    k = np.nonzero(inside & (upper | lower))[0]
    return k.astype(np.intp), np.where(upper[k], idx[k], idx[k] - 1).astype(np.intp)


def associate(
    t_est: np.ndarray, t_gt: np.ndarray, max_diff: float, offset: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """(i_est, i_gt) index pairs by evo's rule (see the module notes); ``t_est + offset ~ t_gt``."""
    t_est, t_gt = np.asarray(t_est, dtype=float), np.asarray(t_gt, dtype=float)
    if t_est.size > t_gt.size:  # the estimate is the longer: the truth's stamps are matched
        i_gt, i_est = matching_time_indices(t_gt, t_est, max_diff, offset)
    else:
        i_est, i_gt = matching_time_indices(t_est, t_gt, max_diff, -offset)
    return i_est, i_gt
