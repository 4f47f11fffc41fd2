"""Trajectory error against ground truth, APE and RPE, with evo 1.38's definitions (docs/evaluation.md).

Poses are ``T_world_body``.  The steps, each in its module:

1. association (``association``): evo's nearest-stamp rule within ``t_max_diff`` (inclusive, not
   one-to-one), ``t_offset`` added to the estimate's stamps;
2. alignment (``alignment``): none, or Umeyama on positions (``se3``, ``sim3``) over the first
   ``n_to_align`` matched poses, or the origin alignment (``align_origin``);
3. APE per matched pose and RPE per pair (``pose_errors``); RPE pairs in frames, seconds or metres,
   consecutive or all, chosen on the reference or on the aligned estimate (``pairs``); pairs that
   span a ground-truth gap longer than ``max_pair_gap`` are dropped and counted;
4. statistics (``Stats``): rmse, mean, median, std (population), min, max, sse, as evo's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..lie.rotations import homogeneous
from .alignment import ALIGNMENTS, alignment, apply_alignment, apply_similarity, fit, origin_alignment
from .association import associate
from .model import Trajectory
from .pairs import RPE_UNITS, default_max_gap, pairs_by_index, pairs_by_path, pairs_by_time, spans_gap
from .pose_errors import ape_errors, rpe_errors

__all__ = [
    "ALIGNMENTS",
    "RPE_UNITS",
    "PAIRS_FROM",
    "Stats",
    "Errors",
    "associate",
    "alignment",
    "apply_alignment",
    "check_settings",
    "evaluate",
]

PAIRS_FROM = ("reference", "estimate")


@dataclass(frozen=True)
class Stats:
    """Summary of a set of errors (n,), as evo's ``get_all_statistics`` (std: population, ddof 0)."""

    rmse: float
    mean: float
    median: float
    std: float
    min: float
    max: float
    sse: float
    count: int

    @classmethod
    def of(cls, e: np.ndarray) -> Stats:
        """The statistics of e (n,); NaN and count 0 for no errors."""
        e = np.asarray(e, dtype=float)
        if e.size == 0:
            nan = float("nan")
            return cls(nan, nan, nan, nan, nan, nan, nan, 0)
        sq = np.power(e, 2)
        return cls(
            rmse=math.sqrt(np.mean(sq)),
            mean=float(np.mean(e)),
            median=float(np.median(e)),
            std=float(np.std(e)),
            min=float(np.min(e)),
            max=float(np.max(e)),
            sse=float(np.sum(sq)),
            count=int(e.size),
        )

    def to_dict(self) -> dict:
        return {
            "rmse": self.rmse,
            "mean": self.mean,
            "median": self.median,
            "std": self.std,
            "min": self.min,
            "max": self.max,
            "sse": self.sse,
            "count": self.count,
        }


def _json_number(value):
    """``math.inf`` as the string "inf" (JSON has no infinity: ``max_pair_gap`` inf keeps every pair)."""
    return "inf" if isinstance(value, float) and math.isinf(value) else value


