"""SO(3): the rotation half of the identity sheet, batched over leading axes.

Conventions (Barfoot, *State Estimation for Robotics*): rotation vectors
``phi`` of shape ``(..., 3)``, rotation matrices ``C = exp(phi^)`` of shape
``(..., 3, 3)``, perturbations on the left, ``C <- exp(dphi^) C``, and ``J`` the
left Jacobian, ``exp((phi + dphi)^) ~ exp((J dphi)^) exp(phi^)``.  The right
Jacobian is ``J(-phi)``.  Every argument may carry leading batch axes; they
broadcast against each other.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import _scalar

__all__ = [
    "hat",
    "vee",
    "exp",
    "log",
    "left_jacobian",
    "left_jacobian_inv",
    "right_jacobian",
    "right_jacobian_inv",
    "interp_jacobian",
]

_LOG_NEAR_PI_BELOW_COS = -0.5
"""so3.log reads the axis from the symmetric part of C once cos(theta) is below this."""


def _vectors(u: ArrayLike, n: int) -> np.ndarray:
    u = np.asarray(u, dtype=float)
    if u.shape[-1:] != (n,):
        raise ValueError(f"expected an array of shape (..., {n}), got {u.shape}")
    return u


def _matrices(m: ArrayLike, n: int) -> np.ndarray:
    m = np.asarray(m, dtype=float)
    if m.shape[-2:] != (n, n):
        raise ValueError(f"expected an array of shape (..., {n}, {n}), got {m.shape}")
    return m


def hat(u: ArrayLike) -> np.ndarray:
    """u^: (..., 3) -> (..., 3, 3), the skew matrix with u^ v = u x v."""
    u = _vectors(u, 3)
    out = np.zeros(u.shape + (3,))
    x, y, z = u[..., 0], u[..., 1], u[..., 2]
    out[..., 0, 1] = -z
    out[..., 0, 2] = y
    out[..., 1, 0] = z
    out[..., 1, 2] = -x
    out[..., 2, 0] = -y
    out[..., 2, 1] = x
    return out


def vee(m: ArrayLike) -> np.ndarray:
    """The inverse of hat: (..., 3, 3) -> (..., 3), read from the lower triangle."""
    m = _matrices(m, 3)
    return np.stack([m[..., 2, 1], m[..., 0, 2], m[..., 1, 0]], axis=-1)


def angle(phi: ArrayLike) -> np.ndarray:
    """|phi|: (..., 3) -> (...)."""
    phi = _vectors(phi, 3)
    return np.sqrt(np.einsum("...i,...i->...", phi, phi))


# w^ entry by entry: the off-diagonal entries of a flattened 3x3 (row by row), the component of w each
# holds and its sign
_OFF_DIAGONAL = np.array([1, 2, 3, 5, 6, 7])
_HAT_COMPONENT = np.array([2, 1, 2, 0, 1, 0])
_HAT_SIGN = np.array([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0])


def assemble(
    c_identity: np.ndarray,
    w: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    a2: np.ndarray | None = None,
    b2: np.ndarray | None = None,
) -> np.ndarray:
    """c_identity 1 + w^ + a b^T (+ a2 b2^T): coefficients (...), vectors (..., 3) -> (..., 3, 3).

    Every closed form of the sheet in one rotation vector reduces to this shape
    (powers of phi^ above the second fold back by phi^3 = -|phi|^2 phi^).
    """
    out = a[..., :, None] * b[..., None, :]
    if a2 is not None:
        out += a2[..., :, None] * b2[..., None, :]
    flat = out.reshape(*out.shape[:-2], 9)  # a view: out is new and contiguous
    flat[..., _OFF_DIAGONAL] += w[..., _HAT_COMPONENT] * _HAT_SIGN
    flat[..., ::4] += c_identity[..., None]
    return out


def exp(phi: ArrayLike) -> np.ndarray:
    """C = exp(phi^) = cos(t) 1 + (1 - cos t) a a^T + sin(t) a^, t = |phi|: (..., 3) -> (..., 3, 3)."""
    phi = _vectors(phi, 3)
    t = angle(phi)
    return assemble(
        np.cos(t), _scalar.sin_over(t)[..., None] * phi, _scalar.one_minus_cos_over2(t)[..., None] * phi, phi
    )


def left_jacobian(phi: ArrayLike) -> np.ndarray:
    """J(phi) = sin(t)/t 1 + (1 - sin(t)/t) a a^T + (1 - cos t)/t a^: (..., 3) -> (..., 3, 3)."""
    phi = _vectors(phi, 3)
    t = angle(phi)
    return assemble(
        _scalar.sin_over(t),
        _scalar.one_minus_cos_over2(t)[..., None] * phi,
        _scalar.t_minus_sin_over3(t)[..., None] * phi,
        phi,
    )


def left_jacobian_inv(phi: ArrayLike) -> np.ndarray:
    """J(phi)^-1 = (t/2) cot(t/2) 1 + (1 - (t/2) cot(t/2)) a a^T - phi^/2: (..., 3) -> (..., 3, 3).

    Singular at t = 2 pi; exact for every t < 2 pi.
    """
    phi = _vectors(phi, 3)
    t = angle(phi)
    d = _scalar.jinv_coefficient(t)
    return assemble(1.0 - d * t * t, -0.5 * phi, d[..., None] * phi, phi)


def right_jacobian(phi: ArrayLike) -> np.ndarray:
    """J_r(phi) = J(-phi): exp((phi + dphi)^) ~ exp(phi^) exp((J_r dphi)^)."""
    return left_jacobian(-_vectors(phi, 3))


def right_jacobian_inv(phi: ArrayLike) -> np.ndarray:
    """J_r(phi)^-1 = J(-phi)^-1."""
    return left_jacobian_inv(-_vectors(phi, 3))


def exp_and_left_jacobian(phi: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(exp(phi^), J(phi)) sharing the angle and coefficients: (..., 3) -> 2 x (..., 3, 3)."""
    phi = _vectors(phi, 3)
    t = angle(phi)
    a = _scalar.sin_over(t)
    b_phi = _scalar.one_minus_cos_over2(t)[..., None] * phi
    c = assemble(np.cos(t), a[..., None] * phi, b_phi, phi)
    return c, assemble(a, b_phi, _scalar.t_minus_sin_over3(t)[..., None] * phi, phi)


