"""SE(3): the pose half of the identity sheet, batched over leading axes.

Conventions (Barfoot, *State Estimation for Robotics*): twists
``xi = [rho, phi]`` of shape ``(..., 6)``, translation part first; poses
``T = exp(xi^)`` as 4x4 matrices ``(..., 4, 4)``; perturbations on the left,
``T <- exp(dxi^) T``; ``J`` the left Jacobian, with blocks
``[[J(phi), Q(xi)], [0, J(phi)]]``; the right Jacobian is ``J(-xi)``;
``Ad(T) = [[C, r^ C], [0, C]]`` (6x6) with ``r = J(phi) rho``.
Points are homogeneous, ``p = [eps, eta]`` of shape ``(..., 4)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import _scalar, so3
from .rotations import homogeneous, homogeneous_inverse
from .so3 import _matrices, _vectors

__all__ = [
    "hat",
    "vee",
    "curlyhat",
    "curlyvee",
    "odot",
    "circledcirc",
    "exp",
    "log",
    "inverse",
    "adjoint",
    "left_jacobian",
    "left_jacobian_inv",
    "right_jacobian",
    "right_jacobian_inv",
    "q_matrix",
    "interp_jacobian",
    "interpolate",
]


def _blocks(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """[[a, b], [0, c]] from 3x3 blocks (...): the 6x6 upper block-triangular matrix."""
    shape = np.broadcast_shapes(a.shape, b.shape, c.shape)
    out = np.zeros(shape[:-2] + (6, 6))
    out[..., :3, :3] = a
    out[..., :3, 3:] = b
    out[..., 3:, 3:] = c
    return out


def hat(xi: ArrayLike) -> np.ndarray:
    """xi^ = [[phi^, rho], [0^T, 0]]: (..., 6) -> (..., 4, 4)."""
    xi = _vectors(xi, 6)
    out = np.zeros(xi.shape[:-1] + (4, 4))
    out[..., :3, :3] = so3.hat(xi[..., 3:])
    out[..., :3, 3] = xi[..., :3]
    return out


def vee(x: ArrayLike) -> np.ndarray:
    """The inverse of hat: (..., 4, 4) -> (..., 6)."""
    x = _matrices(x, 4)
    return np.concatenate([x[..., :3, 3], so3.vee(x[..., :3, :3])], axis=-1)


def curlyhat(xi: ArrayLike) -> np.ndarray:
    """The curly wedge xi^ = ad(xi^) = [[phi^, rho^], [0, phi^]]: (..., 6) -> (..., 6, 6)."""
    xi = _vectors(xi, 6)
    phi_hat = so3.hat(xi[..., 3:])
    return _blocks(phi_hat, so3.hat(xi[..., :3]), phi_hat)


def curlyvee(x: ArrayLike) -> np.ndarray:
    """The inverse of curlyhat: (..., 6, 6) -> (..., 6)."""
    x = _matrices(x, 6)
    return np.concatenate([so3.vee(x[..., :3, 3:]), so3.vee(x[..., :3, :3])], axis=-1)


def odot(p: ArrayLike) -> np.ndarray:
    """p^odot = [[eta 1, -eps^], [0^T, 0^T]]: (..., 4) -> (..., 4, 6), with xi^ p = p^odot xi."""
    p = _vectors(p, 4)
    out = np.zeros(p.shape[:-1] + (4, 6))
    idx = np.arange(3)
    out[..., idx, idx] = p[..., 3:4]
    out[..., :3, 3:] = -so3.hat(p[..., :3])
    return out


def circledcirc(p: ArrayLike) -> np.ndarray:
    """p^circledcirc = [[0, eps], [-eps^, 0]]: (..., 4) -> (..., 6, 4), with p^T xi^ = xi^T p^circledcirc."""
    p = _vectors(p, 4)
    out = np.zeros(p.shape[:-1] + (6, 4))
    out[..., :3, 3] = p[..., :3]
    out[..., 3:, :3] = -so3.hat(p[..., :3])
    return out


def exp(xi: ArrayLike) -> np.ndarray:
    """T = exp(xi^) = [[C, J rho], [0^T, 1]]: (..., 6) -> (..., 4, 4)."""
    xi = _vectors(xi, 6)
    c, j = so3.exp_and_left_jacobian(xi[..., 3:])
    return homogeneous(c, np.einsum("...ij,...j->...i", j, xi[..., :3]))


def log(t: ArrayLike) -> np.ndarray:
    """xi = log(T)^v = [J(phi)^-1 r, phi] with |phi| in [0, pi]: (..., 4, 4) -> (..., 6)."""
    t = _matrices(t, 4)
    phi = so3.log(t[..., :3, :3])
    rho = np.einsum("...ij,...j->...i", so3.left_jacobian_inv(phi), t[..., :3, 3])
    return np.concatenate([rho, phi], axis=-1)


def inverse(t: ArrayLike) -> np.ndarray:
    """T^-1 = [[C^T, -C^T r], [0^T, 1]]: (..., 4, 4) -> (..., 4, 4)."""
    return homogeneous_inverse(_matrices(t, 4))


def adjoint(t: ArrayLike) -> np.ndarray:
    """Ad(T) = [[C, r^ C], [0, C]]: (..., 4, 4) -> (..., 6, 6)."""
    t = _matrices(t, 4)
    c = t[..., :3, :3]
    return _blocks(c, so3.hat(t[..., :3, 3]) @ c, c)


def q_matrix(xi: ArrayLike) -> np.ndarray:
    """The Q block of the left Jacobian, the sheet's closed form: (..., 6) -> (..., 3, 3).

    Q = 1/2 rho^ + c2 (phi^rho^ + rho^phi^ + phi^rho^phi^)
        + c3 (phi^phi^rho^ + rho^phi^phi^ - 3 phi^rho^phi^)
        + c4 (phi^rho^phi^phi^ + phi^phi^rho^phi^),
    c2 = (t - sin t)/t^3, c3 = (t^2 + 2 cos t - 2)/(2 t^4), c4 = (2t - 3 sin t + t cos t)/(2 t^5).

    Evaluated without matrix products: with d = phi.rho, phi^rho^ = rho phi^T - d 1,
    phi^rho^phi^ = -d phi^, and so on, the sum is
    ``((1/2 - c3 t^2) rho + (2 c3 - c2) d phi)^ + (c2 rho - 2 c4 d phi) phi^T + c2 phi rho^T
    + 2 d (c4 t^2 - c2) 1``.
    """
    xi = _vectors(xi, 6)
    rho, phi = xi[..., :3], xi[..., 3:]
    t = so3.angle(phi)
    t2 = t * t
    d = np.einsum("...i,...i->...", phi, rho)
    c2 = _scalar.t_minus_sin_over3(t)
    c3 = _scalar.q_coefficient3(t)
    c4d = _scalar.q_coefficient4(t) * d
    w = (0.5 - c3 * t2)[..., None] * rho + ((2.0 * c3 - c2) * d)[..., None] * phi
    return so3.assemble(
        2.0 * (c4d * t2 - c2 * d), w, c2[..., None] * rho - 2.0 * c4d[..., None] * phi, phi, c2[..., None] * phi, rho
    )


def left_jacobian(xi: ArrayLike) -> np.ndarray:
    """J(xi) = [[J(phi), Q(xi)], [0, J(phi)]]: (..., 6) -> (..., 6, 6)."""
    xi = _vectors(xi, 6)
    j = so3.left_jacobian(xi[..., 3:])
    return _blocks(j, q_matrix(xi), j)


def left_jacobian_inv(xi: ArrayLike) -> np.ndarray:
    """J(xi)^-1 = [[J^-1, -J^-1 Q J^-1], [0, J^-1]]: (..., 6) -> (..., 6, 6)."""
    xi = _vectors(xi, 6)
    ji = so3.left_jacobian_inv(xi[..., 3:])
    return _blocks(ji, -ji @ q_matrix(xi) @ ji, ji)


def right_jacobian(xi: ArrayLike) -> np.ndarray:
    """J_r(xi) = J(-xi): exp((xi + dxi)^) ~ exp(xi^) exp((J_r dxi)^)."""
    return left_jacobian(-_vectors(xi, 6))


def right_jacobian_inv(xi: ArrayLike) -> np.ndarray:
    """J_r(xi)^-1 = J(-xi)^-1."""
    return left_jacobian_inv(-_vectors(xi, 6))


def interp_jacobian(alpha: ArrayLike, xi: ArrayLike) -> np.ndarray:
    """A(alpha, xi) = alpha J(alpha xi) J(xi)^-1: alpha (...), xi (..., 6) -> (..., 6, 6).

    ``(exp(dxi^) T)^alpha ~ (1 + (A(alpha, xi) dxi)^) T^alpha`` with ``T = exp(xi^)``.
    In blocks, with ``Ja = J(alpha phi)``, ``Qa = Q(alpha xi)``, ``Ji = J(phi)^-1``:
    ``alpha [[Ja Ji, (Qa - Ja Ji Q) Ji], [0, Ja Ji]]``.
    """
    alpha = np.asarray(alpha, dtype=float)
    xi = _vectors(xi, 6)
    axi = alpha[..., None] * xi
    ja = so3.left_jacobian(axi[..., 3:])
    qa = q_matrix(axi)
    ji = so3.left_jacobian_inv(xi[..., 3:])
    a = alpha[..., None, None]
    jaji = a * (ja @ ji)
    return _blocks(jaji, (a * qa - jaji @ q_matrix(xi)) @ ji, jaji)


def interpolate(t1: ArrayLike, t2: ArrayLike, alpha: ArrayLike, return_twist: bool = False):
    """T(alpha) = (T2 T1^-1)^alpha T1 = exp(alpha log(T2 T1^-1)^) T1: (..., 4, 4) x2, (...) -> (..., 4, 4).

    With ``return_twist``: (T(alpha), xi_21 = log(T2 T1^-1) (..., 6)), the twist that A(alpha, xi_21) takes.
    """
    t1 = _matrices(t1, 4)
    t2 = _matrices(t2, 4)
    alpha = np.asarray(alpha, dtype=float)
    xi21 = log(t2 @ inverse(t1))
    t_alpha = exp(alpha[..., None] * xi21) @ t1
    return (t_alpha, xi21) if return_twist else t_alpha
