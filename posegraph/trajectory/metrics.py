"""Trajectory error against ground truth: APE and RPE, with GTSAM's alignment.

Conventions (as evo's): poses ``T_world_body``; an estimate is matched to the
ground truth by timestamp (each estimate time to the nearest ground-truth time
within ``t_max_diff`` seconds, each ground-truth pose used once), then aligned
to it by ``align``:

- ``none``: as they are;
- ``se3``: the rigid motion ``G`` (``gtsam.Pose3.Align`` of the matched
  positions) that best maps the estimate's positions onto the truth's;
  every estimated pose becomes ``G T``;
- ``sim3``: a similarity (``gtsam.Similarity3.Align``), for monocular
  trajectories of unknown scale: positions ``s (R p + t)``, rotations ``R C``.

APE, per matched pose: the translation error ``|p_est - p_gt|`` (m) and the
rotation error, the angle of ``C_gt^T C_est`` (degrees).  RPE, per pair of
matched poses ``delta`` seconds apart (the first at least ``delta`` later):
the same two numbers for ``E = (T_gt,i^-1 T_gt,j)^-1 (T_est,i^-1 T_est,j)``.
Each is summarised by RMSE, mean, median and max.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..lie import so3
from .model import Trajectory

__all__ = ["ALIGNMENTS", "Stats", "Errors", "associate", "alignment", "apply_alignment", "check_settings", "evaluate"]

ALIGNMENTS = ("none", "se3", "sim3")


@dataclass(frozen=True)
class Stats:
    """Summary of a set of errors (n,)."""

    rmse: float
    mean: float
    median: float
    max: float
    count: int

    @classmethod
    def of(cls, e: np.ndarray) -> Stats:
        if e.size == 0:
            return cls(float("nan"), float("nan"), float("nan"), float("nan"), 0)
        return cls(
            float(np.sqrt(np.mean(e * e))), float(np.mean(e)), float(np.median(e)), float(np.max(e)), int(e.size)
        )

    def to_dict(self) -> dict:
        return {"rmse": self.rmse, "mean": self.mean, "median": self.median, "max": self.max, "count": self.count}


@dataclass(frozen=True)
class Errors:
    """APE and RPE of one trajectory against the truth, with the per-pose APE for plots."""

    ape_trans: Stats  # m
    ape_rot: Stats  # degrees
    rpe_trans: Stats  # m
    rpe_rot: Stats  # degrees
    times: np.ndarray  # (m,) matched estimate times (s)
    ape_trans_each: np.ndarray  # (m,)
    ape_rot_each: np.ndarray  # (m,)
    aligned: np.ndarray  # (m, 4, 4) the matched estimate poses after alignment
    alignment: np.ndarray  # (4, 4) the applied transform (similarity: the top-left block holds s R)

    def to_dict(self) -> dict:
        return {
            "ape_trans_m": self.ape_trans.to_dict(),
            "ape_rot_deg": self.ape_rot.to_dict(),
            "rpe_trans_m": self.rpe_trans.to_dict(),
            "rpe_rot_deg": self.rpe_rot.to_dict(),
        }


def associate(t_est: np.ndarray, t_gt: np.ndarray, max_diff: float) -> tuple[np.ndarray, np.ndarray]:
    """(i_est, i_gt) index pairs: each estimate time to the nearest truth time within max_diff, each truth once."""
    t_est, t_gt = np.asarray(t_est, dtype=float), np.asarray(t_gt, dtype=float)
    if t_gt.size == 0 or t_est.size == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    right = np.clip(np.searchsorted(t_gt, t_est), 0, t_gt.size - 1)
    left = np.clip(right - 1, 0, t_gt.size - 1)
    pick = np.where(np.abs(t_gt[left] - t_est) <= np.abs(t_gt[right] - t_est), left, right)
    diff = np.abs(t_gt[pick] - t_est)
    ok = np.nonzero(diff <= max_diff)[0]
    order = ok[np.argsort(diff[ok], kind="stable")]
    _, first = np.unique(pick[order], return_index=True)
    keep = np.sort(order[first])
    return keep.astype(np.intp), pick[keep].astype(np.intp)


def alignment(est: np.ndarray, gt: np.ndarray, how: str) -> np.ndarray:
    """The 4x4 transform aligning matched estimate poses (m, 4, 4) to the truth (top-left s R for sim3)."""
    import gtsam

    if how not in ALIGNMENTS:
        raise ValueError(f"unknown alignment {how!r}: expected one of {', '.join(ALIGNMENTS)}")
    if how == "none":
        return np.eye(4)
    a = np.ascontiguousarray(gt[:, :3, 3].T)
    b = np.ascontiguousarray(est[:, :3, 3].T)
    if est.shape[0] < 3:
        raise ValueError(f"{how} alignment needs at least 3 matched poses, got {est.shape[0]}")
    if how == "se3":
        pose = gtsam.Pose3.Align(a, b)
        if pose is None:
            raise ValueError("se3 alignment failed: the matched positions are degenerate (collinear?)")
        return pose.matrix()
    sim = gtsam.Similarity3.Align([(a[:, k], b[:, k]) for k in range(a.shape[1])])
    s = float(sim.scale())
    if not (np.isfinite(s) and s > 0):
        raise ValueError("sim3 alignment failed: the matched positions are degenerate (collinear?)")
    out = np.eye(4)
    out[:3, :3] = s * sim.rotation().matrix()
    out[:3, 3] = s * np.asarray(sim.translation())
    return out


def apply_alignment(g: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Poses (m, 4, 4) after the alignment g: positions g(p), rotations R_g C (scale removed)."""
    sr = g[:3, :3]
    s = np.cbrt(np.linalg.det(sr))
    out = poses.copy()
    out[:, :3, :3] = (sr / s) @ poses[:, :3, :3]
    out[:, :3, 3] = np.einsum("ij,nj->ni", sr, poses[:, :3, 3]) + g[:3, 3]
    return out


