"""Pose trajectories in and out: TUM, KITTI, EuRoC ground-truth CSV and g2o vertices, without loss.

Formats (poses are ``T_world_body``):

=======  ==========================================================  ===========================
format   a data line                                                 time
=======  ==========================================================  ===========================
tum      ``t tx ty tz qx qy qz qw`` (blank separated)                 seconds, first field
kitti    ``r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz`` (3x4 rows)  a side file (one number a
                                                                     line, seconds), or the index
euroc    ``t_ns, px, py, pz, qw, qx, qy, qz[, more columns]``         integer nanoseconds
g2o      ``VERTEX_SE3:QUAT id x y z qx qy qz qw`` (read with          a side file, or the index
         posegraph.io.g2o; edges and other lines kept)
=======  ==========================================================  ===========================

Without a side file, KITTI and g2o poses get the times ``i / rate`` (``rate``
10 Hz by default, KITTI's), and ``Trajectory.timed`` is False.

What is written back (TUM, KITTI, EuRoC; a g2o file is written by
``posegraph.io.g2o.format_g2o``, which keeps its own lines):

- Written in the format read, every line the reader did not take as a pose
  (comments, the EuRoC header, blank and blank-looking lines) is written
  byte for byte in its place, its line end included; so is every pose line
  that still reads as the trajectory's time, pose and EuRoC columns (a pose
  not changed).  A changed pose's line is written in the format's canonical
  form, ``repr`` of every float (full precision), blank- or comma-separated,
  the times of TUM as ``repr`` of the seconds (from nanoseconds: exact
  decimals), of EuRoC as integers; it keeps the line end of the line it
  replaces.  So read -> write gives the very bytes read when nothing changed
  (LF, CRLF, CR or mixed line ends, a byte-order mark, a last line without a
  line end), and read -> write -> read the very same arrays always.
- Poses dropped or merged (``duplicates``) lose their lines, with a warning.
- Written in another format, the kept lines are not (they belong to their
  format); the file gets that format's header (EuRoC's column names) or none,
  the numbers of the unchanged poses as read where the formats share them
  (TUM and EuRoC: the position and quaternion), and the line end of the
  input's first line on every line (LF for a trajectory made in memory).
- A trajectory at new times (``Trajectory.resampled``) keeps the comment
  lines, first, and the line end and byte-order mark of the text read.
- An EuRoC file not read from one (converted, or made in memory) gets the
  column names as its first line, unless it has a comment line.

EuRoC columns after the quaternion (velocity, biases) are kept as numbers
and written back unchanged.  CRLF and CR line ends, tabs, a UTF-8 byte-order
mark and gzip are read.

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
throughout.  Writes are atomic.
"""

from __future__ import annotations

import gzip
import math
import os
import re
import warnings
from dataclasses import replace
from decimal import Decimal

import numpy as np

from ..errors import InputError, InputWarning, warn
from ..lie import rotations as rot
from ..trajectory.model import SourceLines, Trajectory
from .atomic import write_bytes
from .text import Source, line_starts, load_text, split_lines

__all__ = [
    "Trajectory",
    "FORMATS",
    "TIMED_FORMATS",
    "DUPLICATES",
    "read_trajectory",
    "parse_trajectory",
    "read_timestamps",
    "detect_format",
    "format_trajectory",
    "encode_trajectory",
    "write_trajectory",
    "format_timestamps",
    "QUAT_WARN",
    "QUAT_MAX",
    "ROT_WARN",
    "ROT_MAX",
]

FORMATS = ("tum", "kitti", "euroc", "g2o")
TIMED_FORMATS = ("tum", "euroc")  # formats whose lines carry their times (the others: a side file, or i / rate)
QUAT_WARN = 1e-3  # |norm - 1| past this: normalised with a warning (files with 4-6 digits stay silent)
QUAT_MAX = 0.1  # beyond this: refused (not a rotation; columns in the wrong order?)
ROT_WARN = 1e-3  # |C^T C - 1| (max entry) past this: projected onto SO(3) with a warning
ROT_MAX = 0.1  # beyond this, or det(C) < 0: refused
_EXACT = 1e-12  # rotations closer than this to orthonormal are taken as read
DUPLICATES = ("error", "merge", "drop-later")  # what read_trajectory does with poses sharing a timestamp
_FIELDS = {"tum": 8, "kitti": 12}
_EUROC_MIN = 8
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|nan|inf|infinity)\Z", re.I | re.A)
_INTEGER = re.compile(r"[+-]?\d+\Z", re.A)
_BLANKS = str.maketrans("\t\r\v\f", "    ")  # what split_lines turns into blanks for parsing
EUROC_HEADER = "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []"


