"""A constant-velocity motion prior on three consecutive keyframes, with Jacobians from the sheet.

Keyframes T_0, T_1, T_2 (``T_world_body``) at times t_0 < t_1 < t_2,
``dt_1 = t_1 - t_0``, ``dt_2 = t_2 - t_1``.  The mean body velocity of each
interval is its body-frame twist over its duration,

    u_a = xi_a / dt_1,   xi_a = log(T_0^-1 T_1),
    u_b = xi_b / dt_2,   xi_b = log(T_1^-1 T_2),

and the residual is the change of body velocity across the middle keyframe,
``e = u_b - u_a`` (order ``[rho, phi]``: m/s, rad/s).  It is zero exactly
when the three keyframes lie on one constant body twist, ``T(t) = T_0
exp(t w^)`` (a straight line, a circle, a helix), whatever the spacing.

Left perturbations ``T <- exp(d^) T`` (as in factors.between):
``d xi_a = J(xi_a)^-1 Ad(T_0^-1) (d_1 - d_0)``, likewise for ``xi_b``, so with
``G_a = J(xi_a)^-1 Ad(T_0^-1) / dt_1`` and ``G_b = J(xi_b)^-1 Ad(T_1^-1) / dt_2``:

    H_0 = G_a,   H_1 = -G_a - G_b,   H_2 = G_b.

Why this model: it is the pose-only form of the white-noise-on-acceleration
(WNOA) prior, without velocity states.  If the body velocity is a Brownian
motion with power spectral density ``Q`` (per axis), the mean velocities of
two adjacent intervals differ by a zero-mean Gaussian of covariance
``Q (dt_1 + dt_2) / 3``; ``motion_sqrt_information`` gives that weight.  With
no velocity states the problem has 6 unknowns per keyframe instead of 12, so
it is smaller and faster to solve; the price is that the consecutive factors'
correlation (the exact WNOA marginal of the poses is not Markov of order two)
is dropped, which changes the estimate very little when the keyframes are
dense compared with the motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from posegraph.lie import se3

from . import jacobians as jac
from .base import FactorSet, indices, scalars

__all__ = ["motion_sqrt_information", "ConstantVelocityFactors"]


def motion_sqrt_information(q_psd: np.ndarray, dt1: np.ndarray, dt2: np.ndarray) -> np.ndarray:
    """Square-root information (m, 6, 6) of ``e = u_b - u_a``: diag(1 / sqrt(Q (dt_1 + dt_2) / 3)).

    ``q_psd`` (6,) or (m, 6): the power spectral density of the body acceleration
    per axis, order ``[rho, phi]`` ((m/s^2)^2/Hz, (rad/s^2)^2/Hz); dt1, dt2 (m,) seconds.
    """
    dt1, dt2 = np.asarray(dt1, dtype=float), np.asarray(dt2, dtype=float)
    var = np.asarray(q_psd, dtype=float) * ((dt1 + dt2) / 3.0)[:, None]
    out = np.zeros(var.shape + (6,))
    idx = np.arange(6)
    out[:, idx, idx] = 1.0 / np.sqrt(var)
    return out


@dataclass(frozen=True, kw_only=True)
class ConstantVelocityFactors(FactorSet):
    """m constant-velocity priors: keyframes i0, i1, i2 (m,), intervals dt1, dt2 (m,) seconds.

    ``measured`` is not used by the model (it defaults to identities, kept so
    that the set slices and converts like every other factor set).
    """

    i0: np.ndarray
    i1: np.ndarray
    i2: np.ndarray
    dt1: np.ndarray
    dt2: np.ndarray
    measured: np.ndarray | None = None

    arity = 3

    def __post_init__(self) -> None:
        m = np.asarray(self.i0).shape[0]
        if self.measured is None:
            object.__setattr__(self, "measured", np.broadcast_to(np.eye(4), (m, 4, 4)).copy())
        super().__post_init__()
        for name in ("i0", "i1", "i2"):
            object.__setattr__(self, name, indices(name, getattr(self, name), len(self)))
        for name in ("dt1", "dt2"):
            value = scalars(name, getattr(self, name), len(self))
            if len(self) and value.min() <= 0:
                raise ValueError(f"{name} must be positive")
            object.__setattr__(self, name, value)

    @property
    def keys(self) -> np.ndarray:
        return np.stack([self.i0, self.i1, self.i2], axis=1)

    def _local(self, poses: np.ndarray, jacobians: bool, e: np.ndarray | None = None):
        # e is not reused: the Jacobians need the two logs it is made of
        inv0, inv1 = se3.inverse(poses[:, 0]), se3.inverse(poses[:, 1])
        xi_a = se3.log(inv0 @ poses[:, 1])
        xi_b = se3.log(inv1 @ poses[:, 2])
        e = xi_b / self.dt2[:, None] - xi_a / self.dt1[:, None]
        if not jacobians:
            return e, None
        g_a = jac.left_jacobian_inv(xi_a, self.jacobian) @ se3.adjoint(inv0) / self.dt1[:, None, None]
        g_b = jac.left_jacobian_inv(xi_b, self.jacobian) @ se3.adjoint(inv1) / self.dt2[:, None, None]
        return e, np.stack([g_a, -g_a - g_b, g_b], axis=1)
