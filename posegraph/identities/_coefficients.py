"""The printed scalar coefficients of the sheet's closed forms, evaluated as printed at every angle.

A coefficient ``(sum c t^p f(t)) / (d t^k)``, ``f`` in {1, sin, cos}, is
evaluated below 1.5 rad from the exact (rational) Taylor series of that very
expression, and above from the expression itself; so the printed formula is
judged at 1e-8 and at 0, not a rounding of it.  ``t`` is the rotation angle
``|phi|`` (shape ``(n,)`` in, ``(n,)`` out).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction
from math import factorial

import numpy as np

_Term = tuple[int, int, str]  # c * t^p * f(t), f in {"1", "sin", "cos"}
_TAYLOR_DEGREE = 48
_SERIES_BELOW = 1.5


def _taylor(f: str, k: int) -> Fraction:
    """k-th Taylor coefficient of 1, sin or cos at 0."""
    if f == "1":
        return Fraction(int(k == 0))
    if f == "sin":
        return Fraction((-1) ** ((k - 1) // 2), factorial(k)) if k % 2 == 1 else Fraction(0)
    if f == "cos":
        return Fraction((-1) ** (k // 2), factorial(k)) if k % 2 == 0 else Fraction(0)
    raise ValueError(f)


def _coefficient(numerator: Sequence[_Term], denominator: int, power: int) -> Callable[[np.ndarray], np.ndarray]:
    """The printed scalar (sum c t^p f(t)) / (denominator t^power), accurate at every angle.

    Below 1.5 rad it is the exact Taylor series of that very expression (its
    first ``power`` coefficients must vanish, else the printed coefficient is
    singular at 0 and this raises ValueError); above, the expression itself.
    """
    coeffs = [Fraction(0)] * (_TAYLOR_DEGREE + power + 1)
    for c, p, f in numerator:
        for k in range(len(coeffs) - p):
            coeffs[k + p] += c * _taylor(f, k)
    if any(coeffs[:power]):
        raise ValueError(f"printed coefficient {numerator}/{denominator} t^{power} is singular at 0")
    horner = np.array([float(c / denominator) for c in coeffs[power:]][::-1])
    fn = {"1": np.ones_like, "sin": np.sin, "cos": np.cos}

    def value(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        big = np.where(t < _SERIES_BELOW, _SERIES_BELOW, t)
        closed = sum(c * big**p * fn[f](big) for c, p, f in numerator) / (denominator * big**power)
        small = np.polyval(horner, t)
        return np.where(t < _SERIES_BELOW, small, closed)

    return value


def _half_cot_half(t: np.ndarray) -> np.ndarray:
    """(t/2) cot(t/2), 1 at t = 0 (no cancellation: a ratio of two small numbers)."""
    h = 0.5 * np.where(t > 0.0, t, 1.0)
    return np.where(t > 0.0, h / np.tan(h), 1.0)


# SO(3): C and J
_SIN_OVER = _coefficient([(1, 0, "sin")], 1, 1)  # sin t / t
_ONE_MINUS_COS = _coefficient([(1, 0, "1"), (-1, 0, "cos")], 1, 0)  # 1 - cos t
_ONE_MINUS_COS_OVER = _coefficient([(1, 0, "1"), (-1, 0, "cos")], 1, 1)  # (1 - cos t)/t
# SE(3): T, and Q
_ONE_MINUS_COS_OVER2 = _coefficient([(1, 0, "1"), (-1, 0, "cos")], 1, 2)  # (1 - cos t)/t^2
_T_MINUS_SIN_OVER3 = _coefficient([(1, 1, "1"), (-1, 0, "sin")], 1, 3)  # (t - sin t)/t^3
# curly T = exp(xi^curly)
_AD1 = _coefficient([(3, 0, "sin"), (-1, 1, "cos")], 2, 1)  # (3 sin t - t cos t)/(2 t)
_AD2 = _coefficient([(4, 0, "1"), (-1, 1, "sin"), (-4, 0, "cos")], 2, 2)  # (4 - t sin t - 4 cos t)/(2 t^2)
_AD3 = _coefficient([(1, 0, "sin"), (-1, 1, "cos")], 2, 3)  # (sin t - t cos t)/(2 t^3)
_AD4 = _coefficient([(2, 0, "1"), (-1, 1, "sin"), (-2, 0, "cos")], 2, 4)  # (2 - t sin t - 2 cos t)/(2 t^4)
# curly J
_JAC2 = _coefficient([(4, 1, "1"), (-5, 0, "sin"), (1, 1, "cos")], 2, 3)  # (4t - 5 sin t + t cos t)/(2 t^3)
_JAC4 = _coefficient([(2, 1, "1"), (-3, 0, "sin"), (1, 1, "cos")], 2, 5)  # (2t - 3 sin t + t cos t)/(2 t^5)
_JAC_COEFFS = (_AD2, _JAC2, _AD4, _JAC4)  # the printed coefficients of (.)^1 .. (.)^4 in curly J
# Q
_Q3 = _coefficient([(1, 2, "1"), (2, 0, "cos"), (-2, 0, "1")], 2, 4)  # (t^2 + 2 cos t - 2)/(2 t^4)
