"""``smooth(trajectory, options) -> SmoothResult``: the whole pipeline, piece by piece.

1. Times relative to the first pose (EuRoC nanoseconds subtracted exactly);
   gaps longer than ``max_gap`` cut the trajectory into pieces smoothed
   separately (the motion prior never bridges them); gaps above 5x the median
   sampling interval are reported.
2. Noise levels (``noise.estimate_noise``) over all pieces, unless given.
3. Keyframes per piece: ``keyframe_every`` input poses, or ``keyframe_dt``
   seconds, or by default every N-th input pose with N three quarters of the
   shortest smoothing time of the six axes in sampling intervals, rounded (the
   geodesic between keyframes then departs from a curve by about 7% of its
   amplitude at the frequency where the prior starts smoothing, whose share of
   the motion is then about the noise's); at least three per piece.
4. The factors (``model.build_factors``) solved by the project's
   Levenberg-Marquardt (``posegraph.optimizer.lm.LevenbergMarquardt``, which
   evaluates the factors ``lm.CHUNK`` at a time: a million poses in a few GB) in the right
   chart ``T <- T exp(d^)``: its Jacobians hold adjoints of relative poses
   only, so the conditioning does not depend on how far the trajectory runs
   from the solver's centroid frame (tens of kilometres of road).  The start is the input
   interpolated at the keyframes after a cheap linear smoothing (rotations
   along their path, positions per world axis), so that two iterations
   usually suffice.
5. Refinement (absolute measurements, estimated noise): the translation PSDs
   are estimated again along the body-frame path of the smoothed rotations,
   which are much better than the rotation-only smoothing of step 2 (a car's
   heading comes out of its positions once it may not slide sideways).  Each
   translation axis whose new PSD differs by more than 1.5x is tried in turn
   and kept only if the smoother's own risk estimate goes down: SURE in
   whitened measurement units, ``|r + H d|^2 - N + 2 tr(S)``, the problem
   linearised at the previous solution, ``d`` its Gauss-Newton step with the
   new weights (which lands on the new optimum: the problem is nearly linear
   there), ``S`` its hat matrix with the trace estimated by one Rademacher
   probe (one more linear solve).  This guards against the feedback of a body
   axis whose motion the first smoothing removed (a car pitching on its
   suspension).
6. The output at every input time (or every ``resample_dt`` seconds within
   each piece), interpolated from the keyframes.

The minimum: a piece needs ``MIN_POSES`` (8) poses to be smoothed (and to take
part in the noise estimate); shorter pieces between gaps are passed through
unchanged, with a warning, and a trajectory with no such piece is refused
with an ``InputError`` naming its source (one line, ``file: reason``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError, warn
from ..io.trajectory import Trajectory
from ..optimizer.lm import LevenbergMarquardt
from ..optimizer.params import LMParams
from ..optimizer.result import Iteration, Result
from .model import build_factors, interpolate_keyframes, keyframe_times, split_pieces
from .noise import MIN_POSES, Q_RATIO_FLOOR, NoiseModel, estimate_noise, translation_psd, with_smoothness

__all__ = [
    "MIN_POSES",
    "GAP_WARN_FACTOR",
    "REFINE_RATIO",
    "SmoothOptions",
    "Piece",
    "SmoothResult",
    "ProgressCallback",
    "relative_times",
    "KEYFRAME_FRACTION",
    "default_every",
    "smooth",
]

GAP_WARN_FACTOR = 5.0  # a gap above this many median intervals is reported
REFINE_RATIO = 1.5  # a refined translation PSD differing by less than this factor is not tried
DEFAULT_MAX_GAP_S, DEFAULT_MAX_GAP_INTERVALS = 1.0, 20.0


@dataclass(frozen=True)
class SmoothOptions:
    """Settings of ``smooth`` (None: chosen from the data; see the module notes).

    keyframe_dt (s) or keyframe_every (poses): keyframe spacing; relative: use consecutive
    input poses as relative measurements; sigma_trans (m), sigma_rot (rad): measurement
    noise; smoothness: factor on the motion prior's information (1: as estimated);
    max_gap (s): longest gap bridged by the motion prior (default max(1 s, 20 sampling
    intervals)); resample_dt (s): output spacing (default: at the input times);
    max_iters, relative_tol: Levenberg-Marquardt limits; absolute_tol_per_pose: it also stops once
    an iteration lowers the cost by less than this per input pose (the poses then move by a few
    hundredths of their noise); refine: try the translation PSDs re-estimated with the smoothed
    rotations (see the module notes).

    A bad value raises ValueError, its message starting with the field's name.
    """

    keyframe_dt: float | None = None
    keyframe_every: int | None = None
    relative: bool = False
    sigma_trans: float | None = None
    sigma_rot: float | None = None
    smoothness: float = 1.0
    max_gap: float | None = None
    resample_dt: float | None = None
    max_iters: int = 50
    relative_tol: float = 1e-5
    absolute_tol_per_pose: float = 1e-3
    refine: bool = True

    def __post_init__(self) -> None:
        if self.keyframe_dt is not None and self.keyframe_every is not None:
            raise ValueError("give keyframe_dt or keyframe_every, not both")
        for name in ("keyframe_dt", "sigma_trans", "sigma_rot", "max_gap", "resample_dt"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number")
        if self.keyframe_every is not None and self.keyframe_every < 1:
            raise ValueError("keyframe_every must be at least 1")
        if not (np.isfinite(self.smoothness) and self.smoothness > 0):
            raise ValueError("smoothness must be a positive number")
        if self.max_iters < 1:
            raise ValueError("max_iters must be at least 1")
        for name in ("relative_tol", "absolute_tol_per_pose"):
            if not getattr(self, name) >= 0:  # NaN too
                raise ValueError(f"{name} must be a number >= 0")


@dataclass(frozen=True)
class Piece:
    """One piece between gaps: input rows [start, stop), keyframes, and the solver's result; a piece passed
    through (fewer than MIN_POSES poses) has result None and its input times and poses as keyframes."""

    start: int
    stop: int
    keyframe_times: np.ndarray
    keyframes: np.ndarray
    result: Result | None

    def to_dict(self) -> dict:
        r = self.result
        return {
            "poses": self.stop - self.start,
            "keyframes": 0 if self.result is None else int(self.keyframe_times.size),
            "initial_cost": None if r is None else r.initial_cost,
            "final_cost": None if r is None else r.final_cost,
            "iterations": 0 if r is None else r.iterations,
            "time_s": 0.0 if r is None else r.time_s,
            "termination": f"passed through (fewer than {MIN_POSES} poses)" if r is None else r.termination,
        }


@dataclass(frozen=True)
class SmoothResult:
    """What ``smooth`` returns: the smoothed trajectory and how it was made.

    Attributes:
        trajectory: the output (input times, or the resampled ones), in the input's format.
        noise: the noise levels used (with the smoothness applied).
        keyframe_spacing: median keyframe interval (s); keyframe_every: poses per keyframe
            when keyframes sit on input poses, else None.
        pieces: per piece between gaps.
        time_s: wall time of the whole call.
        notes: what was decided or reported, one line each.
    """

    trajectory: Trajectory
    noise: NoiseModel
    keyframe_spacing: float
    keyframe_every: int | None
    pieces: tuple[Piece, ...]
    time_s: float
    notes: tuple[str, ...] = field(default=())

    @property
    def num_keyframes(self) -> int:
        """Keyframes of the smoothed pieces (a piece passed through has none)."""
        return int(sum(p.keyframe_times.size for p in self.pieces if p.result is not None))

    @property
    def ok(self) -> bool:
        """Every solved piece ended finite, at a cost no higher than it started, and not stuck at its
        start with the damping at its limit; and every output pose is finite."""
        for p in self.pieces:
            r = p.result
            if r is None:
                continue
            if not np.isfinite(r.final_cost) or r.final_cost > r.initial_cost:
                return False
            if r.termination == "lambda limit" and r.final_cost == r.initial_cost and r.initial_cost > 0:
                return False
        return bool(np.isfinite(self.trajectory.poses).all())

    def to_dict(self) -> dict:
        solved = [p.result for p in self.pieces if p.result is not None]
        return {
            "poses_in": int(sum(p.stop - p.start for p in self.pieces)),
            "poses_out": len(self.trajectory),
            "pieces": [p.to_dict() for p in self.pieces],
            "keyframes": self.num_keyframes,
            "keyframe_spacing_s": self.keyframe_spacing,
            "keyframe_every": self.keyframe_every,
            "noise": self.noise.to_dict(),
            "initial_cost": float(sum(r.initial_cost for r in solved)),
            "final_cost": float(sum(r.final_cost for r in solved)),
            "iterations": int(max((r.iterations for r in solved), default=0)),
            "time_s": self.time_s,
            "ok": self.ok,
            "notes": list(self.notes),
        }


ProgressCallback = Callable[[int, int, Iteration], None]
"""Called as (piece index, number of pieces, iteration) after every solver iteration."""


def relative_times(traj: Trajectory) -> np.ndarray:
    """Seconds since the first pose (n,), exact for nanosecond stamps."""
    if traj.stamps_ns is not None:
        return (traj.stamps_ns - traj.stamps_ns[0]).astype(float) / 1e9
    return traj.timestamps - traj.timestamps[0]


def _gap_notes(traj: Trajectory, t: np.ndarray, max_gap: float) -> list[str]:
    step = np.diff(t)
    if step.size == 0:
        return []
    med = float(np.median(step))
    notes = []
    big = np.nonzero(step > GAP_WARN_FACTOR * med)[0]
    if big.size:
        worst = big[np.argmax(step[big])]
        cut = int(np.sum(step > max_gap))
        where = traj.line_of(int(worst) + 1)
        at = f"line {where}" if where else f"pose {int(worst) + 1}"
        what = (
            f"{cut} of them longer than --max-gap {max_gap:g} s: the trajectory is smoothed in {cut + 1} "
            "separate pieces"
            if cut
            else f"all bridged by the motion model (at most --max-gap {max_gap:g} s)"
        )
        notes.append(
            f"{traj.source}: {big.size} gaps longer than {GAP_WARN_FACTOR:g}x the median interval "
            f"({med:.4g} s), the longest {step[worst]:.4g} s before {at}; {what}"
        )
    return notes


KEYFRAME_FRACTION = 0.75  # default keyframe spacing: this fraction of the shortest smoothing time


def default_every(noise: NoiseModel, dt: float) -> int:
    """Poses per keyframe: 3/4 of the shortest smoothing time in sampling intervals, rounded, at least 1."""
    return max(1, int(np.round(KEYFRAME_FRACTION * float(np.min(noise.smoothing_time)) / dt)))


def smooth(
    traj: Trajectory,
    options: SmoothOptions = SmoothOptions(),
    progress: ProgressCallback | None = None,
    noise: NoiseModel | None = None,
) -> SmoothResult:
    """Smooth a trajectory (see the module notes); ``noise`` skips the estimation (and the refinement).

    Needs a piece of at least ``MIN_POSES`` poses between gaps: else InputError (``source: reason``).
    Raises KeyboardInterrupt if interrupted (nothing is returned half-done).
    """
    start = time.perf_counter()
    o = options
    if len(traj) < MIN_POSES:
        raise InputError(traj.source, None, f"{len(traj)} poses: smoothing needs at least {MIN_POSES}")
    t = relative_times(traj)
    med = float(np.median(np.diff(t)))
    max_gap = o.max_gap if o.max_gap is not None else max(DEFAULT_MAX_GAP_S, DEFAULT_MAX_GAP_INTERVALS * med)
    notes = _gap_notes(traj, t, max_gap)
    for note in notes:
        warn(note, stacklevel=2)
    slices = split_pieces(t, max_gap)
    notes += _short_pieces(traj, slices, max_gap)
    data = [(t[s], traj.poses[s]) for s in slices]
    estimated, guesses = estimate_noise(data, o.relative, o.sigma_trans, o.sigma_rot)
    refine = noise is None and not o.relative and o.refine
    if noise is None:
        noise = with_smoothness(estimated, o.smoothness)
    every = o.keyframe_every if o.keyframe_every is not None or o.keyframe_dt is not None else default_every(noise, med)

    solvable = [k for k, (tp, _) in enumerate(data) if tp.size >= MIN_POSES]
    taus = {k: keyframe_times(data[k][0], every, o.keyframe_dt) for k in solvable}
    starts = {k: _start(data[k], guesses[k], taus[k]) for k in solvable}
    del guesses  # (n, 4, 4) each: only their keyframe poses are needed from here on
    solved = {}
    for k in solvable:
        cb = None if progress is None else (lambda it, k=k: progress(k, len(slices), it))
        solved[k] = _solve(data[k], taus[k], noise, starts[k], o, cb)

    if refine:
        noise, solved, note = _refine_translation(data, taus, noise, solved, o, starts)
        if note:
            notes.append(note)

    pieces, out = _output(traj, slices, data, taus, solved, o.resample_dt)
    spacing = float(np.median(np.concatenate([np.diff(p.keyframe_times) for p in pieces if p.result is not None])))
    return SmoothResult(out, noise, spacing, every, tuple(pieces), time.perf_counter() - start, tuple(notes))


def _start(piece: tuple[np.ndarray, np.ndarray], guess: np.ndarray | None, tau: np.ndarray) -> np.ndarray:
    """The solver's start (K, 4, 4): the guess (n, 4, 4), else the piece's poses, at the keyframe times tau."""
    tp, zp = piece
    return interpolate_keyframes(tp, guess if guess is not None else zp, tau)


def _short_pieces(traj: Trajectory, slices: list[slice], max_gap: float) -> list[str]:
    """The note on pieces too short to smooth (passed through), or InputError if every piece is."""
    short = [s for s in slices if s.stop - s.start < MIN_POSES]
    if len(short) == len(slices):
        longest = max(s.stop - s.start for s in slices)
        raise InputError(
            traj.source,
            None,
            f"{len(slices)} pieces between gaps longer than {max_gap:g} s, the longest of {longest} poses: "
            f"smoothing needs a piece of at least {MIN_POSES} (raise --max-gap?)",
        )
    if not short:
        return []
    note = (
        f"{traj.source}: {len(short)} pieces of fewer than {MIN_POSES} poses between gaps "
        f"({sum(s.stop - s.start for s in short)} poses) are written unchanged"
    )
    warn(note, stacklevel=3)
    return [note]


def _output(traj: Trajectory, slices, data, taus, solved, resample_dt: float | None) -> tuple[list, Trajectory]:
    """(the pieces, the output trajectory) at the input's times or every ``resample_dt`` seconds; pieces
    that were not smoothed (too short) pass through."""
    pieces, out_t, out_poses = [], [], []
    for k, (s, (tp, zp)) in enumerate(zip(slices, data)):
        tq = _output_times(tp, resample_dt)
        out_t.append(tq)
        if k not in solved:
            pieces.append(Piece(s.start, s.stop, tp.copy(), zp.copy(), None))
            out_poses.append(zp if tq is tp or tp.size < 2 else interpolate_keyframes(tp, zp, tq))
            continue
        result = solved[k][0]
        pieces.append(Piece(s.start, s.stop, taus[k], result.poses, result))
        out_poses.append(interpolate_keyframes(taus[k], result.poses, tq))
    poses_out = out_poses[0] if len(out_poses) == 1 else np.concatenate(out_poses)
    out = traj.with_poses(poses_out) if resample_dt is None else _resampled(traj, np.concatenate(out_t), poses_out)
    return pieces, out


def _solve(piece, tau, noise: NoiseModel, init: np.ndarray, o: SmoothOptions, progress=None):
    """(Result, LevenbergMarquardt) of one piece from keyframe poses ``init``; KeyboardInterrupt if interrupted."""
    tp, zp = piece
    params = LMParams(
        max_iters=o.max_iters, relative_tol=o.relative_tol, absolute_tol=o.absolute_tol_per_pose * tp.size
    )
    lm = LevenbergMarquardt(
        build_factors(tp, zp, tau, noise), init, fixed=(0,) if o.relative else (), params=params, chart="right"
    )
    result = lm.run(progress)
    if result.termination == "interrupted":
        raise KeyboardInterrupt
    return result, lm


def _linear_risk(lm: LevenbergMarquardt, poses: np.ndarray, seed: int, step: bool = True) -> tuple[float, np.ndarray]:
    """(SURE, poses after one Gauss-Newton step) of the problem in ``lm`` linearised at ``poses``.
    SURE in whitened measurement units, ``|r + H d|^2 - N + 2 tr(S)``: ``r + H d`` the measurement
    residuals the step ``d`` predicts (``d = 0`` without ``step``, at a solution), ``S`` the hat
    matrix (measurements -> fitted measurements) with its trace estimated by one Rademacher probe
    ``p`` as ``p^T S p``."""
    lins = lm.linearize(poses)
    measurements = lins[0]
    r = measurements.residual
    moved, predicted = poses, r
    if step:
        delta = lm.step()
        if delta is None:
            return float("inf"), poses
        moved, predicted = lm.retract(poses, delta), r + lm.jacobian_times(measurements, delta)
    probe = np.random.default_rng(seed).choice([-1.0, 1.0], size=r.shape)
    probed = lm.step([probe] + [np.zeros_like(lin.residual) for lin in lins[1:]])
    if probed is None:
        return float("inf"), poses
    return float(np.sum(predicted**2) - r.size + 2.0 * np.sum(probe * lm.jacobian_times(measurements, probed))), moved


def _refine_translation(data, taus, noise: NoiseModel, solved: dict, o: SmoothOptions, starts: dict):
    """Re-estimate the translation PSDs with the body frame of the smoothed rotations, and keep each
    axis's new value where the smoother's own risk estimate (SURE) says it does better.  A kept
    value changes the problem: the results then report its cost at the solver's start (``starts``)
    and at the new poses, so that the two costs are of one problem."""
    keys = sorted(solved)
    rotations = [interpolate_keyframes(taus[k], solved[k][0].poses, data[k][0])[:, :3, :3] for k in keys]
    q_new = translation_psd([data[k] for k in keys], rotations, noise.sigma_trans) / o.smoothness
    ratio = q_new / noise.q_psd[:3]
    order = [int(a) for a in np.argsort(-np.abs(np.log(ratio))) if abs(np.log(ratio[a])) > np.log(REFINE_RATIO)]
    if not order:
        return noise, solved, None
    work = {k: solved[k][0].poses for k in keys}
    best = sum(_linear_risk(solved[k][1], work[k], seed=k, step=False)[0] for k in keys)
    changed = []
    for axis in order:
        q = noise.q_psd.copy()
        q[axis] = q_new[axis]
        q[:3] = np.maximum(q[:3], Q_RATIO_FLOOR * q[:3].max())
        trial_noise = replace(noise, q_psd=q)
        risk, trial = 0.0, {}
        for k in keys:
            tic = time.perf_counter()
            result, lm = solved[k]
            lm.set_factors(1, build_factors(*data[k], taus[k], trial_noise)[1])  # the motion prior, reweighted
            r_k, moved = _linear_risk(lm, work[k], seed=k)
            risk += r_k
            trial[k] = (moved, lm.cost(moved), lm.cost(starts[k]), time.perf_counter() - tic)
        if risk < best:
            changed.append(f"{'xyz'[axis]} {noise.q_psd[axis]:.3g} -> {q[axis]:.3g}")
            best, noise = risk, trial_noise
            for k in keys:
                moved, cost, cost0, spent = trial[k]
                result, lm = solved[k]
                work[k] = moved
                solved[k] = (
                    replace(
                        result,
                        poses=moved,
                        initial_cost=cost0,
                        final_cost=cost,
                        iterations=result.iterations + 1,
                        time_s=result.time_s + spent,
                    ),
                    lm,
                )
    for k in keys:  # the solver holds the weights kept
        solved[k][1].set_factors(1, build_factors(*data[k], taus[k], noise)[1])
    if not changed:
        return noise, solved, None
    return (
        noise,
        solved,
        (
            "motion prior refined with the smoothed rotations (lower estimated risk): translation "
            "PSD " + ", ".join(changed)
        ),
    )


def _output_times(tp: np.ndarray, resample_dt: float | None) -> np.ndarray:
    if resample_dt is None:
        return tp
    k = int(np.floor((tp[-1] - tp[0]) / resample_dt + 1e-9))
    return tp[0] + resample_dt * np.arange(k + 1)


def _resampled(traj: Trajectory, rel: np.ndarray, poses: np.ndarray) -> Trajectory:
    """The output trajectory at new times ``rel`` (seconds since the input's first pose)."""
    if traj.stamps_ns is not None:
        ns = traj.stamps_ns[0] + np.round(rel * 1e9).astype(np.int64)
        seconds = (ns // 1_000_000_000).astype(float) + (ns % 1_000_000_000) / 1e9
        return traj.resampled(seconds, poses, ns)
    return traj.resampled(traj.timestamps[0] + rel, poses)
