"""Interpolation factors on SE(3), with Jacobians from the sheet's A(alpha, xi).

A state pair (T_1 at t_1, T_2 at t_2) predicts the pose at alpha = (tau - t_1)/(t_2 - t_1):

    T(alpha) = (T_2 T_1^-1)^alpha T_1 = exp(alpha xi_21^) T_1,   xi_21 = log(T_2 T_1^-1).

Left perturbations of the states move it by (sheet, interpolation Jacobian)

    T(alpha) <- exp(d^) T(alpha),   d = (1 - A) d_1 + A d_2,   A = A(alpha, xi_21),

exact to first order for every alpha (and beyond [0, 1] for extrapolation),
since Ad(X^alpha) - A Ad(X) = 1 - A.

Interpolation (a measured pose Z of T(alpha)): ``e = log(Z^-1 T(alpha))``,
``H_1 = G (1 - A)``, ``H_2 = G A`` with ``G = J(e)^-1 Ad(Z^-1)``.

Interpolated between (Z = T_a^-1 T_b between two interpolated instants, each
from its own state pair): ``e = log(Z^-1 T_a^-1 T_b)``, ``G = J(e)^-1 Ad(Z^-1 T_a^-1)``,
``H_a1 = -G (1 - A_a)``, ``H_a2 = -G A_a``, ``H_b1 = G (1 - A_b)``, ``H_b2 = G A_b``.
Pairs may share states; consumers add up the blocks of a repeated key.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from posegraph.lie import se3

from . import jacobians as jac
from .base import FactorSet, indices, scalars

__all__ = ["interpolate_with_jacobian", "InterpolationFactors", "InterpolatedBetweenFactors"]


def interpolate_with_jacobian(
    t1: np.ndarray, t2: np.ndarray, alpha: np.ndarray, jacobians: bool, mode: str = "exact"
) -> tuple[np.ndarray, np.ndarray | None]:
    """T(alpha) (m, 4, 4) and A(alpha, xi_21) (m, 6, 6) for state pairs (m, 4, 4) x 2."""
    t_alpha, xi21 = se3.interpolate(t1, t2, alpha, return_twist=True)
    return t_alpha, (jac.interp_jacobian(alpha, xi21, mode) if jacobians else None)


@dataclass(frozen=True, kw_only=True)
class InterpolationFactors(FactorSet):
    """m interpolated-pose factors: i1, i2 (m,), alpha (m,), measured (m, 4, 4), sqrt_information (m, 6, 6)."""

    i1: np.ndarray
    i2: np.ndarray
    alpha: np.ndarray

    arity = 2
    absolute = True

    def __post_init__(self) -> None:
        super().__post_init__()
        m = len(self)
        object.__setattr__(self, "i1", indices("i1", self.i1, m))
        object.__setattr__(self, "i2", indices("i2", self.i2, m))
        object.__setattr__(self, "alpha", scalars("alpha", self.alpha, m))

    @property
    def keys(self) -> np.ndarray:
        return np.stack([self.i1, self.i2], axis=1)

    def predicted(self, poses: np.ndarray) -> np.ndarray:
        """T(alpha) (m, 4, 4) at poses (n, 4, 4)."""
        touched = self._touched(poses)
        return interpolate_with_jacobian(touched[:, 0], touched[:, 1], self.alpha, False)[0]

    def _local(self, poses: np.ndarray, jacobians: bool, e: np.ndarray | None = None):
        t_alpha, a = interpolate_with_jacobian(poses[:, 0], poses[:, 1], self.alpha, jacobians, self.jacobian)
        z_inv = se3.inverse(self.measured)
        if e is None:
            e = se3.log(z_inv @ t_alpha)
        if not jacobians:
            return e, None
        g = jac.left_jacobian_inv(e, self.jacobian) @ se3.adjoint(z_inv)
        ga = g @ a
        return e, np.stack([g - ga, ga], axis=1)


@dataclass(frozen=True, kw_only=True)
class InterpolatedBetweenFactors(FactorSet):
    """m relative-pose factors between interpolated instants.

    a1, a2, alpha_a: the state pair and fraction of the first instant;
    b1, b2, alpha_b: those of the second; measured Z = T_a^-1 T_b (m, 4, 4).
    """

    a1: np.ndarray
    a2: np.ndarray
    alpha_a: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    alpha_b: np.ndarray

    arity = 4

    def __post_init__(self) -> None:
        super().__post_init__()
        m = len(self)
        for name in ("a1", "a2", "b1", "b2"):
            object.__setattr__(self, name, indices(name, getattr(self, name), m))
        object.__setattr__(self, "alpha_a", scalars("alpha_a", self.alpha_a, m))
        object.__setattr__(self, "alpha_b", scalars("alpha_b", self.alpha_b, m))

    @property
    def keys(self) -> np.ndarray:
        return np.stack([self.a1, self.a2, self.b1, self.b2], axis=1)

    def _local(self, poses: np.ndarray, jacobians: bool, e: np.ndarray | None = None):
        ta, aa = interpolate_with_jacobian(poses[:, 0], poses[:, 1], self.alpha_a, jacobians, self.jacobian)
        tb, ab = interpolate_with_jacobian(poses[:, 2], poses[:, 3], self.alpha_b, jacobians, self.jacobian)
        m = se3.inverse(ta @ self.measured)  # Z^-1 T_a^-1
        if e is None:
            e = se3.log(m @ tb)
        if not jacobians:
            return e, None
        g = jac.left_jacobian_inv(e, self.jacobian) @ se3.adjoint(m)
        gaa, gab = g @ aa, g @ ab
        return e, np.stack([gaa - g, -gaa, g - gab, gab], axis=1)
