"""The Jacobians the factors use, exact (the sheet's closed forms) or approximated.

For comparing conventions: how much do exact Jacobians matter?

- ``exact``: ``J(e)^-1`` and ``A(alpha, xi) = alpha J(alpha xi) J(xi)^-1`` in closed form;
- ``identity``: ``J ~ 1``, so ``J^-1 ~ 1`` and ``A ~ alpha 1``;
- ``first-order``: ``J ~ 1 + xi^curly / 2``, so ``J^-1 ~ 1 - xi^curly / 2`` (the sheet's
  approximations) and ``A ~ alpha 1 + (alpha^2 - alpha)/2 xi^curly`` (the first two
  terms of the Faulhaber series).

The residuals are exact in every mode; only the linearisation changes.
"""

from __future__ import annotations

import numpy as np

from posegraph.lie import se3

__all__ = ["JACOBIANS", "check_mode", "left_jacobian_inv", "interp_jacobian"]

JACOBIANS = ("exact", "identity", "first-order")


def check_mode(mode: str) -> str:
    if mode not in JACOBIANS:
        raise ValueError(f"unknown jacobian mode {mode!r}: expected one of {', '.join(JACOBIANS)}")
    return mode


def left_jacobian_inv(e: np.ndarray, mode: str = "exact") -> np.ndarray:
    """J(e)^-1 (m, 6, 6) for residuals e (m, 6), exact or approximated."""
    if mode == "exact":
        return se3.left_jacobian_inv(e)
    if mode == "identity":
        return np.broadcast_to(np.eye(6), e.shape[:-1] + (6, 6)).copy()
    return np.eye(6) - 0.5 * se3.curlyhat(e)


def interp_jacobian(alpha: np.ndarray, xi: np.ndarray, mode: str = "exact") -> np.ndarray:
    """A(alpha, xi) (m, 6, 6), exact or approximated."""
    if mode == "exact":
        return se3.interp_jacobian(alpha, xi)
    a = np.asarray(alpha, dtype=float)[..., None, None]
    out = a * np.eye(6)
    if mode == "first-order":
        out = out + 0.5 * (a * a - a) * se3.curlyhat(xi)
    return np.broadcast_to(out, xi.shape[:-1] + (6, 6)).copy()
