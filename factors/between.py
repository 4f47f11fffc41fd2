"""Between and prior factors on SE(3), with Jacobians from the sheet.

Between (poses i, j, measured Z = T_i^-1 T_j): ``e = log(Z^-1 T_i^-1 T_j)``.
With ``M = Z^-1 T_i^-1``, a left perturbation of T_j moves the error by
``M exp(d^) T_j = exp((Ad(M) d)^) M T_j``, so

    H_j = J(e)^-1 Ad(M),    H_i = -H_j.

Prior (pose i, measured Z): ``e = log(Z^-1 T_i)``, ``H_i = J(e)^-1 Ad(Z^-1)``.

Both equal GTSAM's ``BetweenFactorPose3`` / ``PriorFactorPose3`` errors with
the tangent order swapped, so their costs agree once the information is
reordered (``Omega_gtsam = P Omega P``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from posegraph.lie import se3

from . import jacobians as jac
from .base import FactorSet, indices

__all__ = ["BetweenFactors", "PriorFactors"]


@dataclass(frozen=True, kw_only=True)
class BetweenFactors(FactorSet):
    """m relative-pose factors: i, j (m,), measured (m, 4, 4), sqrt_information (m, 6, 6)."""

    i: np.ndarray
    j: np.ndarray

    arity = 2
    opposite_slots = True  # H_i = -H_j

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "i", indices("i", self.i, len(self)))
        object.__setattr__(self, "j", indices("j", self.j, len(self)))

    @property
    def keys(self) -> np.ndarray:
        return np.stack([self.i, self.j], axis=1)

    def _local(self, poses: np.ndarray, jacobians: bool, e: np.ndarray | None = None):
        m = se3.inverse(poses[:, 0] @ self.measured)  # Z^-1 T_i^-1
        if e is None:
            e = se3.log(m @ poses[:, 1])
        if not jacobians:
            return e, None
        h = np.empty((len(e), 2, 6, 6))
        np.matmul(jac.left_jacobian_inv(e, self.jacobian), se3.adjoint(m), out=h[:, 1])
        np.negative(h[:, 1], out=h[:, 0])
        return e, h


@dataclass(frozen=True, kw_only=True)
class PriorFactors(FactorSet):
    """m pose priors: i (m,), measured (m, 4, 4), sqrt_information (m, 6, 6)."""

    i: np.ndarray

    arity = 1
    absolute = True

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "i", indices("i", self.i, len(self)))

    @property
    def keys(self) -> np.ndarray:
        return self.i[:, None]

    def _local(self, poses: np.ndarray, jacobians: bool, e: np.ndarray | None = None):
        z_inv = se3.inverse(self.measured)
        if e is None:
            e = se3.log(z_inv @ poses[:, 0])
        if not jacobians:
            return e, None
        return e, (jac.left_jacobian_inv(e, self.jacobian) @ se3.adjoint(z_inv))[:, None]
