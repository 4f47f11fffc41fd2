"""Moving tangent vectors and Jacobians between the sheet's chart and GTSAM's.

The sheet: ``xi = [rho, phi]`` (translation first), left perturbation
``T <- exp(dxi^) T``.  GTSAM's ``Pose3``: ``[omega, v]`` (rotation first),
right perturbation ``T <- T exp(dxi^)``.  With ``P`` the 6x6 block swap:

- ``xi_gtsam = P xi``;
- ``dxi_left = Ad(T) dxi_right``, so a Jacobian ``H_right = H_left Ad(T)``;
- a Jacobian with respect to GTSAM's chart: ``H_gtsam = H_left Ad(T) P``;
- information: ``Omega_gtsam = P Omega P``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import se3

__all__ = ["SWAP", "swap_tangent", "swap_matrix", "left_to_right_jacobian", "left_to_gtsam_jacobian"]

SWAP = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])
"""P: the 6x6 permutation that swaps the translation and rotation 3-blocks (P = P^T = P^-1)."""

_ORDER = np.array([3, 4, 5, 0, 1, 2])


def swap_tangent(xi: ArrayLike) -> np.ndarray:
    """P xi: [rho, phi] <-> [omega, v], (..., 6) -> (..., 6)."""
    return np.asarray(xi, dtype=float)[..., _ORDER]


def swap_matrix(m: ArrayLike) -> np.ndarray:
    """P M P: a 6x6 information, covariance or adjoint in the other ordering, (..., 6, 6)."""
    return np.asarray(m, dtype=float)[..., _ORDER[:, None], _ORDER[None, :]]


def left_to_right_jacobian(h_left: ArrayLike, t: ArrayLike) -> np.ndarray:
    """H_right = H_left Ad(T): (..., r, 6), (..., 4, 4) -> (..., r, 6)."""
    return np.asarray(h_left, dtype=float) @ se3.adjoint(t)


def left_to_gtsam_jacobian(h_left: ArrayLike, t: ArrayLike) -> np.ndarray:
    """H_gtsam = H_left Ad(T) P, the columns in GTSAM's [omega, v] right chart: (..., r, 6)."""
    return left_to_right_jacobian(h_left, t)[..., _ORDER]
