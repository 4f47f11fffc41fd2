"""Trajectory smoothing on keyframes: interpolation factors, a constant-velocity prior, the document solver.

``smooth(trajectory, SmoothOptions(...)) -> SmoothResult``; see ``smoother``
for the pipeline, ``model`` for the factors and ``noise`` for how the noise
levels are estimated from the data.
"""

from .model import interpolate_keyframes, keyframe_times, segments, split_pieces
from .noise import NoiseModel, estimate_noise, with_smoothness
from .smoother import Piece, SmoothOptions, SmoothResult, relative_times, smooth

__all__ = [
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