# ------------------------------------------------------------------ reading ---


def read_trajectory(
    source: Source,
    format: str | None = None,
    *,
    timestamps: Source | None = None,
    rate: float = 10.0,
    duplicates: str = "error",
    name: str | None = None,
) -> Trajectory:
    """Read a trajectory file (a path, or its content as bytes or as a str with a newline).

    ``format``: one of FORMATS, or None to detect it (``detect_format``).
    ``timestamps``: a side file of times in seconds, one a line, for KITTI and g2o.
    ``rate``: Hz, for times from the index when a KITTI or g2o file has no side file.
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
        times = read_timestamps(timestamps)
    return parse_trajectory(text, fmt, name=label, times=times, rate=rate, duplicates=duplicates)


def read_timestamps(source: Source, name: str | None = None) -> tuple[str, np.ndarray, np.ndarray]:
    """A side file of times: (label, seconds (n,), 1-based lines (n,)); one number a line, '#' comments."""
    text, label = load_text(source, name, "trajectory file")
    _, plines = split_lines(text)
    keep = [k for k, s in enumerate(plines) if s.strip() and not s.lstrip().startswith("#")]
    values = _parse_numbers(label, plines, keep, 1, "a time")
    return label, values[:, 0], np.asarray(keep, dtype=np.intp) + 1


def detect_format(name: str, text: str) -> str:
    """The format of a file from its extension and its first data line (see the module notes)."""
    low = str(name).lower()
    if low.endswith(".gz"):
        low = low[:-3]
    if low.endswith(".g2o"):
        return "g2o"
    if low.endswith(".csv"):
        return "euroc"
    for ext in ("tum", "kitti", "euroc"):
        if low.endswith("." + ext):
            return ext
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
    times: tuple[str, np.ndarray, np.ndarray] | None = None,
    rate: float = 10.0,
    duplicates: str = "error",
) -> Trajectory:
    """Parse trajectory text in a known format (see read_trajectory); ``times`` from read_timestamps."""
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
    ns = _int64s(firsts)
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


def _int64s(tokens: list[str]) -> np.ndarray | None:
    """The tokens as int64 in one loadtxt call (digits and a sign only), or None if one is not."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ns = np.loadtxt(tokens, dtype=np.int64, comments=None, ndmin=1)
    except (ValueError, OverflowError):
        return None
    return ns if ns.shape == (len(tokens),) else None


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
    if graph.dim != 3:
        raise InputError(name, None, "a 2D graph: trajectories are SE(3) (VERTEX_SE3:QUAT or VERTEX3)")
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
        graph.poses,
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


