"""Trajectory smoothing on keyframes: interpolation factors, a constant-velocity prior, the document solver.

``smooth(trajectory, SmoothOptions(...)) -> SmoothResult``; see ``smoother``
for the pipeline, ``model`` for the factors and ``noise`` for how the noise
levels are estimated from the data.

``MIN_POSES`` (8): the fewest poses of a piece between gaps that is smoothed;
shorter pieces pass through unchanged, and a trajectory without such a piece
is refused (``InputError``, ``file: reason``).
"""

from .model import interpolate_keyframes, keyframe_times, segments, split_pieces
from .noise import MIN_POSES, NoiseModel, estimate_noise, with_smoothness
from .smoother import Piece, SmoothOptions, SmoothResult, relative_times, smooth

__all__ = [
    "MIN_POSES",
    "smooth",
    "SmoothOptions",
    "SmoothResult",
    "Piece",
    "NoiseModel",
    "estimate_noise",
    "with_smoothness",
    "interpolate_keyframes",
    "keyframe_times",
    "segments",
    "split_pieces",
    "relative_times",
]
