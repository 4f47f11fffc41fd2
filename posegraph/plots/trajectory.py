"""Pictures of a smoothing run (matplotlib on its own Agg canvas, PNG, written atomically).

A plane view (``posegraph.plots.planes``: x-y, x-z, y-z or auto) and a 3D view of the input, the
smoothed output and, when given, the ground truth; below, the error over time: each trajectory's APE
translation and rotation against the truth, or without a truth how far smoothing moved each pose.
Every line is broken at the gaps of its times (``posegraph.plots.gaps``).
"""

from __future__ import annotations

import os

import numpy as np

from ..lie import so3
from .figure import equal_3d, figure, save
from .gaps import broken
from .planes import choose_plane, draw_in_plane, label_plane

__all__ = ["plot_smoothing"]

_COLOURS = {"input": "tab:red", "smoothed": "tab:blue", "ground truth": "0.25"}


def _style(label: str) -> dict:
    thin = label == "input"
    return {"color": _COLOURS[label], "lw": 0.6 if thin else 0.9, "alpha": 0.6 if thin else 0.9, "label": label}


def plot_smoothing(
    path: str | os.PathLike,
    inp: tuple[np.ndarray, np.ndarray],
    out: tuple[np.ndarray, np.ndarray],
    gt: tuple[np.ndarray, np.ndarray] | None = None,
    errors: dict | None = None,
    title: str = "",
    plane: str = "auto",
) -> None:
    """One PNG: trajectories (plane and 3D views) and error over time.

    ``inp``, ``out``, ``gt``: (times (n,) s, poses (n, 4, 4)), the truth already aligned
    to the estimate's frame or the estimates aligned to it (the caller's choice);
    ``errors``: {'input': Errors, 'smoothed': Errors} from ``posegraph.trajectory.metrics.evaluate``;
    ``plane``: 'xy', 'xz', 'yz' or 'auto' (the two largest extents of the truth, else of the input).
    """
    fig = figure(figsize=(15, 9), dpi=100)
    tracks = [("input", inp), ("smoothed", out)] + ([("ground truth", gt)] if gt is not None else [])
    name = choose_plane((gt if gt is not None else inp)[1][:, :3, 3], plane)
    ax = fig.add_subplot(2, 2, 1)
    for label, (times, poses) in tracks:
        draw_in_plane(ax, times, poses, name, **_style(label))
    label_plane(ax, name)
    ax.legend(loc="best", fontsize=8)
    ax3 = fig.add_subplot(2, 2, 2, projection="3d")
    for label, (times, poses) in tracks:
        _, p = broken(times, poses[:, :3, 3])
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], **_style(label))
    equal_3d(ax3, np.concatenate([poses[:, :3, 3] for _, (_, poses) in tracks]))
    ax3.set_title("3D view")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    axt, axr = fig.add_subplot(2, 2, 3), fig.add_subplot(2, 2, 4)
    if errors:
        _draw_errors(axt, axr, errors, inp[0][0])
    else:
        _draw_corrections(axt, axr, inp, out)
    for a in (axt, axr):
        a.set_xlabel("time [s]")
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="upper right", fontsize=8)
    save(fig, path, title)


def _draw_errors(axt, axr, errors: dict, t0: float) -> None:
    """APE translation (cm) and rotation (deg) of each trajectory over time."""
    for label, e in errors.items():
        t, trans, rot = broken(e.times - t0, 100 * e.ape_trans_each, e.ape_rot_each)
        colour = _COLOURS[label]
        axt.plot(t, trans, color=colour, lw=0.6, label=f"{label}: RMSE {100 * e.ape_trans.rmse:.3g} cm")
        axr.plot(t, rot, color=colour, lw=0.6, label=f"{label}: RMSE {e.ape_rot.rmse:.3g} deg")
    axt.set_title("APE translation")
    axr.set_title("APE rotation")
    axt.set_ylabel("error [cm]")
    axr.set_ylabel("error [deg]")


def _draw_corrections(axt, axr, inp: tuple[np.ndarray, np.ndarray], out: tuple[np.ndarray, np.ndarray]) -> None:
    """How far smoothing moved (cm) and turned (deg) each pose, when the output is at the input's times."""
    t_in, p_in = inp
    t_out, p_out = out
    if t_in.shape == t_out.shape and np.array_equal(t_in, t_out):
        moved = 100 * np.linalg.norm(p_out[:, :3, 3] - p_in[:, :3, 3], axis=1)
        turned = np.degrees(np.linalg.norm(so3.log(np.swapaxes(p_in[:, :3, :3], 1, 2) @ p_out[:, :3, :3]), axis=1))
        t, moved, turned = broken(t_in - t_in[0], moved, turned)
        axt.plot(t, moved, color=_COLOURS["smoothed"], lw=0.6, label="smoothed - input")
        axr.plot(t, turned, color=_COLOURS["smoothed"], lw=0.6, label="smoothed - input")
    axt.set_title("correction (translation)")
    axr.set_title("correction (rotation)")
    axt.set_ylabel("distance [cm]")
    axr.set_ylabel("angle [deg]")
