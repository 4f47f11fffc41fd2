"""Residuals and batched matrix helpers shared by every section of the identity sheet.

All arrays are batches: a leading sample axis ``n``, then a vector ``(n, d)``
or a matrix ``(n, r, c)``.  The shape-strict helpers (``_hat6``, ``_curly6``,
``_mm``) raise :class:`IllTyped` instead of broadcasting, so that an ill-typed
printed line is reported as such and not evaluated by accident.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from types import ModuleType

import numpy as np

from posegraph.lie import se3, series, so3

from ._order import Errors

EXP_TERMS = 60
JACOBIAN_TERMS = 60
BERNOULLI_TERMS = 90  # sum B_n/n! x^n and sum F_n/n! x^n converge like (|phi|/2pi)^n: 2^-90 at pi
Q_TERMS = 40

ArrayMap = Callable[[np.ndarray], np.ndarray]
"""A batched map of arrays: a wedge, exp, a closed form."""


class IllTyped(ValueError):
    """Raised when a printed expression cannot be evaluated: its shapes do not match."""


# --------------------------------------------------------------------------- residuals


def _norms(a: np.ndarray) -> np.ndarray:
    """Per-sample Frobenius norm of a batch (n, ...) -> (n,)."""
    a = np.asarray(a, dtype=float)
    return np.sqrt(np.sum(a.reshape(a.shape[0], -1) ** 2, axis=1))


def _scale(n: int, terms: Sequence[np.ndarray]) -> np.ndarray:
    """Per-sample max(1, ||term||...) (n,)."""
    return np.maximum.reduce([np.ones(n)] + [_norms(t) for t in terms])


def _eq(lhs: np.ndarray, rhs: np.ndarray, *terms: np.ndarray) -> float:
    """max over samples of ||lhs - rhs|| / max(1, ||lhs||, ||rhs||, ||term||...); IllTyped if the shapes differ."""
    lhs, rhs = np.asarray(lhs, dtype=float), np.asarray(rhs, dtype=float)
    if lhs.shape != rhs.shape:
        raise IllTyped(f"the two sides have shapes {lhs.shape[1:]} and {rhs.shape[1:]}")
    return float(np.max(_norms(lhs - rhs) / _scale(lhs.shape[0], (lhs, rhs) + terms)))


def _errors_eq(lhs: np.ndarray, rhs: np.ndarray, *terms: np.ndarray) -> np.ndarray:
    """Per-sample relative residuals (n,), as in :func:`_eq` (for order fits)."""
    return _norms(lhs - rhs) / _scale(lhs.shape[0], (lhs, rhs) + terms)


def _about_0(x: np.ndarray, lhs: ArrayMap, rhs: ArrayMap) -> Errors:
    """The residuals of lhs(h x) ~ rhs(h x) at size h, x a batch of directions (n, d), for an order fit."""
    return lambda h: _errors_eq(lhs(h * x), rhs(h * x))


# --------------------------------------------------------------------------- matrix helpers


def _eye(n: int, k: int) -> np.ndarray:
    """n identities (n, k, k)."""
    return np.broadcast_to(np.eye(k), (n, k, k))


def _t(a: np.ndarray) -> np.ndarray:
    """Transpose of the last two axes."""
    return np.swapaxes(a, -1, -2)


def _mv(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Matrix times vector, sample by sample: (..., r, c), (..., c) -> (..., r)."""
    return np.einsum("...ij,...j->...i", m, v)


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a b^T, sample by sample: (..., r), (..., c) -> (..., r, c)."""
    return a[..., :, None] * b[..., None, :]


def _s(c: np.ndarray | float) -> np.ndarray:
    """A per-sample scalar (n,) broadcast over matrices (n, 1, 1)."""
    return np.asarray(c, dtype=float)[..., None, None]


def _trace(a: np.ndarray) -> np.ndarray:
    """Traces (n,) of matrices (n, k, k)."""
    return np.trace(a, axis1=-2, axis2=-1)


def _pow(a: np.ndarray, k: int) -> np.ndarray:
    """a^k, sample by sample."""
    return np.linalg.matrix_power(a, k)


def _blocks(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The block matrix [[a, b], [c, d]], sample by sample."""
    return np.concatenate([np.concatenate([a, b], axis=-1), np.concatenate([c, d], axis=-1)], axis=-2)


