"""Ceres' and g2o's pose parametrisations as charts: retractions that are not SE(3) exponentials.

``ceres``: a pose as two Ceres parameter blocks, a translation ``p`` (Euclidean) and a quaternion
``q`` with ``QuaternionManifold`` (``[w, x, y, z]``) or ``EigenQuaternionManifold`` (``[x, y, z, w]``;
the same tangent), as in Ceres' ``pose_graph_3d`` example; a ``ProductManifold`` of the two is the
same chart.  ``Plus(q, dq) = [cos|dq|, sin|dq| dq/|dq|] * q`` (Hamilton product, ``dq`` on the left),
so the rotation turns by ``2 |dq|``: the tangent is *half* the rotation vector (Ceres up to 2.2.0;
later sources build ``q_delta`` from the full angle, ceres-solver issue 1190).  The chart is the
direct product SO(3) x R^3, not SE(3): ``perturb((C, p), [dp, dq]) = (exp((2 dq)^) C, p + dp)``,
tangent ``[dp, dq]`` (the blocks' order), ``dp`` in the world frame.  The between residual is the
example's ``[C_i^T (p_j - p_i) - p_hat, 2 vec(q_hat * q_ij^-1)]``.

``g2o``: ``VertexSE3::oplusImpl``, ``T <- T * [[C(q), dt], [0, 1]]`` with ``q = [sqrt(1 - |dq|^2), dq]``
(``internal::fromVectorMQT``): right, ``[dt, q_vec]``, ``q_vec ~ phi/2``; SE(3) group.  Local
coordinates ``toVectorMQT(T^-1 T2) = [t, q_vec]`` (``w >= 0``); ``EdgeSE3``'s error is
``toVectorMQT(Z^-1 T_i^-1 T_j)``.

To first order both are the sheet's perturbation with the rotation halved: with
``D = diag(1, 1, 1, 1/2, 1/2, 1/2)``, ``d_g2o = D Ad(T)^-1 d_left`` and
``d_ceres = [[1, -p^], [0, 1/2]] d_left``.  Shapes as everywhere: poses (..., 4, 4), tangents (..., 6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..lie import se3, so3
from . import _ops
from ._base import BaseChart

__all__ = [
    "G2O_ROTATION_SCALE",
    "CERES_TANGENT_SCALE",
    "G2O_SCALING",
    "CeresChart",
    "G2oChart",
    "QUATERNION_CHARTS",
]

G2O_ROTATION_SCALE = 0.5
"""g2o's rotation error (quaternion vector part) is about 1/2 of the rotation vector."""
CERES_TANGENT_SCALE = 0.5
"""Ceres' quaternion tangent (up to 2.2.0) is 1/2 of the rotation vector: Plus turns by 2 |delta|."""
G2O_SCALING = np.diag([1.0, 1.0, 1.0, G2O_ROTATION_SCALE, G2O_ROTATION_SCALE, G2O_ROTATION_SCALE])
"""D: [t, q_vec] ~ D [rho, phi] to first order."""
_EYE3 = np.eye(3)


def _scalar_part(v: np.ndarray) -> np.ndarray:
    """w = sqrt(1 - |v|^2) of a quaternion's vector part v (..., 3), summed in one fixed order.

    Near pi, 1 - |v|^2 cancels (8 digits lost at theta = pi - 1e-4, where w ~ 5e-5): the fixed order
    makes a real and a complex evaluation round alike, so the complex step judges the formula, not
    the summation order."""
    return np.sqrt(1.0 - (v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2]))