@dataclass(frozen=True)
class Errors:
    """APE and RPE of one trajectory against the truth: statistics, per-pose and per-pair errors, settings.

    m matched poses, p kept RPE pairs; times in seconds, each trajectory's own clock.
    """

    ape_trans: Stats  # m
    ape_rot: Stats  # degrees
    rpe_trans: Stats  # m
    rpe_rot: Stats  # degrees
    times: np.ndarray  # (m,) matched estimate times
    ape_trans_each: np.ndarray  # (m,)
    ape_rot_each: np.ndarray  # (m,)
    aligned: np.ndarray  # (m, 4, 4) the matched estimate poses after alignment
    alignment: np.ndarray  # (4, 4) the applied transform [[s R, t], [0, 1]]
    gt_times: np.ndarray  # (m,) matched ground-truth times
    reference: np.ndarray  # (m, 4, 4) the matched ground-truth poses
    scale: float  # s of the alignment (1 unless sim3)
    rpe_pairs: np.ndarray  # (p, 2) indices (i, j) into the matched arrays
    rpe_times: np.ndarray  # (p,) the estimate time of each pair's second pose
    rpe_trans_each: np.ndarray  # (p,)
    rpe_rot_each: np.ndarray  # (p,)
    dropped_pairs: int  # pairs dropped for spanning a ground-truth gap
    settings: dict = field(default_factory=dict)  # the settings used (max_pair_gap: the value applied)

    def to_dict(self) -> dict:
        """The statistics, the dropped pairs, the alignment (4x4 list), the scale and the settings."""
        return {
            "ape_trans_m": self.ape_trans.to_dict(),
            "ape_rot_deg": self.ape_rot.to_dict(),
            "rpe_trans_m": self.rpe_trans.to_dict(),
            "rpe_rot_deg": self.rpe_rot.to_dict(),
            "dropped_pairs": self.dropped_pairs,
            "alignment": self.alignment.tolist(),
            "scale": self.scale,
            "settings": {k: _json_number(v) for k, v in self.settings.items()},
        }

    def per_pose(self) -> dict:
        """Per matched pose (lists of m): estimate and ground-truth times, APE translation (m) and rotation (deg)."""
        return {
            "times": self.times.tolist(),
            "gt_times": self.gt_times.tolist(),
            "ape_trans_m": self.ape_trans_each.tolist(),
            "ape_rot_deg": self.ape_rot_each.tolist(),
        }

    def per_pair(self) -> dict:
        """Per kept RPE pair (lists of p): i, j, the time of j, RPE translation (m) and rotation (deg)."""
        return {
            "i": self.rpe_pairs[:, 0].tolist(),
            "j": self.rpe_pairs[:, 1].tolist(),
            "times": self.rpe_times.tolist(),
            "rpe_trans_m": self.rpe_trans_each.tolist(),
            "rpe_rot_deg": self.rpe_rot_each.tolist(),
        }


def _choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} {value!r} is unknown: expected one of {', '.join(choices)}")