def _angle_deg(c: np.ndarray) -> np.ndarray:
    return np.degrees(np.linalg.norm(so3.log(c), axis=-1))


def _relative(poses: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    a, b = poses[i], poses[j]
    ct = np.swapaxes(a[:, :3, :3], 1, 2)
    out = np.zeros((i.size, 4, 4))
    out[:, :3, :3] = ct @ b[:, :3, :3]
    out[:, :3, 3] = np.einsum("nij,nj->ni", ct, b[:, :3, 3] - a[:, :3, 3])
    out[:, 3, 3] = 1.0
    return out


def check_settings(align: str = "none", t_max_diff: float = 0.01, rpe_delta: float = 1.0) -> None:
    """ValueError, naming the parameter first, for settings ``evaluate`` cannot use."""
    if align not in ALIGNMENTS:
        raise ValueError(f"align {align!r} is unknown: expected one of {', '.join(ALIGNMENTS)}")
    for name, value in (("t_max_diff", t_max_diff), ("rpe_delta", rpe_delta)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive number")


def evaluate(
    estimate: Trajectory,
    ground_truth: Trajectory,
    align: str = "none",
    t_max_diff: float = 0.01,
    rpe_delta: float = 1.0,
) -> Errors:
    """APE and RPE of an estimated trajectory against the ground truth (see the module notes).

    Raises ValueError when fewer than 2 poses match (with the count) or the alignment is degenerate.
    """
    check_settings(align, t_max_diff, rpe_delta)
    t_est, est, t_gt, gt = estimate.timestamps, estimate.poses, ground_truth.timestamps, ground_truth.poses
    i_est, i_gt = associate(t_est, t_gt, t_max_diff)
    if i_est.size < 2:
        raise ValueError(
            f"only {i_est.size} estimate poses have a ground-truth pose within {t_max_diff:g} s "
            "(different time bases? raise --t-max-diff)"
        )
    e, g = est[i_est], gt[i_gt]
    g_align = alignment(e, g, align)
    e = apply_alignment(g_align, e)
    trans = np.linalg.norm(e[:, :3, 3] - g[:, :3, 3], axis=1)
    rot = _angle_deg(np.swapaxes(g[:, :3, :3], 1, 2) @ e[:, :3, :3])
    t = np.asarray(t_gt, dtype=float)[i_gt]
    j = np.searchsorted(t, t + rpe_delta - 1e-9)
    ok = np.nonzero(j < t.size)[0]
    rel_e = _relative(e, ok, j[ok])
    rel_g = _relative(g, ok, j[ok])
    err = _relative(np.concatenate([rel_g, rel_e]), np.arange(ok.size), np.arange(ok.size) + ok.size)
    return Errors(
        ape_trans=Stats.of(trans),
        ape_rot=Stats.of(rot),
        rpe_trans=Stats.of(np.linalg.norm(err[:, :3, 3], axis=1)),
        rpe_rot=Stats.of(_angle_deg(err[:, :3, :3])),
        times=np.asarray(t_est, dtype=float)[i_est],
        ape_trans_each=trans,
        ape_rot_each=rot,
        aligned=e,
        alignment=g_align,
    )
