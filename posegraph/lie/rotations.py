"""Rotation parametrisations and homogeneous-matrix helpers, batched (numpy only).

Quaternions are ``(..., 4)`` in g2o's order ``[qx, qy, qz, qw]``; roll-pitch-yaw
is ``(..., 3)`` ``[roll, pitch, yaw]`` with ``C = Rz(yaw) Ry(pitch) Rx(roll)``
(GTSAM's ``Rot3::Ypr``, the TORO convention); SE(2) parameters are
``(..., 3)`` ``[x, y, theta]``.  Poses are ``(..., 4, 4)`` or ``(..., 3, 3)``.

``quaternion_to_matrix`` follows GTSAM's reader operation for operation
(normalise by ``1/sqrt(w w + x x + y y + z z)``, then Eigen's
``toRotationMatrix``), so the rotations equal those of ``gtsam.readG2o`` to the bit.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "normalise_quaternion",
    "quaternion_to_matrix",
    "matrix_to_quaternion",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "homogeneous",
    "homogeneous_inverse",
    "nearest_rotation",
    "se2_to_matrix",
    "matrix_to_se2",
    "se2_log",
]


def normalise_quaternion(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit quaternions (..., 4), norms (...)) for q = [x, y, z, w] (..., 4)."""
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    norm = np.sqrt(w * w + x * x + y * y + z * z)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = 1.0 / norm
        return np.stack([f * x, f * y, f * z, f * w], axis=-1), norm


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions [x, y, z, w] (..., 4), as Eigen computes them."""
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 - (tyy + tzz)
    out[..., 0, 1] = txy - twz
    out[..., 0, 2] = txz + twy
    out[..., 1, 0] = txy + twz
    out[..., 1, 1] = 1.0 - (txx + tzz)
    out[..., 1, 2] = tyz - twx
    out[..., 2, 0] = txz - twy
    out[..., 2, 1] = tyz + twx
    out[..., 2, 2] = 1.0 - (txx + tyy)
    return out


def matrix_to_quaternion(c: np.ndarray) -> np.ndarray:
    """Unit quaternions [x, y, z, w] (..., 4) with w >= 0 of rotation matrices (..., 3, 3).

    Shepperd's method: each row uses the largest of the four candidate
    divisors, so nothing is lost near 180 degrees.
    """
    c = np.asarray(c, dtype=float)
    m00, m11, m22 = c[..., 0, 0], c[..., 1, 1], c[..., 2, 2]
    trace = m00 + m11 + m22
    cand = np.stack([trace, m00, m11, m22], axis=-1)
    pick = np.argmax(cand, axis=-1)
    q = np.empty(c.shape[:-2] + (4,))
    # w largest
    s = np.sqrt(np.maximum(1.0 + trace, 0.0)) * 2.0
    with np.errstate(divide="ignore", invalid="ignore"):
        qw = np.stack(
            [
                (c[..., 2, 1] - c[..., 1, 2]) / s,
                (c[..., 0, 2] - c[..., 2, 0]) / s,
                (c[..., 1, 0] - c[..., 0, 1]) / s,
                0.25 * s,
            ],
            axis=-1,
        )
        s = np.sqrt(np.maximum(1.0 + m00 - m11 - m22, 0.0)) * 2.0
        qx = np.stack(
            [
                0.25 * s,
                (c[..., 0, 1] + c[..., 1, 0]) / s,
                (c[..., 0, 2] + c[..., 2, 0]) / s,
                (c[..., 2, 1] - c[..., 1, 2]) / s,
            ],
            axis=-1,
        )
        s = np.sqrt(np.maximum(1.0 + m11 - m00 - m22, 0.0)) * 2.0
        qy = np.stack(
            [
                (c[..., 0, 1] + c[..., 1, 0]) / s,
                0.25 * s,
                (c[..., 1, 2] + c[..., 2, 1]) / s,
                (c[..., 0, 2] - c[..., 2, 0]) / s,
            ],
            axis=-1,
        )
        s = np.sqrt(np.maximum(1.0 + m22 - m00 - m11, 0.0)) * 2.0
        qz = np.stack(
            [
                (c[..., 0, 2] + c[..., 2, 0]) / s,
                (c[..., 1, 2] + c[..., 2, 1]) / s,
                0.25 * s,
                (c[..., 1, 0] - c[..., 0, 1]) / s,
            ],
            axis=-1,
        )
    choices = np.stack([qw, qx, qy, qz], axis=-2)
    q = np.take_along_axis(choices, pick[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:4] < 0.0, -q, q)


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """C = Rz(yaw) Ry(pitch) Rx(roll) (..., 3, 3) for rpy = [roll, pitch, yaw] (..., 3)."""
    cx, sx = np.cos(rpy[..., 0]), np.sin(rpy[..., 0])
    cy, sy = np.cos(rpy[..., 1]), np.sin(rpy[..., 1])
    cz, sz = np.cos(rpy[..., 2]), np.sin(rpy[..., 2])
    out = np.empty(rpy.shape[:-1] + (3, 3))
    out[..., 0, 0] = cy * cz
    out[..., 0, 1] = -cx * sz + sx * sy * cz
    out[..., 0, 2] = sx * sz + cx * sy * cz
    out[..., 1, 0] = cy * sz
    out[..., 1, 1] = cx * cz + sx * sy * sz
    out[..., 1, 2] = -sx * cz + cx * sy * sz
    out[..., 2, 0] = -sy
    out[..., 2, 1] = sx * cy
    out[..., 2, 2] = cx * cy
    return out


def matrix_to_rpy(c: np.ndarray) -> np.ndarray:
    """[roll, pitch, yaw] (..., 3) of rotation matrices (..., 3, 3), the inverse of rpy_to_matrix."""
    roll = np.arctan2(c[..., 2, 1], c[..., 2, 2])
    pitch = np.arctan2(-c[..., 2, 0], np.hypot(c[..., 0, 0], c[..., 1, 0]))
    yaw = np.arctan2(c[..., 1, 0], c[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def homogeneous(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Homogeneous poses (..., d+1, d+1) from rotations (..., d, d) and translations (..., d); batch axes broadcast."""
    rotation, translation = np.asarray(rotation, dtype=float), np.asarray(translation, dtype=float)
    d = rotation.shape[-1]
    out = np.zeros(np.broadcast_shapes(rotation.shape[:-2], translation.shape[:-1]) + (d + 1, d + 1))
    out[..., :d, :d] = rotation
    out[..., :d, d] = translation
    out[..., d, d] = 1.0
    return out