def _positive(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and np.isfinite(value) and value > 0


def _check_alignment(align: str, n_to_align, align_origin: bool) -> None:
    if n_to_align is not None:
        if align == "none":
            raise ValueError("n_to_align needs align 'se3' or 'sim3'")
        if isinstance(n_to_align, bool) or not isinstance(n_to_align, (int, np.integer)) or n_to_align < 3:
            raise ValueError(f"n_to_align must be an integer >= 3 (the poses an alignment needs), got {n_to_align!r}")
    if align_origin and align != "none":
        raise ValueError(f"align_origin cannot be used with align {align!r}: choose one alignment (as evo)")


def check_settings(
    align: str = "none",
    t_max_diff: float = 0.01,
    rpe_delta: float = 1.0,
    *,
    t_offset: float = 0.0,
    n_to_align: int | None = None,
    align_origin: bool = False,
    rpe_unit: str = "seconds",
    all_pairs: bool = False,
    max_pair_gap: float | None = None,
    pairs_from: str = "reference",
) -> None:
    """ValueError, naming the parameter first, for settings ``evaluate`` cannot use."""
    _choice("align", align, ALIGNMENTS)
    _choice("rpe_unit", rpe_unit, RPE_UNITS)
    _choice("pairs_from", pairs_from, PAIRS_FROM)
    for name, value in (("t_max_diff", t_max_diff), ("rpe_delta", rpe_delta)):
        if not _positive(value):
            raise ValueError(f"{name} must be a positive number")
    if rpe_unit == "frames" and not float(rpe_delta).is_integer():
        raise ValueError(f"rpe_delta must be a whole number of frames (>= 1) for rpe_unit 'frames', got {rpe_delta!r}")
    if not (isinstance(t_offset, (int, float, np.integer, np.floating)) and np.isfinite(t_offset)):
        raise ValueError("t_offset must be a finite number (seconds added to the estimate's times)")
    if max_pair_gap is not None and not (_positive(max_pair_gap) or max_pair_gap == math.inf):
        raise ValueError("max_pair_gap must be a positive number of seconds (math.inf keeps every pair)")
    _check_alignment(align, n_to_align, align_origin)


def _aligned(
    est: np.ndarray, gt: np.ndarray, align: str, n_to_align: int | None, align_origin: bool
) -> tuple[np.ndarray, np.ndarray, float]:
    """(the aligned estimate (m, 4, 4), the transform (4, 4), the scale)."""
    if align_origin:
        g = origin_alignment(est, gt)
        return apply_similarity(g[:3, :3], g[:3, 3], 1.0, est), g, 1.0
    if align == "none":
        return est.copy(), np.eye(4), 1.0
    r, t, s = fit(est, gt, align, n_to_align)
    return apply_similarity(r, t, s, est), homogeneous(s * r, t), s


def _rpe_pairs(unit: str, delta: float, all_pairs: bool, poses: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The pairs (p, 2) of the unit's rule on the chosen poses (m, 4, 4) and their times (m,)."""
    if unit == "frames":
        return pairs_by_index(poses.shape[0], int(delta), all_pairs)
    if unit == "meters":
        return pairs_by_path(poses[:, :3, 3], delta, all_pairs)
    return pairs_by_time(times, delta, all_pairs)


def evaluate(
    estimate: Trajectory,
    ground_truth: Trajectory,
    align: str = "none",
    t_max_diff: float = 0.01,
    rpe_delta: float = 1.0,
    *,
    t_offset: float = 0.0,
    n_to_align: int | None = None,
    align_origin: bool = False,
    rpe_unit: str = "seconds",
    all_pairs: bool = False,
    max_pair_gap: float | None = None,
    pairs_from: str = "reference",
) -> Errors:
    """APE and RPE of an estimated trajectory against the ground truth (see the module notes).

    ``rpe_unit`` frames and meters pair as evo does; seconds pairs every matched pose with the first
    at least ``rpe_delta`` later (``all_pairs``: the nearest to it within 10%).  ``pairs_from``: the
    poses (and times) pairs are chosen on, the ground truth's or the aligned estimate's (evo's default).
    ``max_pair_gap`` None: 10 times the median interval of the raw ground-truth times; ``math.inf``
    keeps every pair (evo).  Raises ValueError for bad settings (``check_settings``), when fewer than
    2 poses match (with the count) or when the alignment is degenerate.
    """
    settings = {
        "align": align,
        "t_max_diff": t_max_diff,
        "t_offset": t_offset,
        "n_to_align": n_to_align,
        "align_origin": align_origin,
        "rpe_delta": rpe_delta,
        "rpe_unit": rpe_unit,
        "all_pairs": all_pairs,
        "max_pair_gap": max_pair_gap,
        "pairs_from": pairs_from,
    }
    check_settings(**settings)
    t_est, t_gt = np.asarray(estimate.timestamps, dtype=float), np.asarray(ground_truth.timestamps, dtype=float)
    i_est, i_gt = associate(t_est, t_gt, t_max_diff, t_offset)
    if i_est.size < 2:
        raise ValueError(
            f"only {i_est.size} estimate poses have a ground-truth pose within {t_max_diff:g} s "
            "(different time bases? raise --t-max-diff)"
        )
    g, times, gt_times = ground_truth.poses[i_gt], t_est[i_est], t_gt[i_gt]
    e, transform, scale = _aligned(estimate.poses[i_est], g, align, n_to_align, align_origin)
    on_reference = pairs_from == "reference"
    pairs = _rpe_pairs(rpe_unit, rpe_delta, all_pairs, g if on_reference else e, gt_times if on_reference else times)
    gap = default_max_gap(t_gt) if max_pair_gap is None else float(max_pair_gap)
    spanning = spans_gap(t_gt, i_gt, pairs, gap)
    pairs = pairs[~spanning]
    ape_t, ape_r = ape_errors(e, g)
    rpe_t, rpe_r = rpe_errors(e, g, pairs)
    settings["max_pair_gap"] = gap  # the value applied
    return Errors(
        ape_trans=Stats.of(ape_t),
        ape_rot=Stats.of(ape_r),
        rpe_trans=Stats.of(rpe_t),
        rpe_rot=Stats.of(rpe_r),
        times=times,
        ape_trans_each=ape_t,
        ape_rot_each=ape_r,
        aligned=e,
        alignment=transform,
        gt_times=gt_times,
        reference=g,
        scale=float(scale),
        rpe_pairs=pairs,
        rpe_times=times[pairs[:, 1]],
        rpe_trans_each=rpe_t,
        rpe_rot_each=rpe_r,
        dropped_pairs=int(np.count_nonzero(spanning)),
        settings=settings,
    )
