"""What every chart shares: perturbation and local coordinates from its group law and its exp/log at
the identity, and the generic between factor (numpy only).

A chart is a group law (``mul``, ``inv``; SE(3) by default), coordinates at the identity (``exp``,
``log``: chart order, (..., 6) <-> (..., 4, 4)) and a side: ``perturb(T, d) = exp(d) * T`` (left) or
``T * exp(d)`` (right), ``local`` its inverse.  Subclasses give the analytic ``exp_jacobian``,
``log_jacobian``, ``adjoint`` (the group's, in chart coordinates) and ``from_left`` (the sheet's left
perturbation in this chart, to first order).  Every method takes real or complex arrays (``_ops``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import _ops

__all__ = ["BaseChart"]


class BaseChart:
    """The generic part of a chart; see the module docstring.  Shapes: poses (..., 4, 4), tangents (..., 6)."""

    name: str
    side: str
    label: str
    used_by: str

    def mul(self, a: ArrayLike, b: ArrayLike) -> np.ndarray:
        """The group product a * b (SE(3): the matrix product)."""
        return _ops.array(a) @ _ops.array(b)

    def inv(self, t: ArrayLike) -> np.ndarray:
        """The group inverse (SE(3): T^-1)."""
        return _ops.inverse(t)

    def perturb(self, t: ArrayLike, d: ArrayLike) -> np.ndarray:
        """The pose moved by d: exp(d) * T (left) or T * exp(d) (right); (..., 4, 4)."""
        step = self.exp(d)
        return self.mul(step, t) if self.side == "left" else self.mul(t, step)

    def relative(self, t: ArrayLike, t2: ArrayLike) -> np.ndarray:
        """The group element r with local(T, T2) = log(r): T2 * T^-1 (left) or T^-1 * T2 (right)."""
        return self.mul(t2, self.inv(t)) if self.side == "left" else self.mul(self.inv(t), t2)

    def local(self, t: ArrayLike, t2: ArrayLike) -> np.ndarray:
        """The d with perturb(T, d) = T2: log(relative(T, T2)); (..., 6)."""
        return self.log(self.relative(t, t2))

    def to_left(self, t: ArrayLike) -> np.ndarray:
        """The inverse of from_left(T): a perturbation in this chart as the sheet's left one, (..., 6, 6)."""
        return np.linalg.inv(self.from_left(t))

    def between_error(self, ti: ArrayLike, tj: ArrayLike, z: ArrayLike) -> np.ndarray:
        """e = log(Z^-1 T_i^-1 T_j) in this chart's coordinates (SE(3) products); (..., 6)."""
        return self.log(_ops.inverse(_ops.array(ti) @ _ops.array(z)) @ _ops.array(tj))

    def between_jacobians(
        self, ti: ArrayLike, tj: ArrayLike, z: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(e, H_i, H_j) of ``between_error`` with respect to this chart's perturbations of T_i and T_j.

        With E = Z^-1 T_i^-1 T_j and L = log_jacobian(E): left charts H_j = L adjoint(Z^-1 T_i^-1),
        H_i = -H_j; right charts H_j = L, H_i = -L adjoint(T_j^-1 T_i).  (SE(3) group charts.)
        """
        ti, tj, z = (np.asarray(x, dtype=float) for x in (ti, tj, z))
        m = _ops.inverse(ti @ z)
        e_pose = m @ tj
        lj = self.log_jacobian(e_pose)
        if self.side == "left":
            hj = lj @ self.adjoint(m)
            return self.log(e_pose), -hj, hj
        return self.log(e_pose), -lj @ self.adjoint(_ops.inverse(tj) @ ti), lj