def nearest_rotation(m: np.ndarray) -> np.ndarray:
    """Nearest rotation matrices (Frobenius) to m (..., d, d), by SVD with the determinant fixed to +1."""
    u, _, vt = np.linalg.svd(m)
    u[..., :, -1] *= np.sign(np.linalg.det(u @ vt))[..., None]
    return u @ vt


def se2_to_matrix(p: np.ndarray) -> np.ndarray:
    """Homogeneous SE(2) poses (..., 3, 3) of [x, y, theta] (..., 3)."""
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    out = np.zeros(p.shape[:-1] + (3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 0, 2] = p[..., 0]
    out[..., 1, 2] = p[..., 1]
    out[..., 2, 2] = 1.0
    return out


def matrix_to_se2(t: np.ndarray) -> np.ndarray:
    """[x, y, theta] (..., 3), theta in (-pi, pi], of homogeneous SE(2) poses (..., 3, 3)."""
    return np.stack([t[..., 0, 2], t[..., 1, 2], np.arctan2(t[..., 1, 0], t[..., 0, 0])], axis=-1)


def homogeneous_inverse(t: np.ndarray) -> np.ndarray:
    """Inverses of homogeneous poses (..., d+1, d+1): [[C^T, -C^T r], [0, 1]]."""
    d = t.shape[-1] - 1
    ct = np.swapaxes(t[..., :d, :d], -1, -2)
    return homogeneous(ct, -np.einsum("...ij,...j->...i", ct, t[..., :d, d]))


def se2_log(t: np.ndarray) -> np.ndarray:
    """The SE(2) logarithm of homogeneous matrices (m, 3, 3) in GTSAM's ``Pose2::Logmap`` order, [v_x, v_y,
    theta] (m, 3): ``v = [[a, b], [-b, a]] t`` with ``a = (theta/2) cot(theta/2)``, ``b = theta/2``.

    The same map as GTSAM's, written without its ``R^T t - t``, which cancels near a zero angle (GTSAM's loses
    about ``1e-16 / |theta|`` relative there: 1e-8 at 1e-8 rad); ``a`` from its series below 1e-4 rad."""
    w = np.arctan2(t[:, 1, 0], t[:, 0, 0])
    half = 0.5 * w
    small = np.abs(w) < 1e-4
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(small, 1.0 - w * w / 12.0 - w**4 / 720.0, half / np.tan(np.where(small, 1.0, half)))
    p = t[:, :2, 2]
    v = np.stack([a * p[:, 0] + half * p[:, 1], -half * p[:, 0] + a * p[:, 1]], axis=1)
    return np.concatenate([v, w[:, None]], axis=1)
