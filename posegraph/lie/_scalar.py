"""Scalar coefficients of the SO(3)/SE(3) closed forms, accurate at every angle.

Each coefficient is an even function of the rotation angle ``theta`` that the
closed forms divide by a power of ``theta``.  Below ``SERIES_BELOW`` radians it
is evaluated from its Taylor series in ``theta**2`` (exact rational
coefficients, truncated when the next term is below 1e-20 of the first), above
it from the closed form, where the cancellation left is harmless.  So no
coefficient loses digits near 0 and none is NaN at exactly 0.

All functions take an array of angles ``(...)`` and return an array ``(...)``.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from math import factorial

import numpy as np

SERIES_BELOW = 1.0
"""Angles (rad) below which the Taylor series is used instead of the closed form."""

_TRUNCATION = 1e-20


def bernoulli_numbers(n: int) -> list[Fraction]:
    """Bernoulli numbers B_0..B_{n-1} as exact fractions, with B_1 = -1/2.

    From the tangent numbers T_k (integers, Brent and Harvey's in-place recurrence, "Fast computation
    of Bernoulli, Tangent and Secant numbers", 2011): ``B_2k = (-1)^(k-1) 2k T_k / (4^k (4^k - 1))``;
    the odd ones past B_1 are 0.  Integer arithmetic only, a few hundred operations at n = 42."""
    half = (n - 1) // 2  # B_2 .. B_2half
    t = [0] * (half + 1)
    if half >= 1:
        t[1] = 1
    for k in range(2, half + 1):
        t[k] = (k - 1) * t[k - 1]
    for k in range(2, half + 1):
        for j in range(k, half + 1):
            t[j] = (j - k) * t[j - 1] + (j - k + 2) * t[j]
    b = [Fraction(0)] * n
    if n > 0:
        b[0] = Fraction(1)
    if n > 1:
        b[1] = Fraction(-1, 2)
    for k in range(1, half + 1):
        b[2 * k] = Fraction((-1) ** (k - 1) * 2 * k * t[k], 4**k * (4**k - 1))
    return b


def _truncate(coefficients: list[Fraction], theta_max: float) -> np.ndarray:
    """Keep the terms c_k theta^(2k) that matter to 1e-20 relative at theta_max."""
    c0 = abs(float(coefficients[0]))
    kept = []
    for k, c in enumerate(coefficients):
        kept.append(float(c))
        if k > 0 and abs(float(c)) * theta_max ** (2 * k) < _TRUNCATION * c0:
            break
    else:  # pragma: no cover - the coefficient lists below are long enough
        raise ValueError("series truncated before convergence")
    return np.array(kept[::-1])  # highest power first, for Horner


def _horner(reversed_coefficients: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.full_like(x, reversed_coefficients[0])
    for c in reversed_coefficients[1:]:
        out *= x
        out += c
    return out


_N = 20  # terms generated before truncation (at most 14 are kept at SERIES_BELOW = 1)
_B = bernoulli_numbers(2 * _N + 2)

_SERIES = {
    # sin(t)/t
    "a": [Fraction((-1) ** k, factorial(2 * k + 1)) for k in range(_N)],
    # (1 - cos t)/t^2
    "b": [Fraction((-1) ** k, factorial(2 * k + 2)) for k in range(_N)],
    # (t - sin t)/t^3
    "c": [Fraction((-1) ** k, factorial(2 * k + 3)) for k in range(_N)],
    # (1 - (t/2) cot(t/2))/t^2 = sum_{n>=1} (-1)^(n+1) B_2n t^(2n-2) / (2n)!
    "d": [(-1) ** (n + 1) * _B[2 * n] / factorial(2 * n) for n in range(1, _N + 1)],
    # (t^2 + 2 cos t - 2)/(2 t^4)
    "q3": [Fraction((-1) ** j, factorial(2 * j + 4)) for j in range(_N)],
    # (2t - 3 sin t + t cos t)/(2 t^5)
    "q4": [Fraction((-1) ** j * (j + 1), factorial(2 * j + 5)) for j in range(_N)],
}
_HORNER = {name: _truncate(c, SERIES_BELOW) for name, c in _SERIES.items()}


def _coefficient(name: str, closed: Callable[[np.ndarray], np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
    horner = _HORNER[name]

    def f(theta: np.ndarray) -> np.ndarray:
        theta = np.asarray(theta, dtype=float)
        small = theta < SERIES_BELOW
        if small.all():
            return _horner(horner, theta * theta)
        out = closed(np.where(small, SERIES_BELOW, theta))
        if small.any():
            ts = theta[small]
            out[small] = _horner(horner, ts * ts)
        return out

    f.__name__ = name
    return f


def _a(t: np.ndarray) -> np.ndarray:
    return np.sin(t) / t


def _b(t: np.ndarray) -> np.ndarray:
    s = np.sin(0.5 * t)
    return 2.0 * s * s / (t * t)


def _c(t: np.ndarray) -> np.ndarray:
    return (t - np.sin(t)) / t**3


def _d(t: np.ndarray) -> np.ndarray:
    h = 0.5 * t
    return (1.0 - h * np.cos(h) / np.sin(h)) / (t * t)


def _q3(t: np.ndarray) -> np.ndarray:
    return (t * t + 2.0 * np.cos(t) - 2.0) / (2.0 * t**4)


def _q4(t: np.ndarray) -> np.ndarray:
    return (2.0 * t - 3.0 * np.sin(t) + t * np.cos(t)) / (2.0 * t**5)


sin_over = _coefficient("a", _a)
"""sin(t)/t."""
one_minus_cos_over2 = _coefficient("b", _b)
"""(1 - cos t)/t^2."""
t_minus_sin_over3 = _coefficient("c", _c)
"""(t - sin t)/t^3."""
jinv_coefficient = _coefficient("d", _d)
"""(1 - (t/2) cot(t/2))/t^2, the phi^ phi^ coefficient of J^-1."""
q_coefficient3 = _coefficient("q3", _q3)
"""(t^2 + 2 cos t - 2)/(2 t^4), the third coefficient of the Q block."""
q_coefficient4 = _coefficient("q4", _q4)
"""(2t - 3 sin t + t cos t)/(2 t^5), the fourth coefficient of the Q block."""
