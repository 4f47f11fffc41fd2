"""Aligning matched estimate poses to the truth, as evo 1.38 does (``umeyama_alignment``, ``align_origin``).

Poses are ``T_world_body`` (m, 4, 4).  ``se3`` and ``sim3`` fit, on **positions only**, the
rotation R, translation t and (sim3) scale s minimising ``sum |p_gt - (s R p_est + t)|^2``
(Umeyama 1991), over the first ``n_to_align`` matched poses (None: all).  An aligned pose is
``[R C, s R p + t]``: the scale acts on positions only, so rotations stay rotations.  The origin
alignment is the rigid motion ``T_gt,0 T_est,0^-1`` moving the first estimated pose onto the first
true one.  Every transform is returned as the 4x4 ``[[s R, t], [0, 1]]``.
"""

from __future__ import annotations

import numpy as np

from ..lie.rotations import homogeneous, homogeneous_inverse

__all__ = ["ALIGNMENTS", "umeyama", "fit", "alignment", "origin_alignment", "apply_similarity", "apply_alignment"]

ALIGNMENTS = ("none", "se3", "sim3")


def umeyama(x: np.ndarray, y: np.ndarray, with_scale: bool = False) -> tuple[np.ndarray, np.ndarray, float]:
    """(R (d, d), t (d,), s) minimising ``sum |y_k - (s R x_k + t)|^2`` for points x, y (n, d); s = 1 without scale.

    Raises ValueError when the cross-covariance has rank below d - 1 (coincident or collinear points).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    n, d = x.shape
    mean_x, mean_y = x.mean(axis=0), y.mean(axis=0)
    sigma_x = 1.0 / n * (np.linalg.norm(x - mean_x) ** 2)
    cov = 1.0 / n * ((y - mean_y).T @ (x - mean_x))
    u, sv, vt = np.linalg.svd(cov)
    if np.count_nonzero(sv > np.finfo(sv.dtype).eps) < d - 1:
        raise ValueError("the matched positions are degenerate (coincident or collinear)")
    sign = np.ones(d)
    if np.linalg.det(u) * np.linalg.det(vt) < 0.0:
        sign[-1] = -1.0
    r = (u * sign) @ vt
    s = float(1 / sigma_x * np.sum(sv * sign)) if with_scale else 1.0
    return r, mean_y - s * (r @ mean_x), s


def fit(
    est: np.ndarray, gt: np.ndarray, how: str, n_to_align: int | None = None
) -> tuple[np.ndarray, np.ndarray, float]:
    """(R, t, s) of alignment ``how`` (one of ALIGNMENTS) of matched poses est onto gt (m, 4, 4)."""
    if how not in ALIGNMENTS:
        raise ValueError(f"align {how!r} is unknown: expected one of {', '.join(ALIGNMENTS)}")
    if how == "none":
        return np.eye(3), np.zeros(3), 1.0
    k = est.shape[0] if n_to_align is None else min(int(n_to_align), est.shape[0])
    if k < 3:
        raise ValueError(f"{how} alignment needs at least 3 matched poses, got {k}")
    try:
        return umeyama(est[:k, :3, 3], gt[:k, :3, 3], with_scale=how == "sim3")
    except ValueError as exc:
        raise ValueError(f"{how} alignment failed: {exc}") from None


def alignment(est: np.ndarray, gt: np.ndarray, how: str, n_to_align: int | None = None) -> np.ndarray:
    """The 4x4 ``[[s R, t], [0, 1]]`` of alignment ``how`` of matched poses est onto gt (m, 4, 4)."""
    r, t, s = fit(est, gt, how, n_to_align)
    return homogeneous(s * r, t)


def origin_alignment(est: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """The rigid motion (4, 4) ``gt[0] est[0]^-1`` that moves the first estimated pose onto the first true one."""
    return gt[0] @ homogeneous_inverse(est[0])


def apply_similarity(r: np.ndarray, t: np.ndarray, s: float, poses: np.ndarray) -> np.ndarray:
    """Poses (m, 4, 4) as ``[R C, R (s p) + t]``: scaled positions, then the rigid motion (R, t) on the left."""
    out = poses.copy()
    out[:, :3, :3] = r @ poses[:, :3, :3]
    out[:, :3, 3] = np.einsum("ij,nj->ni", r, s * poses[:, :3, 3]) + t
    return out


def apply_alignment(g: np.ndarray, poses: np.ndarray, scale: float | None = None) -> np.ndarray:
    """Poses (m, 4, 4) after the 4x4 alignment ``g = [[s R, t], [0, 1]]``; scale None: ``det(s R)^(1/3)``."""
    s = float(np.cbrt(np.linalg.det(g[:3, :3]))) if scale is None else float(scale)
    return apply_similarity(g[:3, :3] / s, g[:3, 3], s, poses)
