"""Converting a trajectory from one file format to another without smoothing, and saying what the target
cannot hold.

``convert`` writes the trajectory's poses as they are (``posegraph.io.trajectory_write``): every number
whose text the source had is written as that text where the target has a place for it (TUM <-> EuRoC:
digit for digit, the times as exact decimals of the nanoseconds and back; to and from KITTI the
translation's text, the rotation rounded once between a quaternion and a matrix); every other number as
``repr`` (reads back to the same double).  A 2D g2o file's poses are SE(3) in the plane (z = 0, the
rotation about z by theta).  g2o output is ``VERTEX_SE3:QUAT`` lines numbered 0, 1, ... (no edges); the
same format in and out gives the file as read (g2o: its edges and every other line, 2D or 3D).

What the target cannot hold is dropped and named in ``Converted.notes``, one line each: the times of
a format that has them when the target (KITTI, g2o) has none and no timestamps file is asked for;
EuRoC's columns after the quaternion (velocity, biases); a g2o file's edges and other lines, and its
vertex ids when they are not 0, 1, ...; comment lines (they belong to their format); times with digits
beyond the nanosecond going to EuRoC (rounded).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputWarning
from ..trajectory.model import Trajectory
from .formats import FORMATS, TIMED_FORMATS, TITLES
from .trajectory_write import format_timestamps, format_trajectory

__all__ = ["Converted", "convert", "losses"]

_EUROC_GT_COLUMNS = 9  # EuRoC ground truth: velocity, gyroscope bias, accelerometer bias (3 each)


@dataclass(frozen=True)
class Converted:
    """A converted trajectory: ``text`` (the file), ``timestamps`` (the times file's text, one time in
    seconds a line, or None), ``notes`` (one line per kind of thing the target could not hold)."""

    text: str
    timestamps: str | None
    notes: tuple[str, ...]


def convert(
    traj: Trajectory, out_format: str, *, timestamps: bool = False, time_text: Sequence[str] | None = None
) -> Converted:
    """``traj`` in ``out_format`` (one of FORMATS), nothing smoothed; see the module notes.

    ``timestamps``: also give the times as a timestamps file (for KITTI and g2o, which hold none);
    ``time_text``: the lines of the timestamps file the times were read from (``read_timestamps``), so that
    they are written as that text.  Raises ValueError (the parameter first) for an unknown format or a
    time that EuRoC's int64 nanoseconds cannot hold.
    """
    if out_format not in FORMATS:
        raise ValueError(f"out_format must be one of {', '.join(FORMATS)}, not {out_format!r}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InputWarning)
        text = format_trajectory(traj, out_format, time_text=time_text)
    written = [str(w.message) for w in caught if issubclass(w.category, InputWarning)]
    for w in caught:
        if not issubclass(w.category, InputWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    times = format_timestamps(traj, time_text) if timestamps else None
    return Converted(text, times, tuple(losses(traj, out_format, timestamps=timestamps)) + tuple(written))


def losses(traj: Trajectory, out_format: str, *, timestamps: bool = False) -> list[str]:
    """What ``out_format`` cannot hold of ``traj`` (and so drops), one line each; [] for nothing."""
    if out_format == traj.format:
        return []
    target = TITLES[out_format]
    notes = []
    if traj.timed and traj.format in TIMED_FORMATS and out_format not in TIMED_FORMATS and not timestamps:
        notes.append(
            f"{target} holds no timestamps: {len(traj):,} time{'s' if len(traj) > 1 else ''} dropped "
            "(give --out-timestamps FILE to keep them)"
        )
    if traj.columns is not None and traj.columns.size:
        c = traj.columns.shape[1]
        what = f"{c} columns after the quaternion"
        if c == _EUROC_GT_COLUMNS:
            what = "velocity and bias columns (v, bw, ba)"
        notes.append(f"EuRoC's {what} are not in {target}: dropped")
    graph = traj.graph
    if graph is not None:
        notes += _g2o_losses(graph, target)
    comments = _comments(traj)
    if comments:
        notes.append(f"{comments:,} comment line{'s' if comments > 1 else ''} not carried to {target}: dropped")
    return notes


def _g2o_losses(graph, target: str) -> list[str]:
    """A g2o graph's edges, other lines and ids, which a trajectory file has no place for."""
    notes = []
    if graph.num_edges:
        edges = f"{graph.num_edges:,} edge{'s' if graph.num_edges > 1 else ''}"
        notes.append(f"g2o edges are not in {target}: {edges} dropped")
    other = sum(1 for _, text in graph.extra if text.strip())
    if other:
        notes.append(f"{other:,} other g2o line{'s' if other > 1 else ''} (FIX, comments, other tags) dropped")
    ids = np.asarray(graph.ids)
    if not np.array_equal(ids, np.arange(ids.size)):
        shown = f"{ids[0]} .. {ids[-1]}" if ids.size > 1 else f"{ids[0]}"
        notes.append(f"g2o vertex ids ({shown}) are not in {target}: dropped, the poses kept in the file's order")
    return notes


def _comments(traj: Trajectory) -> int:
    """The comment lines of a TUM, KITTI or EuRoC file (an EuRoC header naming its columns not counted)."""
    lines = [text.strip() for _, text in traj.extra]
    count = sum(1 for text in lines if text.startswith("#"))
    if traj.format == "euroc" and lines and any(text.startswith("#") and text.count(",") >= 7 for text in lines):
        count -= 1
    return count
