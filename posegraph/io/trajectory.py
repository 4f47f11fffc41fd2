"""Pose trajectories in and out: TUM, KITTI, EuRoC ground-truth CSV and g2o vertices, without loss.

Formats (poses are ``T_world_body``):

=======  ==========================================================  ===========================
format   a data line                                                 time
=======  ==========================================================  ===========================
tum      ``t tx ty tz qx qy qz qw`` (blank separated)                 seconds, first field
kitti    ``r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz`` (3x4 rows)  a side file (one number a
                                                                     line, seconds), or the index
euroc    ``t_ns, px, py, pz, qw, qx, qy, qz[, more columns]``         integer nanoseconds
g2o      ``VERTEX_SE3:QUAT id x y z qx qy qz qw``, ``VERTEX3``, or     a side file, or the index
         2D ``VERTEX_SE2 id x y theta`` (read with posegraph.io.g2o;
         edges and other lines kept)
=======  ==========================================================  ===========================

Without a side file, KITTI and g2o poses get the times ``i / rate`` (``rate``
10 Hz by default, KITTI's), and ``Trajectory.timed`` is False.  The poses of a
2D g2o file are SE(3) in the plane: ``z = 0``, the rotation about z by theta
(``Trajectory.graph`` keeps the 2D graph, which a g2o writer gets them back into).

This module reads; ``posegraph.io.trajectory_write`` writes (its functions are
re-exported here): every line the writer does not change is written back byte for
byte, and a changed or converted line keeps every number's text that still reads
as the trajectory holds it; see its notes.  EuRoC columns after the quaternion
(velocity, biases) are kept as numbers.  CRLF and CR line ends, tabs, a UTF-8
byte-order mark and gzip are read.

Every malformed line raises :class:`posegraph.errors.InputError` naming the
file, the line and the reason: a wrong field count, a field that is not a
number or not finite, an EuRoC timestamp that is not an integer (digits, no
decimal point or exponent, within int64), a quaternion far from unit norm
(more than ``QUAT_MAX`` off; nearer ones are normalised, with a warning past
``QUAT_WARN``), a KITTI rotation that is not a rotation (far from
orthonormal or a reflection; nearer ones are projected onto SO(3), with a
warning past ``ROT_WARN``), a timestamp earlier than the one before it, a
duplicate timestamp (both line numbers; unless ``duplicates="merge"``
averages the poses of one time or ``"drop-later"`` keeps the first), a side
file whose count of times differs from the count of poses.  A line of
another format's shape says which format it looks like (comma-separated in
a TUM or KITTI file: EuRoC CSV; 12 fields in a TUM file: KITTI; 8 in a
KITTI file: TUM; blank-separated in an EuRoC file; a g2o tag; a header
without ``#``; a time in seconds in an EuRoC file).

Numbers are parsed in bulk (``numpy.loadtxt`` per file); the line at fault is
looked for only on the error path.  EuRoC times stay int64 nanoseconds
throughout.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from ..errors import InputError, InputWarning, warn
from ..lie import rotations as rot
from ..trajectory.model import SourceLines, Trajectory
from .formats import FORMATS, TIMED_FORMATS, format_from_name
from .pose_fields import int64s, matrix_rotations, quaternion_rotations
from .text import Source, line_starts, load_text, split_lines
from .trajectory_write import (
    EUROC_HEADER,
    encode_text,
    encode_trajectory,
    format_timestamps,
    format_trajectory,
    write_trajectory,
)

__all__ = [
    "Trajectory",
    "FORMATS",
    "TIMED_FORMATS",
    "DUPLICATES",
    "read_trajectory",
    "parse_trajectory",
    "read_timestamps",
    "Times",
    "detect_format",
    "format_trajectory",
    "encode_trajectory",
    "encode_text",
    "write_trajectory",
    "format_timestamps",
    "EUROC_HEADER",
    "QUAT_WARN",
    "QUAT_MAX",
    "ROT_WARN",
    "ROT_MAX",
]

QUAT_WARN = 1e-3  # |norm - 1| past this: normalised with a warning (files with 4-6 digits stay silent)
QUAT_MAX = 0.1  # beyond this: refused (not a rotation; columns in the wrong order?)
ROT_WARN = 1e-3  # |C^T C - 1| (max entry) past this: projected onto SO(3) with a warning
ROT_MAX = 0.1  # beyond this, or det(C) < 0: refused
DUPLICATES = ("error", "merge", "drop-later")  # what read_trajectory does with poses sharing a timestamp
_FIELDS = {"tum": 8, "kitti": 12}
_EUROC_MIN = 8
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|nan|inf|infinity)\Z", re.I | re.A)
_INTEGER = re.compile(r"[+-]?\d+\Z", re.A)


# ------------------------------------------------------------------ reading ---


class Times(NamedTuple):
    """A timestamps file as read: ``source`` (its label), ``seconds`` (n,), the 1-based ``lines`` (n,) they
    are on, and their ``texts`` (n,) as written (for a writer that keeps them digit for digit)."""

    source: str
    seconds: np.ndarray
    lines: np.ndarray
    texts: tuple[str, ...] = ()


def read_trajectory(
    source: Source,
    format: str | None = None,
    *,
    timestamps: Source | Times | None = None,
    rate: float = 10.0,
    duplicates: str = "error",
    name: str | None = None,
) -> Trajectory:
    """Read a trajectory file (a path, or its content as bytes or as a str with a newline).

    ``format``: one of FORMATS, or None to detect it (``detect_format``).
    ``timestamps``: a side file of times in seconds, one a line, for KITTI and g2o (or it as read_timestamps
    read it).  ``rate``: Hz, for times from the index when a KITTI or g2o file has no side file.
    ``duplicates``: what to do with poses sharing a timestamp ('error', 'merge', 'drop-later').
    Raises InputError (one line: path, line, reason) for anything it cannot read, ValueError (the
    parameter's name first) for a bad parameter.
    """
    if duplicates not in DUPLICATES:
        raise ValueError(f"duplicates must be one of {', '.join(DUPLICATES)}, not {duplicates!r}")
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError("rate must be a positive number")
    text, label = load_text(source, name, "trajectory file")
    fmt = format or detect_format(label, text)
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}: expected one of {', '.join(FORMATS)}")
    times = None
    if timestamps is not None:
        if fmt in TIMED_FORMATS:
            raise InputError(
                label, None, f"a {fmt.upper()} file carries its own timestamps; a timestamps file is for KITTI and g2o"
            )
        times = timestamps if isinstance(timestamps, Times) else read_timestamps(timestamps)
    return parse_trajectory(text, fmt, name=label, times=times, rate=rate, duplicates=duplicates)


def read_timestamps(source: Source, name: str | None = None) -> Times:
    """A side file of times, one number (seconds) a line, '#' comments (see Times)."""
    text, label = load_text(source, name, "trajectory file")
    _, plines = split_lines(text)
    keep = [k for k, s in enumerate(plines) if s.strip() and not s.lstrip().startswith("#")]
    values = _parse_numbers(label, plines, keep, 1, "a time")
    return Times(label, values[:, 0], np.asarray(keep, dtype=np.intp) + 1, tuple(plines[k].strip() for k in keep))


def detect_format(name: str, text: str) -> str:
    """The format of a file from its extension (``format_from_name``) and its first data line (see the
    module notes)."""
    by_name = format_from_name(name)
    if by_name:
        return by_name
    _, plines = split_lines(text)
    for k, s in enumerate(plines):
        s = s.strip()
        if not s or s.startswith("#"):
            continue
        first = s.split(None, 1)[0]
        if first.startswith(("VERTEX", "EDGE")):
            return "g2o"
        if "," in s:
            return "euroc"
        n = len(s.split())
        if n == 8:
            return "tum"
        if n == 12:
            return "kitti"
        raise InputError(
            name,
            k + 1,
            f"cannot tell the format: this first data line has {n} fields (TUM has 8, "
            "KITTI 12, EuRoC CSV 8 or more, comma-separated); use --format",
        )
    raise InputError(name, None, "no poses: the file has no data lines")


def parse_trajectory(
    text: str,
    format: str,
    *,
    name: str = "<string>",
    times: Times | tuple[str, np.ndarray, np.ndarray] | None = None,
    rate: float = 10.0,
    duplicates: str = "error",
) -> Trajectory:
    """Parse trajectory text in a known format (see read_trajectory); ``times`` from read_timestamps
    (or its first three fields: label, seconds, lines)."""
    if "\x00" in text:
        raise InputError(name, text.count("\n", 0, text.index("\x00")) + 1, "NUL byte: binary data, not a trajectory")
    if format == "g2o":
        traj = _parse_g2o(text, name, times, rate)
    else:
        lines, plines = split_lines(text)
        data, extra = [], []
        for k, s in enumerate(plines):
            st = s.strip()
            if not st or st.startswith("#"):  # blank lines and comments: kept in place
                extra.append((k + 1, lines[k]))
            else:
                data.append(k)
        if not data:
            raise InputError(name, None, "no poses: the file has no data lines")
        traj = {"tum": _parse_tum, "kitti": _parse_kitti, "euroc": _parse_euroc}[format](
            name, plines, data, tuple(extra), times, rate
        )
        traj = replace(traj, text_lines=SourceLines(text, line_starts(text, lines)))
    return _check_times(traj, duplicates)


def _parse_tum(name, plines, data, extra, times, rate) -> Trajectory:
    arr = _parse_numbers(name, plines, data, 8, "TUM needs 8 fields (t tx ty tz qx qy qz qw)", fmt="tum")
    lines = np.asarray(data, dtype=np.intp) + 1
    poses, notes = _quaternion_poses(name, lines, arr[:, 1:4], arr[:, 4:8])
    return Trajectory(
        arr[:, 0].copy(), poses, "tum", name, lines, None, arr[:, 1:8].copy(), None, extra, warnings=tuple(notes)
    )


def _parse_euroc(name, plines, data, extra, times, rate) -> Trajectory:
    rows = [plines[k] for k in data]
    width = rows[0].count(",") + 1
    if width < _EUROC_MIN:
        raise InputError(
            name,
            data[0] + 1,
            f"EuRoC needs at least {_EUROC_MIN} comma-separated fields "
            f"(t_ns, px, py, pz, qw, qx, qy, qz), found {width}" + _hint("euroc", rows[0]),
        )
    arr = _parse_numbers(
        name, plines, data, width, f"EuRoC: every line needs the {width} fields of the first", ",", "euroc"
    )
    lines = np.asarray(data, dtype=np.intp) + 1
    ns = _parse_ns(name, rows, data)
    q_xyzw = arr[:, [5, 6, 7, 4]]
    poses, notes = _quaternion_poses(name, lines, arr[:, 1:4], q_xyzw)
    params = np.concatenate([arr[:, 1:4], q_xyzw], axis=1)
    columns = arr[:, 8:].copy() if width > 8 else None
    t = (ns // 1_000_000_000).astype(float) + (ns % 1_000_000_000) / 1e9
    return Trajectory(t, poses, "euroc", name, lines, ns, params, columns, extra, warnings=tuple(notes))


def _parse_ns(name: str, rows: list[str], data: list[int]) -> np.ndarray:
    """EuRoC times as exact int64 nanoseconds: integers as written (digits, an optional sign), nothing else."""
    firsts = [r.split(",", 1)[0] for r in rows]
    ns = int64s(firsts)
    if ns is not None:
        return ns
    for k, tok in zip(data, firsts):
        tok = tok.strip()
        if not _INTEGER.match(tok):
            seconds = abs(float(tok)) < 1e11 and "." in tok  # a finite number: _parse_numbers checked the fields
            raise InputError(
                name,
                k + 1,
                f"EuRoC timestamps are integer nanoseconds; got {_cut(tok)}"
                + (" (seconds? TUM files have their times in seconds, blank-separated)" if seconds else ""),
            )
        if not -(2**63) <= int(tok) < 2**63:
            raise InputError(name, k + 1, f"EuRoC timestamp {_cut(tok)} ns is out of the int64 range")
    raise InputError(name, data[0] + 1, "EuRoC timestamps: cannot read them as integers")  # not reached


def _parse_kitti(name, plines, data, extra, times, rate) -> Trajectory:
    arr = _parse_numbers(name, plines, data, 12, "KITTI needs 12 fields (the 3x4 matrix [R t] by rows)", fmt="kitti")
    lines = np.asarray(data, dtype=np.intp) + 1
    m = arr.reshape(-1, 3, 4)
    c, notes = _project_rotations(name, lines, m[:, :, :3])
    poses = rot.homogeneous(c, m[:, :, 3])
    t, timed = _side_times(name, len(data), times, rate)
    if not timed:
        notes.append(f"{name}: no timestamps file: times are the pose index / {rate:g} Hz")
    return Trajectory(
        t, poses, "kitti", name, lines, None, arr.copy(), None, extra, timed=timed, warnings=tuple(_warn_all(notes))
    )


def _parse_g2o(text, name, times, rate) -> Trajectory:
    from .g2o import parse_g2o

    with warnings.catch_warnings(record=True) as caught:  # a trajectory needs no connected graph
        warnings.simplefilter("always")
        graph = parse_g2o(text, name=name)
    for w in caught:
        if not (issubclass(w.category, InputWarning) and "disconnected" in str(w.message)):
            warnings.warn(w.message, w.category, stacklevel=4)
    if graph.initialised_from_edges:
        raise InputError(
            name,
            None,
            f"{len(graph.initialised_from_edges)} vertices have no VERTEX line: a trajectory "
            "needs every pose (optimise the graph first)",
        )
    t, timed = _side_times(name, graph.num_vertices, times, rate)
    notes = [note for note in graph.warnings if "disconnected" not in note]
    if not timed:
        notes.append(f"{name}: no timestamps file: times are the vertex index / {rate:g} Hz")
        warn(notes[-1], stacklevel=4)
    lines = graph.vertex_lines if graph.vertex_lines is not None else np.zeros(graph.num_vertices, dtype=np.intp)
    return Trajectory(
        t,
        graph.poses if graph.dim == 3 else _lift_planar(graph.poses),
        "g2o",
        name,
        np.asarray(lines, dtype=np.intp),
        None,
        None,
        None,
        (),
        graph=graph,
        timed=timed,
        warnings=tuple(notes),
    )


def _lift_planar(poses: np.ndarray) -> np.ndarray:
    """SE(3) poses (n, 4, 4) of SE(2) poses (n, 3, 3): z = 0, the rotation about z (the 2x2 block as it is)."""
    out = np.zeros((poses.shape[0], 4, 4))
    out[:, :2, :2], out[:, :2, 3] = poses[:, :2, :2], poses[:, :2, 2]
    out[:, 2, 2] = out[:, 3, 3] = 1.0
    return out


def _side_times(name: str, n: int, times, rate: float) -> tuple[np.ndarray, bool]:
    if times is None:
        if not (rate > 0 and math.isfinite(rate)):
            raise ValueError("rate must be a positive number of Hz")
        return np.arange(n) / float(rate), False
    label, t, lines = times[0], times[1], times[2]
    if t.size != n:
        raise InputError(label, None, f"{t.size} timestamps for the {n} poses of {name}: one a line, one per pose")
    bad = np.nonzero(t[1:] <= t[:-1])[0]
    if bad.size:
        k = bad[0] + 1
        how = "the same as" if t[k] == t[k - 1] else "earlier than"
        raise InputError(
            label,
            lines[k],
            f"timestamp {float(t[k])!r} is {how} the one before it (line {lines[k - 1]}): timestamps must increase",
        )
    return t.astype(float), True


def _parse_numbers(
    name: str,
    plines: list[str],
    ks: list[int],
    width: int,
    what: str,
    delimiter: str | None = None,
    fmt: str | None = None,
) -> np.ndarray:
    """(len(ks), width) finite numbers of lines ks: one loadtxt call on the good path; ``fmt`` for hints."""
    rows = [plines[k] for k in ks]
    arr = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = np.loadtxt(rows, dtype=float, comments=None, delimiter=delimiter, ndmin=2)
    except ValueError:
        pass
    if arr is None or arr.shape != (len(ks), width) or not np.isfinite(arr).all():
        _find_bad(name, rows, ks, width, what, delimiter, fmt)
        arr = np.array([[float(x) for x in _tokens(r, delimiter)] for r in rows], dtype=float).reshape(len(ks), width)
    return arr


def _tokens(row: str, delimiter: str | None) -> list[str]:
    return row.split() if delimiter is None else [tok.strip() for tok in row.split(delimiter)]


def _find_bad(
    name: str, rows: list[str], ks: list[int], width: int, what: str, delimiter: str | None, fmt: str | None
) -> None:
    """Raise InputError at the first bad line (error path only), with a hint at the format it looks like."""
    for k, row in zip(ks, rows):
        toks = _tokens(row, delimiter)
        if fmt in ("tum", "kitti") and "," in row:  # a line of another format first: its count says little
            raise InputError(name, k + 1, _comma_message(fmt, row))
        if len(toks) != width:
            if width == 1:
                raise InputError(name, k + 1, f"expected {what}, one number a line, found {len(toks)} fields")
            raise InputError(name, k + 1, f"{what}, found {len(toks)}" + _hint(fmt, row))
        for c, tok in enumerate(toks):
            if not _NUMBER.match(tok):
                first = k == ks[0] and c == 0 and tok[:1].isalpha()
                raise InputError(name, k + 1, f"field {c + 1} ({_show(tok)}) is not a number" + _hint(fmt, row, first))
            if not math.isfinite(float(tok)):
                raise InputError(name, k + 1, f"field {c + 1} ({_show(tok)}) is not finite")


_SHAPES = {  # (format read, fields found) -> what such a line is
    ("tum", 12): "12 numbers are a KITTI pose (the 3x4 [R t] by rows): name the file .kitti or use --format kitti",
    ("tum", 7): "a pose without its time? TUM lines are t tx ty tz qx qy qz qw",
    ("kitti", 8): "8 numbers are a TUM pose (t tx ty tz qx qy qz qw): name the file .tum or use --format tum",
    ("euroc", 8): "the line is blank-separated, 8 fields: a TUM file (name it .tum or use --format tum)?",
    ("euroc", 12): "the line is blank-separated, 12 fields: a KITTI file (name it .kitti or use --format kitti)?",
}


def _hint(fmt: str | None, row: str, first_word: bool = False) -> str:
    """'; ' and what a line of the wrong shape suggests (another format, a header), or '' (error path only)."""
    words = row.split()
    if fmt is None:  # a timestamps file
        return ""
    if words and words[0].startswith(("VERTEX", "EDGE", "FIX")):
        return "; this is a g2o line: name the file .g2o or use --format g2o"
    if first_word:
        return "; a header line? comment lines start with '#'"
    if len(words) == 16 and fmt in ("tum", "kitti"):
        return "; 16 numbers: a 4x4 matrix? KITTI lines hold its top three rows (12 numbers)"
    shape = _SHAPES.get((fmt, len(words)))
    return "; " + shape if shape else ""


def _comma_message(fmt: str, row: str) -> str:
    return (
        f"the line is comma-separated ({row.count(',') + 1} fields) and {fmt.upper()} is blank-separated: "
        "comma-separated poses are EuRoC CSV (t_ns, px, py, pz, qw, qx, qy, qz): name the file .csv "
        "or use --format euroc"
    )


def _show(tok: str) -> str:
    return repr(_cut(tok))


def _cut(tok: str) -> str:
    return tok if len(tok) <= 24 else tok[:21] + "..."


def _warn_all(notes: list[str]) -> list[str]:
    for note in notes:
        warn(note, stacklevel=5)
    return notes


def _quaternion_poses(name: str, lines: np.ndarray, t: np.ndarray, q_xyzw: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Poses from translations and [x y z w] quaternions, normalised as GTSAM does; checks the norms."""
    c, norm = quaternion_rotations(q_xyzw)  # huge numbers: an infinite norm, refused below
    dev = np.abs(norm - 1.0)
    bad = np.nonzero(~(dev <= QUAT_MAX))[0]
    if bad.size:
        b = bad[0]
        raise InputError(
            name,
            lines[b],
            f"quaternion norm {norm[b]:.6g} is far from 1 (more than {QUAT_MAX:g} off): "
            "not a rotation (columns in the wrong order?)",
        )
    notes = _deviation_notes(name, lines, dev, QUAT_WARN, "quaternions were off unit norm", "normalised")
    return rot.homogeneous(c, t), _warn_all(notes)


def _project_rotations(name: str, lines: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Rotations as read where orthonormal to 1e-12, else the nearest rotation (SVD); checks how far off."""
    with np.errstate(over="ignore", invalid="ignore"):  # huge numbers: far from orthonormal, refused below
        gram = np.swapaxes(c, 1, 2) @ c
        dev = np.abs(gram - np.eye(3)).max(axis=(1, 2))
        det = np.linalg.det(c)
    bad = np.nonzero(~(dev <= ROT_MAX) | ~(det > 0))[0]
    if bad.size:
        b = bad[0]
        why = (
            "a reflection (det < 0)"
            if det[b] <= 0 and dev[b] <= ROT_MAX
            else f"far from orthonormal ({dev[b]:.3g} off)"
        )
        raise InputError(name, lines[b], f"the 3x3 block is not a rotation: {why}")
    return matrix_rotations(c), _deviation_notes(
        name, lines, dev, ROT_WARN, "rotation matrices were off orthonormal", "projected onto SO(3)"
    )


def _deviation_notes(name: str, lines: np.ndarray, dev: np.ndarray, limit: float, what: str, done: str) -> list[str]:
    """One note on the rows whose deviation ``dev`` exceeds ``limit`` (count, largest, first line), or none."""
    off = np.nonzero(dev > limit)[0]
    if not off.size:
        return []
    return [
        f"{name}: {off.size} {what} by more than {limit:g} "
        f"(up to {dev[off].max():.3g}, first at line {lines[off[0]]}); {done}"
    ]


def _check_times(traj: Trajectory, duplicates: str) -> Trajectory:
    """Times must increase; poses sharing a time are refused, merged or dropped (``duplicates``)."""
    t, name = traj.timestamps, traj.source
    key = traj.stamps_ns if traj.stamps_ns is not None else t
    back = np.nonzero(key[1:] < key[:-1])[0]  # compared, not subtracted: int64 differences can wrap
    if back.size:
        k = back[0] + 1
        raise InputError(
            name,
            traj.line_of(k),
            f"timestamp {_time_text(traj, k)} is earlier than the one before it "
            f"({_time_text(traj, k - 1)}, {_where(traj, k - 1)}): timestamps must increase",
        )
    step_zero = key[1:] == key[:-1]
    same = np.nonzero(step_zero)[0]
    if not same.size:
        return traj
    k = same[0] + 1
    if duplicates == "error" or traj.graph is not None:
        raise InputError(
            name,
            traj.line_of(k),
            f"duplicate timestamp {_time_text(traj, k)} (also at "
            f"{_where(traj, k - 1)}); {same.size} pose{'s share' if same.size > 1 else ' shares'} a time with the one "
            "before: use --duplicates merge or drop-later",
        )
    first = np.concatenate([[True], ~step_zero])
    group = np.cumsum(first) - 1
    keep = np.nonzero(first)[0]
    poses = traj.poses[keep].copy()
    params = None if traj.params is None else traj.params[keep].copy()
    if duplicates == "merge":
        poses = _group_means(traj.poses, group, keep)
        if params is not None:
            multi = np.bincount(group) > 1
            params[multi] = np.nan
        what = "merged (poses averaged)"
    else:
        what = "dropped (the first pose of each time kept)"
    share = "poses share" if same.size > 1 else "pose shares"
    note = f"{name}: {same.size} {share} a timestamp with the pose before (first at {_where(traj, k)}); {what}"
    warn(note, stacklevel=4)
    return replace(
        traj,
        timestamps=t[keep],
        poses=poses,
        lines=None if traj.lines is None else traj.lines[keep],
        stamps_ns=None if traj.stamps_ns is None else traj.stamps_ns[keep],
        params=params,
        columns=None if traj.columns is None else traj.columns[keep],
        warnings=traj.warnings + (note,),
    )


def _group_means(poses: np.ndarray, group: np.ndarray, first: np.ndarray) -> np.ndarray:
    """The SE(3) mean of each group of poses: exp(mean log(T_first^-1 T)) about the group's first pose; a
    group of one pose, or of repeats of one pose, keeps it exactly (so that a writer carries its line as read)."""
    from ..lie import se3

    out = poses[first].copy()
    counts = np.bincount(group)
    multi = counts > 1
    if not multi.any():
        return out
    members = multi[group]
    base = poses[first][group[members]]
    xi = se3.log(se3.inverse(base) @ poses[members])
    xi[np.all(poses[members] == base, axis=(1, 2))] = 0.0  # the same pose again (the first, or a repeat): no motion
    index = np.cumsum(multi) - 1  # group -> row among the groups of several poses
    sums = np.zeros((int(multi.sum()), 6))
    np.add.at(sums, index[group[members]], xi)
    out[multi] = poses[first][multi] @ se3.exp(sums / counts[multi][:, None])
    return out


def _time_text(traj: Trajectory, k: int) -> str:
    if traj.stamps_ns is not None:
        return f"{int(traj.stamps_ns[k])} ns"
    return repr(float(traj.timestamps[k]))


def _where(traj: Trajectory, k: int) -> str:
    line = traj.line_of(k)
    return f"line {line}" if line else f"pose {k}"