def _blockdiag(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    shape = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    out = np.zeros(shape + (6, 6))
    out[..., :3, :3] = a
    out[..., 3:, 3:] = b
    return out


@dataclass(frozen=True)
class G2oChart(BaseChart):
    """g2o's VertexSE3: right, [dt, q_vec] (see the module docstring); SE(3) group."""

    name: str = "g2o"
    side: str = "right"
    order: str = "t-qvec"
    used_by: str = "g2o VertexSE3 oplus, EdgeSE3"
    label: str = "right, [t, q_vec] (q_vec ~ phi/2)"

    def exp(self, d: ArrayLike) -> np.ndarray:
        """fromVectorMQT(d) = [[C([q_vec, sqrt(1 - |q_vec|^2)]), t], [0, 1]] (needs |q_vec| <= 1)."""
        d = _ops.array(d)
        v = d[..., 3:]
        w = _scalar_part(v)
        return _ops.pose(_ops.rotation(np.concatenate([v, w[..., None]], axis=-1)), d[..., :3])

    def log(self, t: ArrayLike) -> np.ndarray:
        """toVectorMQT(T) = [t, q_vec], the quaternion with w >= 0."""
        t = _ops.array(t)
        return np.concatenate([t[..., :3, 3], _ops.quaternion(t[..., :3, :3])[..., :3]], axis=-1)

    def exp_jacobian(self, xi: ArrayLike) -> np.ndarray:
        """d toVectorMQT(exp(xi)^-1 exp(xi + d)) / dd = diag(C0^T, w0 1 - v0^ + v0 v0^T / w0), v0 = xi's q_vec."""
        xi = np.asarray(xi, dtype=float)
        v = xi[..., 3:]
        w = _scalar_part(v)[..., None, None]
        c0 = self.exp(xi)[..., :3, :3]
        rot = w * _EYE3 - so3.hat(v) + v[..., :, None] * v[..., None, :] / w
        return _blockdiag(np.swapaxes(c0, -1, -2), rot)

    def log_jacobian(self, t: ArrayLike) -> np.ndarray:
        """d toVectorMQT(T exp(d)) / dd = diag(C, w 1 + v^), [v, w] the quaternion of C (w >= 0)."""
        t = np.asarray(t, dtype=float)
        q = _ops.quaternion(t[..., :3, :3])
        return _blockdiag(t[..., :3, :3], q[..., 3, None, None] * _EYE3 + so3.hat(q[..., :3]))

    def adjoint(self, t: ArrayLike) -> np.ndarray:
        """D Ad(T) D^-1: SE(3)'s adjoint in g2o's coordinates at the identity."""
        return G2O_SCALING @ se3.adjoint(t) @ np.linalg.inv(G2O_SCALING)

    def from_left(self, t: ArrayLike) -> np.ndarray:
        """D Ad(T)^-1."""
        return G2O_SCALING @ se3.adjoint(se3.inverse(t))

    def to_left(self, t: ArrayLike) -> np.ndarray:
        """Ad(T) D^-1."""
        return se3.adjoint(t) @ np.linalg.inv(G2O_SCALING)


@dataclass(frozen=True)
class CeresChart(BaseChart):
    """Ceres' quaternion manifold and a Euclidean translation: the product SO(3) x R^3, left rotation
    perturbation with the half-angle tangent, [dp, dq] (see the module docstring)."""

    name: str = "ceres"
    side: str = "left"
    order: str = "p-dq"
    used_by: str = "Ceres QuaternionManifold / EigenQuaternionManifold + Euclidean translation"
    label: str = "SO(3) x R^3: left, [dp, dq] (dq ~ phi/2)"

    def mul(self, a: ArrayLike, b: ArrayLike) -> np.ndarray:
        """(C_a C_b, p_a + p_b): the direct product."""
        a, b = _ops.array(a), _ops.array(b)
        return _ops.pose(a[..., :3, :3] @ b[..., :3, :3], a[..., :3, 3] + b[..., :3, 3])

    def inv(self, t: ArrayLike) -> np.ndarray:
        """(C^T, -p)."""
        t = _ops.array(t)
        return _ops.pose(np.swapaxes(t[..., :3, :3], -1, -2), -t[..., :3, 3])

    def exp(self, d: ArrayLike) -> np.ndarray:
        """Plus at the identity: (exp((2 dq)^), dp)."""
        d = _ops.array(d)
        return _ops.pose(_ops.so3_exp(d[..., 3:] / CERES_TANGENT_SCALE), d[..., :3])

    def log(self, t: ArrayLike) -> np.ndarray:
        """Minus from the identity: [p, log(C) / 2]."""
        t = _ops.array(t)
        return np.concatenate([t[..., :3, 3], CERES_TANGENT_SCALE * _ops.so3_log(t[..., :3, :3])], axis=-1)

    def exp_jacobian(self, xi: ArrayLike) -> np.ndarray:
        """diag(1, J(2 dq)), J the SO(3) left Jacobian."""
        xi = np.asarray(xi, dtype=float)
        return _blockdiag(np.broadcast_to(_EYE3, xi.shape[:-1] + (3, 3)), so3.left_jacobian(2.0 * xi[..., 3:]))

    def log_jacobian(self, t: ArrayLike) -> np.ndarray:
        """diag(1, J(phi)^-1), phi = log(C)."""
        t = np.asarray(t, dtype=float)
        return _blockdiag(np.broadcast_to(_EYE3, t.shape[:-2] + (3, 3)), so3.left_jacobian_inv(so3.log(t[..., :3, :3])))

    def adjoint(self, t: ArrayLike) -> np.ndarray:
        """diag(1, C): the product group's adjoint (translations commute)."""
        t = np.asarray(t, dtype=float)
        return _blockdiag(np.broadcast_to(_EYE3, t.shape[:-2] + (3, 3)), t[..., :3, :3])

    def from_left(self, t: ArrayLike) -> np.ndarray:
        """[[1, -p^], [0, 1/2]]: exp(d^) T moves p by rho + phi x p and C by phi."""
        t = np.asarray(t, dtype=float)
        out = _blockdiag(np.broadcast_to(_EYE3, t.shape[:-2] + (3, 3)), CERES_TANGENT_SCALE * _EYE3)
        out[..., :3, 3:] = -so3.hat(t[..., :3, 3])
        return out

    def to_left(self, t: ArrayLike) -> np.ndarray:
        """[[1, 2 p^], [0, 2]]."""
        t = np.asarray(t, dtype=float)
        out = _blockdiag(np.broadcast_to(_EYE3, t.shape[:-2] + (3, 3)), _EYE3 / CERES_TANGENT_SCALE)
        out[..., :3, 3:] = so3.hat(t[..., :3, 3]) / CERES_TANGENT_SCALE
        return out

    def between_error(self, ti: ArrayLike, tj: ArrayLike, z: ArrayLike) -> np.ndarray:
        """pose_graph_3d's residual [C_i^T (p_j - p_i) - p_hat, 2 vec(q_hat * q_ij^-1)], q_ij = q_i^-1 q_j
        (the quaternion product taken with w >= 0)."""
        ti, tj, z = (_ops.array(x) for x in (ti, tj, z))
        ci_t = np.swapaxes(ti[..., :3, :3], -1, -2)
        dt = np.einsum("...ij,...j->...i", ci_t, tj[..., :3, 3] - ti[..., :3, 3]) - z[..., :3, 3]
        e_rot = z[..., :3, :3] @ np.swapaxes(ci_t @ tj[..., :3, :3], -1, -2)
        return np.concatenate([dt, 2.0 * _ops.quaternion(e_rot)[..., :3]], axis=-1)

    def between_jacobians(
        self, ti: ArrayLike, tj: ArrayLike, z: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e, H_i, H_j): with [v, w] the quaternion of C_hat C_ij^T and K = 2 (w 1 + v^) C_i^T,
        H_i = [[-C_i^T, 2 C_i^T (p_j - p_i)^], [0, K]], H_j = [[C_i^T, 0], [0, -K]]."""
        ti, tj, z = (np.asarray(x, dtype=float) for x in (ti, tj, z))
        ci_t = np.swapaxes(ti[..., :3, :3], -1, -2)
        q = _ops.quaternion(z[..., :3, :3] @ np.swapaxes(ci_t @ tj[..., :3, :3], -1, -2))
        k = 2.0 * (q[..., 3, None, None] * _EYE3 + so3.hat(q[..., :3])) @ ci_t
        shape = np.broadcast_shapes(ti.shape, tj.shape, z.shape)[:-2] + (6, 6)
        hi, hj = np.zeros(shape), np.zeros(shape)
        hi[..., :3, :3], hj[..., :3, :3] = -ci_t, ci_t
        hi[..., :3, 3:] = 2.0 * ci_t @ so3.hat(tj[..., :3, 3] - ti[..., :3, 3])
        hi[..., 3:, 3:], hj[..., 3:, 3:] = k, -k
        return self.between_error(ti, tj, z), hi, hj


QUATERNION_CHARTS: dict[str, BaseChart] = {c.name: c for c in (CeresChart(), G2oChart())}
"""Ceres' and g2o's charts by name."""
