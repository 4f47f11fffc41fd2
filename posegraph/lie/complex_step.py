"""Complex-analytic SO(3)/SE(3) exp, log and quaternion maps, for complex-step derivatives (numpy only).

The same functions as ``so3``/``se3``/``rotations`` (the sheet's conventions: ``xi = [rho, phi]``,
quaternions ``[x, y, z, w]`` with ``w >= 0``), written so that a complex input ``x + i h d`` gives
``f(x) + i h Df(x)[d]`` to rounding: no ``abs``, no norms with conjugates, no ``arctan2``; branches
are chosen on real parts only.  ``numerical.complex_step_jacobian`` then reads derivatives to
float64 precision (no cancellation), the judge of the conventions' Jacobians.  Real inputs give
the float64 values of the closed forms; batched over leading axes.
"""

from __future__ import annotations

from math import factorial

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "hat",
    "so3_exp",
    "so3_exp_and_left_jacobian",
    "so3_log",
    "se3_exp",
    "se3_log",
    "se3_inverse",
    "quaternion_from_matrix",
    "matrix_from_quaternion",
]

_SMALL = 1e-3
"""|theta^2| below which the coefficients come from their Taylor series (6 terms: error < 1e-25)."""
_TERMS = 7


def _array(x: ArrayLike) -> np.ndarray:
    x = np.asarray(x)
    return x if np.iscomplexobj(x) else x.astype(float)


def hat(u: ArrayLike) -> np.ndarray:
    """u^ (..., 3) -> (..., 3, 3), the dtype kept."""
    u = _array(u)
    out = np.zeros(u.shape + (3,), dtype=u.dtype)
    x, y, z = u[..., 0], u[..., 1], u[..., 2]
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -z, y, -x
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = z, -y, x
    return out


def _series(x: np.ndarray, shift: int) -> np.ndarray:
    """sum_k (-x)^k / (2k + shift)!, x = theta^2."""
    return sum((-x) ** k / factorial(2 * k + shift) for k in range(_TERMS))


