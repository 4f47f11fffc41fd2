"""The plane a trajectory is drawn in: x-y, x-z or y-z, or the one its positions spread most in.

``auto`` picks the two axes of the largest extents (max - min) of the positions given, in axis order
(a KITTI camera path, x right, y down, z forward, gets x-z: x across, z up the page).
"""

from __future__ import annotations

import numpy as np

from .gaps import broken

__all__ = ["PLOT_MODES", "PLANES", "choose_plane", "draw_in_plane", "label_plane"]

PLOT_MODES = ("auto", "xy", "xz", "yz")
PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def choose_plane(points: np.ndarray, mode: str = "auto") -> str:
    """The plane ('xy', 'xz' or 'yz') of ``mode`` for positions (n, 3): itself unless 'auto', then the two
    axes of the largest extents (ties to the lower axis; 'xy' without points)."""
    if mode not in PLOT_MODES:
        raise ValueError(f"mode {mode!r} is unknown: expected one of {', '.join(PLOT_MODES)}")
    if mode != "auto":
        return mode
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    p = p[np.isfinite(p).all(axis=1)]
    if p.shape[0] == 0:
        return "xy"
    two = np.sort(np.argsort(-np.ptp(p, axis=0), kind="stable")[:2])
    return "xyz"[two[0]] + "xyz"[two[1]]


def draw_in_plane(ax, times: np.ndarray, poses: np.ndarray, plane: str, **style) -> None:
    """Positions of poses (n, 4, 4) in ``plane`` on ``ax``, the line broken at the gaps of ``times`` (n,);
    ``style``: passed to ``ax.plot``."""
    i, j = PLANES[plane]
    _, p = broken(times, np.asarray(poses)[:, :3, 3])
    ax.plot(p[:, i], p[:, j], **style)


def label_plane(ax, plane: str) -> None:
    """Axis labels, equal scale and the title of a plane view."""
    a, b = plane
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"trajectories ({a}, {b})")
    ax.set_xlabel(f"{a} [m]")
    ax.set_ylabel(f"{b} [m]")
    ax.grid(alpha=0.3)