def _side_times(name: str, n: int, times, rate: float) -> tuple[np.ndarray, bool]:
    if times is None:
        if not (rate > 0 and math.isfinite(rate)):
            raise ValueError("rate must be a positive number of Hz")
        return np.arange(n) / float(rate), False
    label, t, lines = times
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
    with np.errstate(over="ignore", invalid="ignore"):  # huge numbers: an infinite norm, refused below
        q, norm = rot.normalise_quaternion(q_xyzw)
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
    return rot.homogeneous(rot.quaternion_to_matrix(q), t), _warn_all(notes)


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
    out = c.copy()
    fix = np.nonzero(dev > _EXACT)[0]
    if fix.size:
        out[fix] = rot.nearest_rotation(c[fix])
    return out, _deviation_notes(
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
            f"{_where(traj, k - 1)}); {same.size} poses share a time with the one "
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
    note = f"{name}: {same.size} poses share a timestamp with the pose before (first at {_where(traj, k)}); {what}"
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
    """The SE(3) mean of each group of poses: exp(mean log(T_first^-1 T)) about the group's first pose."""
    from ..lie import se3

    base = poses[first][group]
    xi = se3.log(se3.inverse(base) @ poses)
    sums = np.zeros((first.size, 6))
    np.add.at(sums, group, xi)
    return poses[first] @ se3.exp(sums / np.bincount(group)[:, None])


def _time_text(traj: Trajectory, k: int) -> str:
    if traj.stamps_ns is not None:
        return f"{int(traj.stamps_ns[k])} ns"
    return repr(float(traj.timestamps[k]))


def _where(traj: Trajectory, k: int) -> str:
    line = traj.line_of(k)
    return f"line {line}" if line else f"pose {k}"


# ------------------------------------------------------------------ writing ---


def _unchanged(traj: Trajectory, fmt: str) -> np.ndarray:
    """(n,) True where the pose is the one the kept numbers give (so they can be written as read)."""
    n = len(traj)
    if traj.params is None or traj.format == "g2o" or traj.params.shape[0] != n:
        return np.zeros(n, dtype=bool)
    same_kind = (traj.format == "kitti") == (fmt == "kitti")
    if not same_kind:
        return np.zeros(n, dtype=bool)
    p = traj.params
    ok = np.isfinite(p).all(axis=1)
    again = np.zeros((n, 4, 4))
    with np.errstate(invalid="ignore", divide="ignore"):
        if traj.format == "kitti":
            m = p.reshape(-1, 3, 4)
            c = m[:, :, :3].copy()
            gram = np.swapaxes(c, 1, 2) @ c
            fix = np.nonzero(ok & (np.abs(gram - np.eye(3)).max(axis=(1, 2)) > _EXACT))[0]
            if fix.size:
                c[fix] = rot.nearest_rotation(c[fix])
            again = rot.homogeneous(c, m[:, :, 3])
        else:
            q, _ = rot.normalise_quaternion(p[:, 3:7])
            again = rot.homogeneous(rot.quaternion_to_matrix(q), p[:, :3])
    return ok & (again == traj.poses).all(axis=(1, 2))


def _pose_params(traj: Trajectory, fmt: str, rows: np.ndarray, same: np.ndarray) -> np.ndarray:
    """The numbers to write for poses ``rows``: as read where unchanged (``same``), else from the pose,
    a quaternion on the side (sign) of the one read, if any."""
    poses = traj.poses[rows]
    if fmt == "kitti":
        out = poses[:, :3, :4].reshape(-1, 12).copy()
    else:
        out = np.concatenate([poses[:, :3, 3], rot.matrix_to_quaternion(poses[:, :3, :3])], axis=1)
        p = traj.params
        read = p[rows] if p is not None and traj.format != "kitti" and p.shape == (len(traj), 7) else None
        if read is not None:
            with np.errstate(invalid="ignore"):  # NaN rows (merged poses): no side to keep
                flip = np.einsum("ij,ij->i", out[:, 3:], read[:, 3:]) < 0
            out[flip, 3:] *= -1.0
    keep = same[rows]
    if keep.any():
        out[keep] = traj.params[rows[keep]]
    return out


def _seconds_text(traj: Trajectory) -> list[str]:
    if traj.stamps_ns is not None:
        ns = traj.stamps_ns.tolist()
        return [f"{v // 1_000_000_000}.{v % 1_000_000_000:09d}" if v >= 0 else repr(v / 1e9) for v in ns]
    return [repr(float(v)) for v in traj.timestamps.tolist()]


def _nanoseconds(traj: Trajectory) -> list[int]:
    """EuRoC times: the nanoseconds read, or the decimal seconds exactly in nanoseconds (int64; ValueError if not)."""
    if traj.stamps_ns is not None:
        return traj.stamps_ns.tolist()
    far = np.nonzero(~(np.abs(traj.timestamps) < 9.2e9))[0]
    if far.size:
        raise ValueError(f"cannot write time {traj.timestamps[far[0]]!r} s as int64 nanoseconds (pose {far[0]})")
    return [int((Decimal(repr(float(v))) * 1_000_000_000).to_integral_value()) for v in traj.timestamps.tolist()]


def _source_index(traj: Trajectory, src: SourceLines | None) -> np.ndarray | None:
    """(n,) the 0-based line of the text read that each pose came from, or None (no text, or no lines)."""
    n = len(traj)
    if src is None or traj.lines is None or len(traj.lines) != n:
        return None
    at = np.asarray(traj.lines, dtype=np.int64) - 1
    if n and (at.min() < 0 or at.max() >= src.num_lines):
        return None
    return at


def _as_read(traj: Trajectory, fmt: str, unchanged: np.ndarray, src: SourceLines, at: np.ndarray) -> np.ndarray:
    """(n,) True where the pose's line as read (line ``at`` of ``src``) can be written back byte for byte:
    the pose the one its numbers give (``unchanged``), and the line read again gives the very time,
    numbers and EuRoC columns the trajectory holds (so a replaced time or column is never written stale)."""
    ok = unchanged.copy()
    idx = np.nonzero(ok)[0]
    if not idx.size:
        return ok
    rows = [src.line(k).rstrip("\r\n").translate(_BLANKS) for k in at[idx].tolist()]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = np.loadtxt(rows, dtype=float, comments=None, delimiter="," if fmt == "euroc" else None, ndmin=2)
    except ValueError:
        return np.zeros_like(ok)
    if arr.shape[0] != idx.size:
        return np.zeros_like(ok)
    if fmt == "kitti":
        same = (arr == traj.params[idx]).all(axis=1) if arr.shape[1] == 12 else False
    elif fmt == "tum":
        same = (arr[:, 0] == traj.timestamps[idx]) & (arr[:, 1:] == traj.params[idx]).all(axis=1)
    else:
        same = _euroc_as_read(traj, idx, rows, arr)
    ok[idx] = same
    return ok


def _euroc_as_read(traj: Trajectory, idx: np.ndarray, rows: list[str], arr: np.ndarray) -> np.ndarray | bool:
    """Rows idx of an EuRoC trajectory whose lines ``rows`` (read as ``arr``) give its nanoseconds,
    numbers and columns."""
    cols = traj.columns
    width = _EUROC_MIN + (0 if cols is None else cols.shape[1])
    ns = _int64s([r.split(",", 1)[0] for r in rows])
    if arr.shape[1] != width or ns is None or traj.stamps_ns is None or (cols is not None and len(cols) != len(traj)):
        return False
    same = (ns == traj.stamps_ns[idx]) & (arr[:, [1, 2, 3, 5, 6, 7, 4]] == traj.params[idx]).all(axis=1)
    if cols is not None:
        same &= (arr[:, _EUROC_MIN:] == cols[idx]).all(axis=1)
    return same


def _canonical(traj: Trajectory, fmt: str, rows: np.ndarray, same: np.ndarray) -> list[str]:
    """The lines of poses ``rows`` in the format's own form (numbers as read where unchanged, else repr)."""
    params = _pose_params(traj, fmt, rows, same).tolist()
    if fmt == "kitti":
        return [" ".join(map(repr, p)) for p in params]
    if fmt == "tum":
        seconds = _seconds_text(traj)
        return [f"{seconds[k]} " + " ".join(map(repr, p)) for k, p in zip(rows.tolist(), params)]
    cols = traj.columns if traj.columns is not None and traj.columns.shape[0] == len(traj) else None
    extra = cols[rows].tolist() if cols is not None else [[]] * rows.size
    ns = _nanoseconds(traj)
    return [
        f"{ns[k]}," + ",".join(map(repr, [p[0], p[1], p[2], p[6], p[3], p[4], p[5]] + c))
        for k, p, c in zip(rows.tolist(), params, extra)
    ]


def format_trajectory(traj: Trajectory, format: str | None = None) -> str:
    """The text of a trajectory in ``format`` (default: the one it was read in); see the module notes
    for what is kept byte for byte and write_trajectory."""
    fmt = format or traj.format
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}: expected one of {', '.join(FORMATS)}")
    bad = ~np.isfinite(traj.poses.reshape(len(traj), -1)).all(axis=1)
    if bad.any():
        raise ValueError(f"cannot write a non-finite pose (pose {int(np.argmax(bad))})")
    if fmt == "g2o":
        return _format_g2o(traj)
    src = traj.text_lines if fmt == traj.format else None  # kept lines go back into a file of their format
    newline = traj.text_lines.newline if traj.text_lines is not None else "\n"
    at = _source_index(traj, src)
    same = _unchanged(traj, fmt)
    verbatim = _as_read(traj, fmt, same, src, at) if at is not None else np.zeros(len(traj), dtype=bool)
    redo = np.nonzero(~verbatim)[0]
    ends = [newline] * redo.size if at is None else src.ends(at[redo].tolist())
    lines = [line + end for line, end in zip(_canonical(traj, fmt, redo, same), ends)]  # its line's line end
    if redo.size == len(traj):
        texts = lines
    else:
        texts = src.lines(at.tolist())
        for k, line in zip(redo.tolist(), lines):
            texts[k] = line
    extra = [(line, _kept_line(src, line, text, newline)) for line, text in traj.extra] if fmt == traj.format else []
    if fmt == "euroc" and _needs_header(traj, extra):
        extra = [(0, EUROC_HEADER + newline)] + extra
    return (src.bom if src is not None else "") + _merge_lines(texts, traj.lines, extra, newline)


