"""Lines broken at time gaps: no straight segment drawn across a dropout of the data (numpy only).

A gap is a step between consecutive times longer than ``factor`` times the median positive step
(default 5); a line is drawn in pieces, one between gaps, by putting a NaN row where each gap is
(matplotlib leaves a NaN point out and does not join its neighbours).
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

__all__ = ["GAP_FACTOR", "gap_starts", "pieces", "broken"]

GAP_FACTOR = 5.0


def gap_starts(times: np.ndarray, factor: float = GAP_FACTOR) -> np.ndarray:
    """Indices k (ascending) at which a new piece starts: ``t[k] - t[k-1] > factor * median step``
    (the median of the positive steps); empty when there are fewer than 3 times."""
    t = np.asarray(times, dtype=float).reshape(-1)
    if t.size < 3:
        return np.zeros(0, dtype=np.intp)
    steps = np.diff(t)
    positive = steps[steps > 0]
    if positive.size == 0:
        return np.zeros(0, dtype=np.intp)
    return (np.flatnonzero(steps > factor * float(np.median(positive))) + 1).astype(np.intp)


def pieces(times: np.ndarray, factor: float = GAP_FACTOR) -> list[slice]:
    """The pieces between gaps, as slices covering 0 .. n-1 in order (none for no times)."""
    n = np.asarray(times).reshape(-1).size
    bounds = [0, *gap_starts(times, factor).tolist(), n]
    return [slice(a, b) for a, b in pairwise(bounds) if b > a]


def broken(times: np.ndarray, *arrays: np.ndarray, factor: float = GAP_FACTOR) -> tuple[np.ndarray, ...]:
    """``times`` (n,) and each array (n, ...) as floats with a NaN row inserted before every gap start,
    ready for one ``plot`` call per line: (times (n+g,), *arrays (n+g, ...))."""
    starts = gap_starts(times, factor)
    out = [np.asarray(times, dtype=float).reshape(-1), *(np.asarray(a, dtype=float) for a in arrays)]
    if starts.size == 0:
        return tuple(out)
    return tuple(np.insert(a, starts, np.nan, axis=0) for a in out)
