"""APE and RPE of matched poses, by evo's formulas (translation part and rotation angle).

P = the estimate, Q = the truth, both ``T_world_body`` (m, 4, 4), matched and aligned.
APE per pose: ``|p_P - p_Q|`` (m) and the angle of ``C_P^T C_Q`` (degrees, in [0, 180]).
RPE per pair (i, j): ``E = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j)``, then ``|r_E|`` (m) and the angle of ``C_E`` (degrees).
"""

from __future__ import annotations

import numpy as np

from ..lie import so3
from ..lie.rotations import homogeneous_inverse

__all__ = ["angle_deg", "relative", "ape_errors", "rpe_errors"]


def angle_deg(c: np.ndarray) -> np.ndarray:
    """Rotation angles (...,) in degrees of rotation matrices (..., 3, 3)."""
    return np.degrees(np.linalg.norm(so3.log(c), axis=-1))


def relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a^-1 b`` for poses (..., 4, 4)."""
    return homogeneous_inverse(a) @ b


def ape_errors(est: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(translation m (m,), rotation deg (m,)) of matched poses est, gt (m, 4, 4)."""
    trans = np.linalg.norm(est[:, :3, 3] - gt[:, :3, 3], axis=1)
    return trans, angle_deg(np.swapaxes(est[:, :3, :3], 1, 2) @ gt[:, :3, :3])


def rpe_errors(est: np.ndarray, gt: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(translation m (p,), rotation deg (p,)) of the pairs (p, 2) of matched poses est, gt (m, 4, 4)."""
    i, j = pairs[:, 0], pairs[:, 1]
    e = relative(relative(gt[i], gt[j]), relative(est[i], est[j]))
    return np.linalg.norm(e[:, :3, 3], axis=1), angle_deg(e[:, :3, :3])
