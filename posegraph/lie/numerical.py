"""Numerical derivatives, the judge of every analytic Jacobian (numpy only)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["NUMERICAL_STEP", "numerical_jacobian"]

NUMERICAL_STEP = 1e-4


def numerical_jacobian(
    f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, h: float = NUMERICAL_STEP, points: int = 5
) -> np.ndarray:
    """Central differences of f: (n,) -> (...) at x, as (..., n).

    ``points=5``: (f(x-2h) - 8 f(x-h) + 8 f(x+h) - f(x+2h)) / 12h, truncation O(h^4), rounding
    O(eps/h); with h = 1e-4 both are far below 1e-9 for functions of unit scale.
    ``points=3``: (f(x+h) - f(x-h)) / 2h, truncation O(h^2).
    """
    if points not in (3, 5):
        raise ValueError(f"points must be 3 or 5, got {points}")
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(x.size):
        d = np.zeros_like(x)
        d.flat[k] = h
        if points == 5:
            cols.append((f(x - 2 * d) - 8 * f(x - d) + 8 * f(x + d) - f(x + 2 * d)) / (12 * h))
        else:
            cols.append((f(x + d) - f(x - d)) / (2 * h))
    return np.stack(cols, axis=-1)
