"""The smoothing model: pieces, keyframes, and the factor sets tying them to the input.

Keyframe states ``T_j`` (``T_world_body``) at times ``tau_j``, increasing.  An
input time ``t`` lies in segment ``j`` (``tau_j <= t <= tau_{j+1}``) at
``alpha = (t - tau_j) / (tau_{j+1} - tau_j)``, and the trajectory there is
``T(t) = (T_{j+1} T_j^-1)^alpha T_j`` (``se3.interpolate``), the geodesic the
interpolation factors use, so that the smoothed trajectory at any time is
read off the keyframes the same way.

Factors (all batched, see ``factors``):

- each input pose ``Z_i`` measures ``T(t_i)``: ``InterpolationFactors`` on its
  segment's two keyframes, information ``diag(1/sigma_trans^2 1, 1/sigma_rot^2 1)``;
- or, with ``relative``, each pair of consecutive input poses measures
  ``T(t_i)^-1 T(t_{i+1})``: ``InterpolatedBetweenFactors``, the first keyframe held
  fixed at the first input pose (the gauge);
- the constant-velocity prior ``ConstantVelocityFactors`` on every three
  consecutive keyframes, information from the body-acceleration PSD
  (``factors.motion.motion_sqrt_information``).
"""

from __future__ import annotations

import itertools

import numpy as np

from factors import InterpolatedBetweenFactors, InterpolationFactors
from factors.base import FactorSet
from factors.motion import ConstantVelocityFactors, motion_sqrt_information
from posegraph.lie import se3

from .noise import NoiseModel

__all__ = ["MIN_KEYFRAMES", "split_pieces", "keyframe_times", "segments", "interpolate_keyframes", "build_factors"]

MIN_KEYFRAMES = 3
CHUNK = 32768  # poses interpolated at a time: temporaries of a few MB instead of the whole trajectory's


def split_pieces(t: np.ndarray, max_gap: float) -> list[slice]:
    """Index ranges of the pieces left after cutting at every gap longer than ``max_gap`` seconds."""
    cuts = np.nonzero(np.diff(t) > max_gap)[0] + 1
    bounds = np.concatenate([[0], cuts, [t.size]])
    return [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds)]


def keyframe_times(t: np.ndarray, every: int | None = None, spacing: float | None = None) -> np.ndarray:
    """Keyframe times (K,) over a piece's input times t (n >= 2,): every ``every``-th input time
    (and the last), or uniform at about ``spacing`` seconds from the first time to the last; at
    least three (first, middle, last)."""
    n = t.size
    if spacing is not None:
        k = max(MIN_KEYFRAMES, int(np.ceil((t[-1] - t[0]) / spacing - 1e-9)) + 1)
        tau = np.linspace(t[0], t[-1], k)
        tau[-1] = t[-1]
        return tau
    every = max(1, int(every or 1))
    idx = np.arange(0, n, every)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    if idx.size < MIN_KEYFRAMES:
        idx = np.unique([0, (n - 1) // 2, n - 1]) if n >= 3 else np.arange(n)
    tau = t[idx]
    if tau.size < MIN_KEYFRAMES:  # two input poses: a keyframe half-way
        tau = np.array([t[0], 0.5 * (t[0] + t[-1]), t[-1]])
    return tau


def segments(tau: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(segment j (m,), alpha (m,)) of times t within keyframe times tau (clamped to the ends)."""
    j = np.clip(np.searchsorted(tau, t, side="right") - 1, 0, tau.size - 2)
    alpha = (t - tau[j]) / (tau[j + 1] - tau[j])
    return j, alpha


def interpolate_keyframes(tau: np.ndarray, keyframes: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Poses (m, 4, 4) at times t: ``(T_{j+1} T_j^-1)^alpha T_j`` on each time's segment, computed
    ``CHUNK`` times at a time (each pose depends on its own time only)."""
    j, alpha = segments(tau, t)
    if alpha.ndim != 1 or alpha.size <= CHUNK:
        return se3.interpolate(keyframes[j], keyframes[j + 1], alpha)
    out = np.empty((alpha.size, 4, 4))
    for lo in range(0, alpha.size, CHUNK):
        jc = j[lo : lo + CHUNK]
        out[lo : lo + CHUNK] = se3.interpolate(keyframes[jc], keyframes[jc + 1], alpha[lo : lo + CHUNK])
    return out


def _diagonal(values: np.ndarray, m: int) -> np.ndarray:
    return np.broadcast_to(np.diag(values), (m, 6, 6))


def build_factors(t: np.ndarray, poses: np.ndarray, tau: np.ndarray, noise: NoiseModel) -> list[FactorSet]:
    """The factor sets of one piece: measurements of the input poses (n, 4, 4) at times t (n,),
    and the motion prior on keyframes at tau (K,)."""
    j, alpha = segments(tau, t)
    r = np.array([1.0 / noise.sigma_trans] * 3 + [1.0 / noise.sigma_rot] * 3)
    if noise.relative:
        measured = se3.inverse(poses[:-1]) @ poses[1:]
        data = InterpolatedBetweenFactors(
            a1=j[:-1],
            a2=j[:-1] + 1,
            alpha_a=alpha[:-1],
            b1=j[1:],
            b2=j[1:] + 1,
            alpha_b=alpha[1:],
            measured=measured,
            sqrt_information=_diagonal(r, measured.shape[0]),
        )
    else:
        data = InterpolationFactors(
            i1=j, i2=j + 1, alpha=alpha, measured=poses, sqrt_information=_diagonal(r, poses.shape[0])
        )
    k = np.arange(1, tau.size - 1)
    dt1, dt2 = tau[k] - tau[k - 1], tau[k + 1] - tau[k]
    motion = ConstantVelocityFactors(
        i0=k - 1, i1=k, i2=k + 1, dt1=dt1, dt2=dt2, sqrt_information=motion_sqrt_information(noise.q_psd, dt1, dt2)
    )
    return [data, motion]