def log(c: ArrayLike) -> np.ndarray:
    """phi = log(C)^v with |phi| in [0, pi]: (..., 3, 3) -> (..., 3).

    The angle is atan2(sin, cos) of the antisymmetric part and the trace,
    accurate at 0 and at pi.  Near pi the axis comes from the symmetric part,
    ``(C + C^T)/2 - cos(t) 1 = (1 - cos t) a a^T``, its sign from the
    antisymmetric part; at exactly pi either sign is a valid answer.
    """
    c = _matrices(c, 3)
    w = 0.5 * np.stack(
        [c[..., 2, 1] - c[..., 1, 2], c[..., 0, 2] - c[..., 2, 0], c[..., 1, 0] - c[..., 0, 1]], axis=-1
    )  # sin(t) a
    s = np.sqrt(np.einsum("...i,...i->...", w, w))
    cos_t = 0.5 * (np.trace(c, axis1=-2, axis2=-1) - 1.0)
    t = np.arctan2(s, cos_t)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 0.0, t / np.where(s > 0.0, s, 1.0), 1.0)
    phi = scale[..., None] * w

    near_pi = cos_t < _LOG_NEAR_PI_BELOW_COS
    if near_pi.any():
        cn, wn, tn, cos_n = c[near_pi], w[near_pi], t[near_pi], cos_t[near_pi]
        sym = 0.5 * (cn + np.swapaxes(cn, -1, -2))
        idx = np.arange(3)
        sym[..., idx, idx] -= cos_n[..., None]
        k = np.argmax(sym[..., idx, idx], axis=-1)
        col = np.take_along_axis(sym, k[..., None, None], axis=-1)[..., 0]
        axis = col / np.linalg.norm(col, axis=-1, keepdims=True)
        sign = np.where(np.einsum("...i,...i->...", axis, wn) < 0.0, -1.0, 1.0)
        phi[near_pi] = (sign * tn)[..., None] * axis
    return phi


def interp_jacobian(alpha: ArrayLike, phi: ArrayLike) -> np.ndarray:
    """A(alpha, phi) = alpha J(alpha phi) J(phi)^-1: alpha (...), phi (..., 3) -> (..., 3, 3).

    ``(exp(dphi^) C)^alpha ~ (1 + (A(alpha, phi) dphi)^) C^alpha`` with ``C = exp(phi^)``.
    """
    alpha = np.asarray(alpha, dtype=float)
    phi = _vectors(phi, 3)
    return alpha[..., None, None] * (left_jacobian(alpha[..., None] * phi) @ left_jacobian_inv(phi))
