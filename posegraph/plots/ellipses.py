"""Translation uncertainty in the top view: n-sigma ellipses of a thinned subset of poses.

The input is each pose's position covariance in the world frame, (n, d, d)
(``posegraph.uncertainty.position_covariances`` makes it from pose covariances
in any chart); the top view draws its (x, y) block: the ellipse
``{p : (p - t)^T Sigma_xy^-1 (p - t) = sigma^2}`` around each position ``t``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .figure import positions

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.collections import EllipseCollection

__all__ = ["thinned", "ellipse_axes", "draw_translation_ellipses"]


def thinned(n: int, count: int) -> np.ndarray:
    """At most ``count`` indices spread evenly over 0 .. n-1 (the first and last included), ascending."""
    if n <= 0 or count <= 0:
        return np.zeros(0, dtype=np.intp)
    if n <= count:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, count)).astype(np.intp))


def ellipse_axes(cov_xy: np.ndarray, sigma: float = 2.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(width, height, angle in degrees) of the ``sigma`` ellipses of 2x2 covariances (n, 2, 2):
    full axis lengths ``2 sigma sqrt(eigenvalue)``, the width along the larger eigenvector."""
    sym = 0.5 * (cov_xy + np.swapaxes(cov_xy, -1, -2))
    values, vectors = np.linalg.eigh(sym)  # ascending
    values = np.maximum(values, 0.0)
    major = vectors[..., :, 1]
    angle = np.degrees(np.arctan2(major[..., 1], major[..., 0]))
    return 2 * sigma * np.sqrt(values[..., 1]), 2 * sigma * np.sqrt(values[..., 0]), angle


def draw_translation_ellipses(
    ax: Axes,
    poses: np.ndarray,
    position_cov: np.ndarray,
    sigma: float = 2.0,
    count: int = 60,
    color: str = "tab:purple",
    label: str | None = None,
) -> EllipseCollection | None:
    """Draw the ``sigma`` (default 2-sigma) (x, y) ellipses of at most ``count`` poses, spread evenly along
    the vertex order, into a top-view Axes (data coordinates).  ``poses``: (n, d+1, d+1); ``position_cov``:
    (n, d, d) world-frame position covariances.  Poses with zero covariance (the gauge) or non-finite
    ones are skipped.  Returns the ``EllipseCollection`` added, or None when there was nothing to draw."""
    from matplotlib.collections import EllipseCollection

    poses, cov = np.asarray(poses, dtype=float), np.asarray(position_cov, dtype=float)
    if cov.shape[0] != poses.shape[0]:
        raise ValueError(f"position_cov must have one matrix per pose ({poses.shape[0]}), got {cov.shape[0]}")
    cov_xy = cov[:, :2, :2]
    drawable = np.flatnonzero(np.isfinite(cov_xy).all(axis=(1, 2)) & (np.abs(cov_xy).max(axis=(1, 2)) > 0))
    chosen = drawable[thinned(drawable.size, count)]
    if chosen.size == 0:
        return None
    width, height, angle = ellipse_axes(cov_xy[chosen], sigma)
    default = f"{sigma:g}-sigma (x, y), {chosen.size} of {poses.shape[0]} poses"
    ellipses = EllipseCollection(
        width,
        height,
        angle,
        units="xy",
        offsets=positions(poses[chosen])[:, :2],
        offset_transform=ax.transData,
        facecolors="none",
        edgecolors=color,
        linewidths=0.8,
    )
    ax.add_collection(ellipses)
    # the legend has no handler for an EllipseCollection: an open circle of the same colour stands for it
    ax.plot([], [], ls="none", marker="o", mfc="none", mec=color, label=default if label is None else label)
    return ellipses