def _kept_line(src: SourceLines | None, line: int, text: str, newline: str) -> str:
    """A kept line as read, line end included, if it is the source's line ``line``; else ``text`` and a line end."""
    if src is not None and 1 <= line <= src.num_lines:
        raw = src.line(line - 1)
        if raw.rstrip("\r\n") == text:
            return raw
    return text + newline


def _needs_header(traj: Trajectory, extra: list[tuple[int, str]]) -> bool:
    """An EuRoC file gets the column names unless it was read from one (kept as it was) or has a comment."""
    if traj.format == "euroc" and traj.text_lines is not None:
        return False
    return not any(text.lstrip().startswith("#") for _, text in extra)


def _merge_lines(texts: list[str], lines: np.ndarray | None, extra, newline: str = "\n") -> str:
    """Pose lines and kept lines (each with its line end) in source order, kept lines without a place
    first; a line without a line end that is not the last gets ``newline``."""
    n = len(texts)
    pk = np.zeros(n) if lines is None or len(lines) != n else np.asarray(lines, dtype=float)
    if (pk <= 0).any():
        pk = np.arange(1, n + 1, dtype=float) + (max((line for line, _ in extra), default=0))
    if extra or not (np.diff(pk) > 0).all():
        xk = np.array([line for line, _ in extra], dtype=float)
        keys = np.concatenate([xk, pk])
        kind = np.concatenate([np.zeros(len(extra)), np.ones(n)])
        order = np.lexsort((np.arange(keys.size), kind, keys))
        allt = [text for _, text in extra] + texts
        texts = [allt[i] for i in order.tolist()]
    if not all(map(_has_end, texts[:-1])):
        texts = [text if _has_end(text) else text + newline for text in texts[:-1]] + texts[-1:]
    return "".join(texts)


