"""What every figure shares: an Agg canvas without pyplot, equal 3D axes, the PNG written atomically."""

from __future__ import annotations

import os

import numpy as np

from ..io.atomic import atomic_path

__all__ = ["figure", "save", "positions", "equal_3d"]


def figure(**kwargs):
    """A figure on its own Agg canvas: no pyplot, so the caller's matplotlib backend is untouched."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)

    fig = Figure(**kwargs)
    FigureCanvasAgg(fig)
    return fig


def save(fig, path: str | os.PathLike, title: str) -> None:
    """Title, layout, and the PNG written atomically."""
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")


def positions(poses: np.ndarray) -> np.ndarray:
    """(n, 3) positions of poses (n, d+1, d+1); 2D poses at z = 0."""
    d = poses.shape[-1] - 1
    p = poses[:, :d, d]
    return p if d == 3 else np.concatenate([p, np.zeros((p.shape[0], 1))], axis=1)


def equal_3d(ax, points: np.ndarray) -> None:
    """Equal scale on the three axes of a 3D axes, around points (n, 3)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * max(float(np.max(hi - lo)), 1e-9)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