def _coefficients(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(sin t / t, (1 - cos t) / t^2, (t - sin t) / t^3) of x = t^2, analytic in x."""
    small = np.abs(x.real) < _SMALL
    safe = np.where(small, 1.0, x)
    t = np.sqrt(safe)
    s, c = np.sin(t), np.cos(t)
    closed = (s / t, (1 - c) / safe, (t - s) / (safe * t))
    return tuple(np.where(small, _series(x, shift), value) for shift, value in zip((1, 2, 3), closed))


def so3_exp_and_left_jacobian(phi: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(C, J) (..., 3, 3) of rotation vectors (..., 3): C = 1 + a phi^ + b phi^2, J = 1 + b phi^ + c phi^2."""
    phi = _array(phi)
    a, b, c = (v[..., None, None] for v in _coefficients(np.einsum("...i,...i->...", phi, phi)))
    p = hat(phi)
    p2 = p @ p
    eye = np.eye(3)
    return eye + a * p + b * p2, eye + b * p + c * p2


def so3_exp(phi: ArrayLike) -> np.ndarray:
    """C = exp(phi^): (..., 3) -> (..., 3, 3)."""
    return so3_exp_and_left_jacobian(phi)[0]


def quaternion_from_matrix(c: ArrayLike) -> np.ndarray:
    """Unit quaternions [x, y, z, w] (..., 4), w >= 0 (real part), of rotation matrices (..., 3, 3).

    Shepperd's method, the candidate picked on real parts; normalised by sqrt(q.q) (no conjugate)."""
    c = _array(c)
    m = [c[..., i, i] for i in range(3)]
    trace = m[0] + m[1] + m[2]
    skew = [c[..., 2, 1] - c[..., 1, 2], c[..., 0, 2] - c[..., 2, 0], c[..., 1, 0] - c[..., 0, 1]]
    sym = {(i, j): c[..., i, j] + c[..., j, i] for i, j in ((0, 1), (0, 2), (1, 2))}
    radicands = [1.0 + trace] + [1.0 + 2.0 * m[k] - trace for k in range(3)]
    cands = []
    for k, rad in enumerate(radicands):
        r = 2.0 * np.sqrt(np.where(rad.real > 0.0, rad, 1.0))
        if k == 0:
            q = [skew[0] / r, skew[1] / r, skew[2] / r, 0.25 * r]
        else:
            i = k - 1
            q = [sym[tuple(sorted((i, j)))] / r if j != i else 0.25 * r for j in range(3)] + [skew[i] / r]
        cands.append(np.stack(q, axis=-1))
    pick = np.argmax(np.stack([rad.real for rad in radicands], axis=-1), axis=-1)
    q = np.take_along_axis(np.stack(cands, axis=-2), pick[..., None, None], axis=-2)[..., 0, :]
    q = q / np.sqrt(np.einsum("...i,...i->...", q, q))[..., None]
    return np.where(q[..., 3:4].real < 0.0, -q, q)


def matrix_from_quaternion(q: ArrayLike) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions [x, y, z, w] (..., 4) (not normalised here)."""
    q = _array(q)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _atan_over(u: np.ndarray) -> np.ndarray:
    """atan(sqrt(u)) / sqrt(u), analytic in u (series for small u)."""
    small = np.abs(u.real) < _SMALL
    safe = np.where(small, 1.0, u)
    r = np.sqrt(safe)
    series = sum((-u) ** k / (2 * k + 1) for k in range(_TERMS + 4))
    return np.where(small, series, np.arctan(r) / r)


def so3_log(c: ArrayLike) -> np.ndarray:
    """phi (..., 3), |phi| in [0, pi], of rotation matrices (..., 3, 3): 2 atan2(|v|, w) v / |v| of the
    quaternion [v, w], in two analytic pieces (below and above pi/2)."""
    q = quaternion_from_matrix(c)
    v, w = q[..., :3], q[..., 3]
    n2 = np.einsum("...i,...i->...", v, v)
    low = w.real * w.real >= n2.real  # angle below pi/2
    w_safe = np.where(low, w, 1.0)
    ratio_low = 2.0 / w_safe * _atan_over(n2 / (w_safe * w_safe))
    s = np.sqrt(np.where(low, 1.0, n2))
    ratio_high = 2.0 * (np.pi / 2 - np.arctan(w / s)) / s
    return np.where(low, ratio_low, ratio_high)[..., None] * v


def se3_exp(xi: ArrayLike) -> np.ndarray:
    """T = [[C, J rho], [0, 1]]: (..., 6) -> (..., 4, 4)."""
    xi = _array(xi)
    c, j = so3_exp_and_left_jacobian(xi[..., 3:])
    out = np.zeros(xi.shape[:-1] + (4, 4), dtype=c.dtype)
    out[..., :3, :3] = c
    out[..., :3, 3] = np.einsum("...ij,...j->...i", j, xi[..., :3])
    out[..., 3, 3] = 1.0
    return out


def se3_log(t: ArrayLike) -> np.ndarray:
    """xi = [J(phi)^-1 r, phi]: (..., 4, 4) -> (..., 6), J^-1 r by a linear solve."""
    t = _array(t)
    phi = so3_log(t[..., :3, :3])
    _, j = so3_exp_and_left_jacobian(phi)
    rho = np.linalg.solve(j, t[..., :3, 3:4])[..., 0]
    return np.concatenate([rho, phi], axis=-1)


def se3_inverse(t: ArrayLike) -> np.ndarray:
    """T^-1 = [[C^T, -C^T r], [0, 1]], the dtype kept: (..., 4, 4) -> (..., 4, 4)."""
    t = _array(t)
    ct = np.swapaxes(t[..., :3, :3], -1, -2)
    out = np.zeros_like(t)
    out[..., :3, :3] = ct
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", ct, t[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out