def _has_end(text: str) -> bool:
    return text[-1:] in ("\n", "\r")


def _format_g2o(traj: Trajectory) -> str:
    from ..graph import PoseGraph
    from .g2o import format_g2o

    graph = traj.graph
    if graph is not None and graph.num_vertices == len(traj):
        return format_g2o(graph.with_poses(traj.poses))
    z = np.zeros(0, dtype=np.intp)
    vertices = PoseGraph(
        dim=3,
        ids=np.arange(len(traj)),
        poses=traj.poses,
        edge_i=z,
        edge_j=z,
        measured=np.zeros((0, 4, 4)),
        information=np.zeros((0, 6, 6)),
        source=traj.source,
    )
    return format_g2o(vertices)


def format_timestamps(traj: Trajectory) -> str:
    """The times of a trajectory, one a line in seconds (a KITTI / g2o side file), full precision."""
    return "".join(t + "\n" for t in _seconds_text(traj))


def encode_trajectory(traj: Trajectory, format: str | None = None, gz: bool = False) -> bytes:
    """The file's bytes (see format_trajectory), gzip-compressed if ``gz``."""
    data = format_trajectory(traj, format).encode("utf-8")
    return gzip.compress(data, mtime=0) if gz else data


def write_trajectory(
    traj: Trajectory, path: str | os.PathLike, format: str | None = None, *, timestamps: str | os.PathLike | None = None
) -> None:
    """Write ``traj`` to ``path`` atomically in ``format`` (default: the format read; '.gz' compresses).

    ``timestamps``: also write the times (seconds, one a line) there, for formats without times.
    """
    write_bytes(path, encode_trajectory(traj, format, str(path).endswith(".gz")))
    if timestamps is not None:
        write_bytes(timestamps, format_timestamps(traj).encode("utf-8"))
