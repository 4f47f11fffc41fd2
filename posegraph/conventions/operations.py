"""The group operations with their Jacobians in any chart: act on a point, inverse, compose,
plus/minus (the chart's retraction and local coordinates), interpolation (numpy only).

Each function returns the value, then one Jacobian per argument, with respect to chart ``c``'s
perturbation of every pose argument and in ``c``'s coordinates of every pose result.  The sheet's
left-chart Jacobians (``posegraph.lie``: ``(T p)^odot``, ``-Ad(T^-1)``, ``Ad(T_1)``, ``A(alpha, xi)``)
move to chart c by ``H_c = from_left(out) H_left to_left(in)``; plus and minus are the chart's own:

- plus(T, d) = perturb(T, d) = X:  d/dd = exp_jacobian(d);  d/dT = adjoint(exp(d)) (left) or
  adjoint(exp(d))^-1 (right);
- minus(T1, T2) = local(T1, T2) = log(r), r = relative(T1, T2):  d/dT2 = log_jacobian(r);
  d/dT1 = -log_jacobian(r) adjoint(r) (left) or -log_jacobian(r) adjoint(r)^-1 (right).

Every value function also takes complex arrays (for the complex-step judge).  Poses (..., 4, 4),
points (..., 3), tangents (..., 6), Jacobians (..., 6 or 3, 6 or 3).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..lie import se3
from . import _ops
from ._base import BaseChart

__all__ = [
    "act_value",
    "interpolate_value",
    "act",
    "inverse",
    "compose",
    "plus",
    "minus",
    "interpolate",
]


def act_value(t: ArrayLike, p: ArrayLike) -> np.ndarray:
    """T p = C p + r: poses (..., 4, 4), points (..., 3) -> (..., 3)."""
    t, p = _ops.array(t), _ops.array(p)
    return np.einsum("...ij,...j->...i", t[..., :3, :3], p) + t[..., :3, 3]


def interpolate_value(t1: ArrayLike, t2: ArrayLike, alpha: float) -> np.ndarray:
    """T(alpha) = exp(alpha log(T2 T1^-1)^) T1 (the sheet's interpolation), (..., 4, 4)."""
    t1, t2 = _ops.array(t1), _ops.array(t2)
    return _ops.exp(alpha * _ops.log(t2 @ _ops.inverse(t1))) @ t1


def _moved(c: BaseChart, h_left: np.ndarray, out: np.ndarray, arg: np.ndarray) -> np.ndarray:
    """from_left(out) H_left to_left(arg): a left-chart Jacobian between poses, in chart c."""
    return c.from_left(out) @ h_left @ c.to_left(arg)


def act(c: BaseChart, t: ArrayLike, p: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T p, d(Tp)/dT (..., 3, 6), d(Tp)/dp = C (..., 3, 3)); left chart: d/dT = [1, -(T p)^] (odot)."""
    t, p = np.asarray(t, dtype=float), np.asarray(p, dtype=float)
    q = act_value(t, p)
    odot = se3.odot(np.concatenate([q, np.ones(q.shape[:-1] + (1,))], axis=-1))[..., :3, :]
    return q, odot @ c.to_left(t), t[..., :3, :3]


def inverse(c: BaseChart, t: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(T^-1, H); left chart: H = -Ad(T^-1)."""
    t = np.asarray(t, dtype=float)
    ti = se3.inverse(t)
    return ti, _moved(c, -se3.adjoint(ti), ti, t)


def compose(c: BaseChart, t1: ArrayLike, t2: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T1 T2, H_1, H_2); left chart: H_1 = 1, H_2 = Ad(T1)."""
    t1, t2 = np.asarray(t1, dtype=float), np.asarray(t2, dtype=float)
    t12 = t1 @ t2
    eye = np.broadcast_to(np.eye(6), t12.shape[:-2] + (6, 6))
    return t12, _moved(c, eye, t12, t1), _moved(c, se3.adjoint(t1), t12, t2)


def plus(c: BaseChart, t: ArrayLike, d: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(X = perturb(T, d), dX/dT, dX/dd), both in c's coordinates of X (see the module docstring)."""
    t, d = np.asarray(t, dtype=float), np.asarray(d, dtype=float)
    step = c.exp(d)
    ad = c.adjoint(step)
    return c.perturb(t, d), ad if c.side == "left" else np.linalg.inv(ad), c.exp_jacobian(d)


def minus(c: BaseChart, t1: ArrayLike, t2: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(d = local(T1, T2), dd/dT1, dd/dT2) (see the module docstring)."""
    r = c.relative(np.asarray(t1, dtype=float), np.asarray(t2, dtype=float))
    lj = c.log_jacobian(r)
    ad = c.adjoint(r)
    return c.log(r), -lj @ (ad if c.side == "left" else np.linalg.inv(ad)), lj


def interpolate(c: BaseChart, t1: ArrayLike, t2: ArrayLike, alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T(alpha), H_1, H_2); left chart: H_2 = A(alpha, xi), H_1 = 1 - A, xi = log(T2 T1^-1)."""
    t1, t2 = np.asarray(t1, dtype=float), np.asarray(t2, dtype=float)
    t_alpha, xi = se3.interpolate(t1, t2, alpha, return_twist=True)
    a = se3.interp_jacobian(np.full(xi.shape[:-1], float(alpha)), xi)
    return t_alpha, _moved(c, np.eye(6) - a, t_alpha, t1), _moved(c, a, t_alpha, t2)
