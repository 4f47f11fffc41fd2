"""Jacobian conventions of SE(3), side by side: charts and the conversions between them.

A *chart* fixes two choices: the side of the perturbation and the order of
the tangent vector.

==========  =====  ============  ==========================================
chart       side   order         used by
==========  =====  ============  ==========================================
barfoot     left   [rho, phi]    Barfoot's sheet, this project (T <- exp(d^) T)
gtsam       right  [omega, v]    GTSAM's Pose3 (T <- T exp(d^))
sophus      right  [v, omega]    Sophus, manif, jaxlie (also: manif, jaxlie)
left-rot    left   [omega, v]    left perturbation, rotation first
==========  =====  ============  ==========================================

With ``S`` the permutation from a chart's order to the sheet's (identity for
translation first, the block swap ``P`` for rotation first) and ``s = 1`` for
a right chart, 0 for a left one, a perturbation ``d_a`` in chart ``a`` of a
pose ``T`` is the same motion as ``d_b = M_ab(T) d_a`` in chart ``b``, with

    M_ab(T) = S_b^T Ad(T)^(-s_b) Ad(T)^(s_a) S_a       (dxi_left = Ad(T) dxi_right).

So vectors move by ``M``, covariances by ``M Sigma M^T``, information by
``M^-T Omega M^-1``, and the Jacobian of anything with respect to the pose by
``H_b = H_a M_ab^-1``.  In chart ``c`` the exponential's Jacobian (how
``exp((xi + dxi)^)`` moves, both in ``c``'s coordinates) is
``S^T J(S xi) S`` for a left chart and ``S^T J(-S xi) S`` (the right Jacobian)
for a right one; the logarithm's is its inverse; the adjoint is ``S^T Ad S``.

SE(2) counterparts (tangent ``[x, y, theta]``, translation first, as GTSAM's
Pose2, Sophus's SE2 and manif's SE2 order it): every chart keeps its side, and
its order is ``[x, y, theta]`` except left-rot's, ``[theta, x, y]`` (so in 2D
gtsam and sophus are one chart).  The SE(2) adjoint in ``[x, y, theta]`` is
``[[C, (t_y, -t_x)^T], [0, 1]]``; ``tangent_map_se2`` and
``convert_covariance_se2`` are ``M_ab`` and ``M Sigma M^T`` with it.

Ceres' and g2o's parametrisations are charts too, but not SE(3) exponential ones
(``posegraph.conventions.quaternion_charts``, in ``QUATERNION_CHARTS``; ``chart()`` finds both):
``ceres`` (Ceres' QuaternionManifold/EigenQuaternionManifold with a Euclidean translation: the
product group SO(3) x R^3, left rotation perturbation whose tangent is half the rotation vector)
and ``g2o`` (VertexSE3's oplus: right, ``[t, q_vec]``).  ``tangent_map`` and the conversions take
any chart: ``M_ab(T) = from_left_b(T) to_left_a(T)``, each chart's first-order map from the sheet's
left perturbation.  They have no SE(2) counterpart.

g2o's ``EdgeSE3`` error is ``[t, q_vec]``, the quaternion's vector part being
about ``phi / 2``, while GTSAM, Ceres, SE-Sync and this project apply the
file's information to the rotation vector ``phi``.  To first order
``e_g2o = D e`` with ``D = diag(1, 1, 1, 1/2, 1/2, 1/2)`` (in the file's
translation-first order), so the same weights mean ``Omega_phi = D Omega_g2o D``:
g2o weighs rotation four times less.  posegraph's reader, every backend and
``datasets/README.md`` take the file's matrix as GTSAM does (on ``phi``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..lie import se3
from ..lie.charts import SWAP
from . import _ops
from ._base import BaseChart
from .names import ALIASES
from .quaternion_charts import G2O_ROTATION_SCALE, G2O_SCALING, QUATERNION_CHARTS

__all__ = [
    "BaseChart",
    "Chart",
    "CHARTS",
    "QUATERNION_CHARTS",
    "ALL_CHARTS",
    "ALIASES",
    "chart",
    "tangent_map",
    "convert_vector",
    "convert_covariance",
    "convert_information",
    "convert_jacobian",
    "between_jacobians",
    "adjoint_se2",
    "tangent_map_se2",
    "convert_covariance_se2",
    "G2O_ROTATION_SCALE",
    "information_g2o_to_phi",
    "information_phi_to_g2o",
]


@dataclass(frozen=True)
class Chart(BaseChart):
    """An SE(3) exponential chart: a perturbation side ('left' or 'right') and a tangent order
    ('rho-phi' or 'phi-rho'); ``order_2d``: the order of its SE(2) counterpart (see the module docstring)."""

    name: str
    side: str
    order: str
    used_by: str = ""
    order_2d: str = "rho-phi"

    @property
    def s(self) -> np.ndarray:
        """S: chart order -> the sheet's order ([rho, phi])."""
        return np.eye(6) if self.order == "rho-phi" else SWAP

    @property
    def s2(self) -> np.ndarray:
        """The SE(2) S (3, 3): this chart's SE(2) order -> [x, y, theta]."""
        return np.eye(3) if self.order_2d == "rho-phi" else _ROTATION_FIRST_2D

    @property
    def label(self) -> str:
        if self.order == "phi-rho":
            return f"{self.side}, [omega, v]"
        return f"{self.side}, {'[rho, phi]' if self.side == 'left' else '[v, omega]'}"

    def to_sheet(self, v: ArrayLike) -> np.ndarray:
        """S v: (..., 6) in this chart's order -> the sheet's order."""
        return np.einsum("ij,...j->...i", self.s, _ops.array(v))

    def from_sheet(self, v: ArrayLike) -> np.ndarray:
        """S^T v: (..., 6) in the sheet's order -> this chart's."""
        return np.einsum("ji,...j->...i", self.s, _ops.array(v))

    def exp(self, xi: ArrayLike) -> np.ndarray:
        """exp((S xi)^) for a twist in this chart's order."""
        return _ops.exp(self.to_sheet(xi))

    def log(self, t: ArrayLike) -> np.ndarray:
        """S^T log(T): the twist in this chart's order."""
        return self.from_sheet(_ops.log(t))

    def exp_jacobian(self, xi: ArrayLike) -> np.ndarray:
        """exp((xi + dxi)) = perturb(exp(xi), J dxi): S^T J(+-S xi) S, (..., 6, 6)."""
        x = self.to_sheet(xi)
        j = se3.left_jacobian(x) if self.side == "left" else se3.right_jacobian(x)
        return self.s.T @ j @ self.s

    def log_jacobian(self, t: ArrayLike) -> np.ndarray:
        """log(perturb(T, d)) = log(T) + J_log d: the inverse of exp_jacobian(log T), (..., 6, 6)."""
        x = se3.log(t)
        j = se3.left_jacobian_inv(x) if self.side == "left" else se3.right_jacobian_inv(x)
        return self.s.T @ j @ self.s

    def adjoint(self, t: ArrayLike) -> np.ndarray:
        """Ad(T) in this chart's order: S^T Ad(T) S."""
        return self.s.T @ se3.adjoint(t) @ self.s

    def from_left(self, t: ArrayLike) -> np.ndarray:
        """S^T Ad(T)^-s: the sheet's left perturbation of T in this chart, (..., 6, 6)."""
        t = np.asarray(t, dtype=float)
        return self.s.T @ _ad_power(t, -1 if self.side == "right" else 0)

    def to_left(self, t: ArrayLike) -> np.ndarray:
        """Ad(T)^s S: this chart's perturbation of T as the sheet's left one, (..., 6, 6)."""
        t = np.asarray(t, dtype=float)
        return _ad_power(t, 1 if self.side == "right" else 0) @ self.s


