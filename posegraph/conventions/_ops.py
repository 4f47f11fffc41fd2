"""The group primitives the charts are written with, for real and complex arrays alike.

Real (float64) arrays go to ``posegraph.lie`` (the closed forms); complex ones to
``posegraph.lie.complex_step`` (the analytic forms that the complex-step judge differentiates).
Poses (..., 4, 4), twists [rho, phi] (..., 6), quaternions [x, y, z, w] (..., 4) with w >= 0.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..lie import complex_step as cs
from ..lie import rotations, se3, so3

__all__ = ["array", "exp", "log", "inverse", "so3_exp", "so3_log", "quaternion", "rotation", "pose"]


def array(x: ArrayLike) -> np.ndarray:
    """x as an array: complex kept, anything else float64."""
    x = np.asarray(x)
    return x if np.iscomplexobj(x) else x.astype(float)


def exp(xi: ArrayLike) -> np.ndarray:
    """se3.exp: (..., 6) -> (..., 4, 4)."""
    xi = array(xi)
    return cs.se3_exp(xi) if np.iscomplexobj(xi) else se3.exp(xi)


def log(t: ArrayLike) -> np.ndarray:
    """se3.log: (..., 4, 4) -> (..., 6)."""
    t = array(t)
    return cs.se3_log(t) if np.iscomplexobj(t) else se3.log(t)


def inverse(t: ArrayLike) -> np.ndarray:
    """T^-1: (..., 4, 4) -> (..., 4, 4)."""
    t = array(t)
    return cs.se3_inverse(t) if np.iscomplexobj(t) else se3.inverse(t)


def so3_exp(phi: ArrayLike) -> np.ndarray:
    """so3.exp: (..., 3) -> (..., 3, 3)."""
    phi = array(phi)
    return cs.so3_exp(phi) if np.iscomplexobj(phi) else so3.exp(phi)


def so3_log(c: ArrayLike) -> np.ndarray:
    """so3.log: (..., 3, 3) -> (..., 3)."""
    c = array(c)
    return cs.so3_log(c) if np.iscomplexobj(c) else so3.log(c)


def quaternion(c: ArrayLike) -> np.ndarray:
    """[x, y, z, w] (..., 4), w >= 0, of rotation matrices (..., 3, 3)."""
    c = array(c)
    return cs.quaternion_from_matrix(c) if np.iscomplexobj(c) else rotations.matrix_to_quaternion(c)


def rotation(q: ArrayLike) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions [x, y, z, w] (..., 4)."""
    q = array(q)
    return cs.matrix_from_quaternion(q) if np.iscomplexobj(q) else rotations.quaternion_to_matrix(q)


def pose(c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """[[C, t], [0, 1]] (..., 4, 4) from rotations (..., 3, 3) and translations (..., 3), the dtype kept."""
    shape = np.broadcast_shapes(c.shape[:-2], t.shape[:-1])
    out = np.zeros(shape + (4, 4), dtype=np.result_type(c, t))
    out[..., :3, :3] = c
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out
