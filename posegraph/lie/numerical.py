"""Numerical derivatives, the judge of every analytic Jacobian (numpy only): central differences, and
the complex step for functions that take complex input."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["NUMERICAL_STEP", "numerical_jacobian", "COMPLEX_STEP", "complex_step_jacobian"]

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


COMPLEX_STEP = 1e-30


def complex_step_jacobian(
    f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, h: float = COMPLEX_STEP, batched: bool = False
) -> np.ndarray:
    """The complex-step derivative Im f(x + i h e_k) / h of f: (n,) -> (...) at a real x, as (..., n).

    No difference is taken, so nothing cancels: for f analytic near x (every operation on complex
    values, branches on real parts, as ``posegraph.lie.complex_step``) the result is exact to float64
    rounding of f's derivative, whatever h (truncation O(h^2)).  ``batched``: f takes the n points at
    once, as (n, n) -> (n, ...), one call.  Raises TypeError if f drops the imaginary part (a
    float-only f: use ``numerical_jacobian``).
    """
    x = np.asarray(x, dtype=float)
    if batched:
        ys = np.asarray(f(x.ravel()[None, :] + 1j * h * np.eye(x.size)))
        if not np.iscomplexobj(ys):
            raise TypeError("f returned a real array for a complex input: complex step does not apply")
        return np.moveaxis(ys.imag / h, 0, -1)
    cols = []
    for k in range(x.size):
        d = np.zeros(x.shape, dtype=complex)
        d.flat[k] = 1j * h
        y = np.asarray(f(x + d))
        if not np.iscomplexobj(y):
            raise TypeError("f returned a real array for a complex input: complex step does not apply")
        cols.append(y.imag / h)
    return np.stack(cols, axis=-1)