CHARTS: dict[str, Chart] = {
    c.name: c
    for c in (
        Chart("barfoot", "left", "rho-phi", "Barfoot's sheet, posegraph"),
        Chart("gtsam", "right", "phi-rho", "GTSAM Pose3"),
        Chart("sophus", "right", "rho-phi", "Sophus, manif, jaxlie"),
        Chart("left-rot", "left", "phi-rho", "left perturbation, rotation first", "phi-rho"),
    )
}
_ROTATION_FIRST_2D = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])  # [theta, x, y] -> [x, y, theta]
"""The SE(3) exponential charts (they have SE(2) counterparts)."""
ALL_CHARTS: dict[str, BaseChart] = {**CHARTS, **QUATERNION_CHARTS}
"""Every chart: the exponential ones, then Ceres' and g2o's."""


def chart(name: str) -> BaseChart:
    """A chart by name (barfoot, gtsam, sophus, left-rot, ceres, g2o; manif and jaxlie are sophus)."""
    key = ALIASES.get(name.lower(), name.lower())
    if key not in ALL_CHARTS:
        known = ", ".join(list(ALL_CHARTS) + list(ALIASES))
        raise ValueError(f"unknown chart {name!r}: expected one of {known}")
    return ALL_CHARTS[key]


def _ad_power(t: np.ndarray, power: int) -> np.ndarray:
    if power == 0:
        return np.broadcast_to(np.eye(6), t.shape[:-2] + (6, 6))
    return se3.adjoint(t) if power > 0 else se3.adjoint(se3.inverse(t))


def tangent_map(a: BaseChart, b: BaseChart, t: ArrayLike) -> np.ndarray:
    """M_ab(T): d_b = M_ab d_a at the pose T, (..., 6, 6), to first order in d.

    Exponential charts: S_b^T Ad(T)^(-s_b) Ad(T)^(s_a) S_a (exact); any other pair:
    from_left_b(T) to_left_a(T)."""
    t = np.asarray(t, dtype=float)
    if not (isinstance(a, Chart) and isinstance(b, Chart)):
        return b.from_left(t) @ a.to_left(t)
    s_a = 1 if a.side == "right" else 0
    s_b = 1 if b.side == "right" else 0
    return b.s.T @ _ad_power(t, s_a - s_b) @ a.s