def _hat6(x: np.ndarray) -> np.ndarray:
    """The 4x4 wedge of a batch of 6-vectors (n, 6), refusing anything else."""
    if x.ndim != 2 or x.shape[-1] != 6:
        raise IllTyped(f"^ takes a 6-vector, got shape {x.shape[1:]}")
    return se3.hat(x)


def _curly6(x: np.ndarray) -> np.ndarray:
    """The 6x6 curly wedge of a batch of 6-vectors (n, 6), refusing anything else."""
    if x.ndim != 2 or x.shape[-1] != 6:
        raise IllTyped(f"the curly wedge takes a 6-vector, got shape {x.shape[1:]}")
    return se3.curlyhat(x)


def _mm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Matrix product that refuses mismatched inner dimensions instead of broadcasting."""
    if a.shape[-1] != b.shape[-2]:
        raise IllTyped(f"cannot multiply {a.shape[-2:]} by {b.shape[-2:]}")
    return a @ b


def _exp(m: np.ndarray) -> np.ndarray:
    """exp(m) from the series sum m^n/n! (the sheet's definition), EXP_TERMS terms."""
    return series.exp_series(m, EXP_TERMS)


def _curly_exp(xi: np.ndarray) -> np.ndarray:
    """curlyT = exp(xi^curly) (n, 6, 6) of twists (n, 6), computed as se3.adjoint(se3.exp(xi))."""
    return se3.adjoint(se3.exp(xi))


_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)
_QUAD = tuple(zip(0.5 * (_GL_X + 1.0), 0.5 * _GL_W, strict=True))
"""(alpha, weight) of 24-point Gauss-Legendre on [0, 1]."""


def _integral01(f: Callable[[float], np.ndarray]) -> np.ndarray:
    """int_0^1 f(alpha) d alpha, 24-point Gauss-Legendre (exact to rounding for these entire integrands)."""
    return sum(w * f(a) for a, w in _QUAD)


# --------------------------------------------------------------------------- logarithms on a chosen branch


def _so3_log_near(c: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """log(C)^v (n, 3) of C (n, 3, 3) on the branch nearest ref (|phi| may pass pi), so C^alpha is continuous in C."""
    phi = so3.log(c)
    t = so3.angle(phi)
    alt = phi * (1.0 - 2.0 * np.pi / np.where(t > 0.0, t, 1.0))[:, None]  # same rotation, angle t - 2 pi
    use_alt = (t > 0.0) & (np.linalg.norm(alt - ref, axis=-1) < np.linalg.norm(phi - ref, axis=-1))
    return np.where(use_alt[:, None], alt, phi)


def _se3_log_near(t: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """log(T)^v = [rho, phi] (n, 6) of T (n, 4, 4) with phi on the branch nearest ref[:, 3:]."""
    phi = _so3_log_near(t[:, :3, :3], ref[:, 3:])
    rho = _mv(so3.left_jacobian_inv(phi), t[:, :3, 3])
    return np.concatenate([rho, phi], axis=-1)


def _interp_perturbation(
    group: ModuleType,
    log_near: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x: np.ndarray,
    alpha: np.ndarray,
    d: np.ndarray,
) -> Errors:
    """The residuals of (exp(h d^) X)^alpha ~ (1 + (A(alpha, x) h d)^) X^alpha at size h, X = exp(x^).

    ``group`` is ``so3`` (x, d (n, 3)) or ``se3`` (x, d (n, 6)), alpha (n,); the power of the perturbed X is
    exp(alpha log(.)^) with the logarithm ``log_near`` taken on the branch continuous from x.
    """
    g = group.exp(x)
    ga = group.exp(alpha[:, None] * x)
    a = group.interp_jacobian(alpha, x)
    i = _eye(len(x), g.shape[-1])

    def errors(h: float) -> np.ndarray:
        perturbed = log_near(group.exp(h * d) @ g, x)
        lhs = group.exp(alpha[:, None] * perturbed)
        return _errors_eq(lhs, (i + group.hat(_mv(a, h * d))) @ ga)

    return errors
