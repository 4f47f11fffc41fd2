"""Pictures of a smoothing run (matplotlib on its own Agg canvas, PNG, written atomically).

Top view (x, y) and 3D view of the input, the smoothed output and, when given,
the ground truth; below, the error over time: each trajectory's APE
translation and rotation against the truth, or without a truth how far
smoothing moved each pose.
"""

from __future__ import annotations

import os

import numpy as np

from ..lie import so3
from .figure import equal_3d, figure, save

__all__ = ["plot_smoothing"]

_COLOURS = {"input": "tab:red", "smoothed": "tab:blue", "ground truth": "0.25"}


def plot_smoothing(
    path: str | os.PathLike,
    inp: tuple[np.ndarray, np.ndarray],
    out: tuple[np.ndarray, np.ndarray],
    gt: tuple[np.ndarray, np.ndarray] | None = None,
    errors: dict | None = None,
    title: str = "",
) -> None:
    """One PNG: trajectories (top and 3D views) and error over time.

    ``inp``, ``out``, ``gt``: (times (n,) s, poses (n, 4, 4)), the truth already aligned
    to the estimate's frame or the estimates aligned to it (the caller's choice);
    ``errors``: {'input': Errors, 'smoothed': Errors} from ``posegraph.trajectory.metrics.evaluate``.
    """
    fig = figure(figsize=(15, 9), dpi=100)
    tracks = [("input", inp), ("smoothed", out)] + ([("ground truth", gt)] if gt is not None else [])
    ax = fig.add_subplot(2, 2, 1)
    for label, (_, poses) in tracks:
        p = poses[:, :3, 3]
        ax.plot(
            p[:, 0],
            p[:, 1],
            color=_COLOURS[label],
            lw=0.6 if label == "input" else 0.9,
            alpha=0.6 if label == "input" else 0.9,
            label=label,
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("top view (x, y)")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax3 = fig.add_subplot(2, 2, 2, projection="3d")
    for label, (_, poses) in tracks:
        ax3.plot(*poses[:, :3, 3].T, color=_COLOURS[label], lw=0.6 if label == "input" else 0.9, label=label)
    equal_3d(ax3, np.concatenate([poses[:, :3, 3] for _, (_, poses) in tracks]))
    ax3.set_title("3D view")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    axt, axr = fig.add_subplot(2, 2, 3), fig.add_subplot(2, 2, 4)
    t0 = inp[0][0]
    if errors:
        for label, e in errors.items():
            axt.plot(
                e.times - t0,
                100 * e.ape_trans_each,
                color=_COLOURS[label],
                lw=0.6,
                label=f"{label}: RMSE {100 * e.ape_trans.rmse:.3g} cm",
            )
            axr.plot(
                e.times - t0,
                e.ape_rot_each,
                color=_COLOURS[label],
                lw=0.6,
                label=f"{label}: RMSE {e.ape_rot.rmse:.3g} deg",
            )
        axt.set_title("APE translation")
        axr.set_title("APE rotation")
        axt.set_ylabel("error [cm]")
        axr.set_ylabel("error [deg]")
    else:
        t_in, p_in = inp
        t_out, p_out = out
        same = t_in.shape == t_out.shape and np.array_equal(t_in, t_out)
        if same:
            moved = 100 * np.linalg.norm(p_out[:, :3, 3] - p_in[:, :3, 3], axis=1)
            turned = np.degrees(np.linalg.norm(so3.log(np.swapaxes(p_in[:, :3, :3], 1, 2) @ p_out[:, :3, :3]), axis=1))
            axt.plot(t_in - t0, moved, color=_COLOURS["smoothed"], lw=0.6, label="smoothed - input")
            axr.plot(t_in - t0, turned, color=_COLOURS["smoothed"], lw=0.6, label="smoothed - input")
        axt.set_title("correction (translation)")
        axr.set_title("correction (rotation)")
        axt.set_ylabel("distance [cm]")
        axr.set_ylabel("angle [deg]")
    for a in (axt, axr):
        a.set_xlabel("time [s]")
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="upper right", fontsize=8)
    save(fig, path, title)
