"""The sheet's series forms, truncated to a number of terms, for any square operator.

Each function takes ``x`` of shape ``(..., k, k)``: a 3x3 ``phi^``, a 4x4
``xi^`` or a 6x6 curly-wedge ``xi^`` (batched over leading axes), and
``n_terms``, the number of terms ``n = 0 .. n_terms - 1`` summed.  They are the
definitions the closed forms in ``so3`` and ``se3`` are checked against:

- ``exp_series``:       sum x^n / n!                  (C, T, Ad)
- ``jacobian_series``:  sum x^n / (n + 1)!            (J, the SE(3) J)
- ``jacobian_inv_series``: sum B_n / n! x^n           (J^-1; converges for |phi| < 2 pi)
- ``interp_jacobian_series``: sum F_n(alpha) / n! x^n (A(alpha, .); |phi| < 2 pi)
- ``q_series``: the double series of the Q block.

Bernoulli numbers use ``B_1 = -1/2``; ``F_n`` is Faulhaber's polynomial
``F_n(alpha) = 1/(n+1) sum_{m=0}^{n} C(n+1, m) B_m alpha^(n+1-m)``, so that
``F_n(alpha) = sum_{k=0}^{alpha-1} k^n`` at whole alpha.
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache
from math import comb, factorial

import numpy as np
from numpy.typing import ArrayLike

from . import so3
from ._scalar import bernoulli_numbers
from .so3 import _vectors

__all__ = [
    "bernoulli",
    "faulhaber",
    "exp_series",
    "jacobian_series",
    "jacobian_inv_series",
    "interp_jacobian_series",
    "q_series",
]


@cache
def _bernoulli_cached(n: int) -> tuple[Fraction, ...]:
    return tuple(bernoulli_numbers(n))


def bernoulli(n: int) -> Fraction:
    """The Bernoulli number B_n (B_1 = -1/2), exactly."""
    return _bernoulli_cached(n + 1)[n]


@cache
def _faulhaber_coefficients(n: int) -> tuple[float, ...]:
    """The coefficients of alpha^(n+1-m), m = 0..n, of F_n."""
    b = bernoulli_numbers(n + 1)
    return tuple(float(Fraction(comb(n + 1, m)) * b[m] / (n + 1)) for m in range(n + 1))


def faulhaber(n: int, alpha: ArrayLike) -> np.ndarray:
    """F_n(alpha) = 1/(n+1) sum_{m=0}^{n} C(n+1, m) B_m alpha^(n+1-m), elementwise over alpha (...)."""
    alpha = np.asarray(alpha, dtype=float)
    return sum(c * alpha ** (n + 1 - m) for m, c in enumerate(_faulhaber_coefficients(n)))


def _power_sum(x: np.ndarray, weights) -> np.ndarray:
    """sum_n w_n x^n with w_n of shape (...) or scalar, x (..., k, k)."""
    k = x.shape[-1]
    power = np.broadcast_to(np.eye(k), x.shape).copy()
    total = None
    for n, w in enumerate(weights):
        if n > 0:
            power = power @ x
        term = np.asarray(w, dtype=float)[..., None, None] * power
        total = term if total is None else total + term
    return total


def exp_series(x: ArrayLike, n_terms: int) -> np.ndarray:
    """sum_{n < n_terms} x^n / n!: (..., k, k) -> (..., k, k)."""
    x = np.asarray(x, dtype=float)
    return _power_sum(x, (1.0 / factorial(n) for n in range(n_terms)))


def jacobian_series(x: ArrayLike, n_terms: int) -> np.ndarray:
    """sum_{n < n_terms} x^n / (n + 1)!: (..., k, k) -> (..., k, k)."""
    x = np.asarray(x, dtype=float)
    return _power_sum(x, (1.0 / factorial(n + 1) for n in range(n_terms)))


def jacobian_inv_series(x: ArrayLike, n_terms: int) -> np.ndarray:
    """sum_{n < n_terms} B_n / n! x^n: (..., k, k) -> (..., k, k)."""
    x = np.asarray(x, dtype=float)
    b = _bernoulli_cached(n_terms)
    return _power_sum(x, (float(b[n] / factorial(n)) for n in range(n_terms)))


def interp_jacobian_series(alpha: ArrayLike, x: ArrayLike, n_terms: int) -> np.ndarray:
    """sum_{n < n_terms} F_n(alpha) / n! x^n: alpha (...), x (..., k, k) -> (..., k, k)."""
    x = np.asarray(x, dtype=float)
    return _power_sum(x, (faulhaber(n, alpha) / factorial(n) for n in range(n_terms)))


def q_series(xi: ArrayLike, n_terms: int) -> np.ndarray:
    """Q = sum_{n + m < n_terms} (phi^)^n rho^ (phi^)^m / (n + m + 2)!: (..., 6) -> (..., 3, 3)."""
    xi = _vectors(xi, 6)
    p = so3.hat(xi[..., 3:])
    r = so3.hat(xi[..., :3])
    powers = [np.broadcast_to(np.eye(3), p.shape)]
    for _ in range(1, n_terms):
        powers.append(powers[-1] @ p)
    total = np.zeros(p.shape)
    for n in range(n_terms):
        left = powers[n] @ r
        for m in range(n_terms - n):
            total = total + (left @ powers[m]) / factorial(n + m + 2)
    return total