def convert_vector(d: ArrayLike, a: BaseChart, b: BaseChart, t: ArrayLike) -> np.ndarray:
    """A perturbation d (..., 6) of T in chart a, in chart b."""
    return np.einsum("...ij,...j->...i", tangent_map(a, b, t), np.asarray(d, dtype=float))


def convert_covariance(sigma: ArrayLike, a: BaseChart, b: BaseChart, t: ArrayLike) -> np.ndarray:
    """M Sigma M^T (..., 6, 6): the covariance of a perturbation of T, from chart a to b."""
    m = tangent_map(a, b, t)
    return m @ np.asarray(sigma, dtype=float) @ np.swapaxes(m, -1, -2)


def convert_information(omega: ArrayLike, a: BaseChart, b: BaseChart, t: ArrayLike) -> np.ndarray:
    """M^-T Omega M^-1 (..., 6, 6): the information of a perturbation of T, from chart a to b."""
    m_inv = tangent_map(b, a, t)  # M_ab^-1 = M_ba
    return np.swapaxes(m_inv, -1, -2) @ np.asarray(omega, dtype=float) @ m_inv


def convert_jacobian(h: ArrayLike, a: BaseChart, b: BaseChart, t: ArrayLike) -> np.ndarray:
    """H_b = H_a M_ab^-1 = H_a M_ba: a Jacobian (..., r, 6) with respect to the pose T, from chart a to b."""
    return np.asarray(h, dtype=float) @ tangent_map(b, a, t)


def between_jacobians(
    c: BaseChart, ti: ArrayLike, tj: ArrayLike, z: ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(e, H_i, H_j) of chart c's between error (exponential charts and g2o: log_c(Z^-1 T_i^-1 T_j);
    Ceres: its pose-graph example's residual), H with respect to c's perturbation of each pose."""
    return c.between_jacobians(ti, tj, z)


def adjoint_se2(t: ArrayLike) -> np.ndarray:
    """Ad(T) (..., 3, 3) of homogeneous SE(2) poses (..., 3, 3), tangent [x, y, theta]: [[C, (t_y, -t_x)], [0, 1]]."""
    t = np.asarray(t, dtype=float)
    out = np.zeros(t.shape[:-2] + (3, 3))
    out[..., :2, :2] = t[..., :2, :2]
    out[..., 0, 2] = t[..., 1, 2]
    out[..., 1, 2] = -t[..., 0, 2]
    out[..., 2, 2] = 1.0
    return out


def tangent_map_se2(a: Chart, b: Chart, t: ArrayLike) -> np.ndarray:
    """The SE(2) M_ab(T) = S2_b^T Ad(T)^(s_a - s_b) S2_a (..., 3, 3) at poses T (..., 3, 3)."""
    for c in (a, b):
        if not isinstance(c, Chart):
            raise ValueError(f"chart {c.name} has no SE(2) counterpart")
    t = np.asarray(t, dtype=float)
    power = (a.side == "right") - (b.side == "right")
    if power == 0:
        ad = np.broadcast_to(np.eye(3), t.shape[:-2] + (3, 3))
    else:
        ad = adjoint_se2(t) if power > 0 else adjoint_se2(_inverse_se2(t))
    return b.s2.T @ ad @ a.s2


def convert_covariance_se2(sigma: ArrayLike, a: Chart, b: Chart, t: ArrayLike) -> np.ndarray:
    """M Sigma M^T (..., 3, 3): the covariance of a perturbation of an SE(2) pose T, from chart a to b."""
    m = tangent_map_se2(a, b, t)
    return m @ np.asarray(sigma, dtype=float) @ np.swapaxes(m, -1, -2)


def _inverse_se2(t: np.ndarray) -> np.ndarray:
    ct = np.swapaxes(t[..., :2, :2], -1, -2)
    out = np.zeros_like(t)
    out[..., :2, :2] = ct
    out[..., :2, 2] = -np.einsum("...ij,...j->...i", ct, t[..., :2, 2])
    out[..., 2, 2] = 1.0
    return out


_D = G2O_SCALING


def information_g2o_to_phi(omega_g2o: ArrayLike) -> np.ndarray:
    """D Omega D: g2o's information on [t, q_vec] as information on [rho, phi] (translation first), (..., 6, 6)."""
    return _D @ np.asarray(omega_g2o, dtype=float) @ _D


def information_phi_to_g2o(omega_phi: ArrayLike) -> np.ndarray:
    """D^-1 Omega D^-1: information on [rho, phi] as g2o's on [t, q_vec], (..., 6, 6)."""
    d_inv = np.linalg.inv(_D)
    return d_inv @ np.asarray(omega_phi, dtype=float) @ d_inv
