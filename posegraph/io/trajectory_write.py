"""Trajectory files out: TUM, KITTI, EuRoC ground-truth CSV and g2o vertices, without loss.

The formats are described in ``posegraph.io.trajectory`` (the readers); what is written:

- Written in the format read, every line the reader did not take as a pose (comments, the EuRoC
  header, blank and blank-looking lines) is written byte for byte in its place, its line end included;
  so is every pose line that still reads as the trajectory's time, pose and EuRoC columns (a pose not
  changed).  A changed pose's line is written in the format's canonical form, blank- or
  comma-separated, and keeps the line end of the line it replaces.  So read -> write gives the very
  bytes read when nothing changed (LF, CRLF, CR or mixed line ends, a byte-order mark, a last line
  without a line end), and read -> write -> read the very same arrays always.
- A canonical line's numbers are the text read wherever it still reads as the trajectory holds it
  (``posegraph.io.pose_fields``): a translation number, the rotation in the source's own form (a
  quaternion for TUM, EuRoC and VERTEX_SE3:QUAT, KITTI's matrix; 2D g2o's theta as the quaternion
  ``0 0 sin(theta/2) cos(theta/2)``), the time (TUM's seconds, a timestamps file's line, given as
  ``time_text``), EuRoC's columns; every other number is ``repr`` of the float (the shortest text that
  reads back to the same double).  A quaternion made from a rotation matrix (KITTI's, or a changed pose)
  is put on the side of the one read, if any.  TUM's times from EuRoC's nanoseconds are exact decimals
  (trailing zeros dropped); EuRoC's from seconds the decimal text exactly in nanoseconds (a source text with
  finer digits is rounded to the nanosecond, with a warning).
- So converting between formats loses nothing the target can hold: TUM <-> EuRoC is digit for digit;
  KITTI keeps the translation's text and the rotation as a matrix (a quaternion made from a matrix,
  or a matrix from a quaternion, is rounded once).
- Poses dropped or merged (``duplicates``) lose their lines, with a warning.
- Written in another format, the kept lines are not (they belong to their format); the file gets
  that format's header (EuRoC's column names) or none, and the line end of the input's first line on
  every line (LF for a trajectory made in memory).
- A trajectory at new times (``Trajectory.resampled``) keeps the comment lines, first, and the line
  end and byte-order mark of the text read.  An EuRoC file not read from one gets the column names as
  its first line, unless it has a comment line.
- EuRoC's columns after the quaternion (velocity, biases) belong to the poses they were read with: they
  are written back unchanged while those poses are, and when a pose has changed and its columns are
  still the ones read (smoothed poses, say) they are dropped from every line, with one warning, rather
  than written stale (the lines of unchanged poses then keep their first 8 fields byte for byte, and a
  header naming the columns its first 8 names).  Columns the caller replaced are written as given.
- g2o: a trajectory read from a g2o file is written by ``posegraph.io.g2o.format_g2o``, which keeps
  every line it can (edges, FIX lines, comments); a 2D graph gets its poses back as SE(2) (x, y and yaw:
  poses that are not planar lose z, roll and pitch, with a warning).  Any other trajectory is written as
  ``VERTEX_SE3:QUAT`` lines with the ids 0, 1, ... (no edges).

Writes are atomic.
"""

from __future__ import annotations

import gzip
import os
import warnings
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..errors import warn
from ..lie import rotations as rot
from ..trajectory.model import SourceLines, Trajectory
from .atomic import write_bytes
from .formats import FORMATS
from .pose_fields import (
    MATRIX,
    QUATERNION,
    Fields,
    int64s,
    matrix_rotations,
    nanoseconds,
    quaternion_rotations,
    seconds_texts,
    source_fields,
)

__all__ = [
    "format_trajectory",
    "format_timestamps",
    "encode_text",
    "encode_trajectory",
    "write_trajectory",
    "EUROC_HEADER",
    "PLANAR_TOL",
]

EUROC_HEADER = "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []"
PLANAR_TOL = 1e-9  # a pose written to a 2D g2o file with z, or a tilt, beyond this: named in a warning
LINES_AT_ONCE = 65536  # canonical lines made per chunk (their numbers' texts are dropped chunk by chunk)
_EUROC_MIN = 8
_BLANKS = str.maketrans("\t\r\v\f", "    ")  # what the readers turn into blanks for parsing
# where the translation and the rotation are among the numbers of a line (after its time or id)
_SLOTS = {
    "kitti": ([3, 7, 11], [0, 1, 2, 4, 5, 6, 8, 9, 10], MATRIX),
    "quaternion": ([0, 1, 2], [3, 4, 5, 6], QUATERNION),
}


def format_trajectory(traj: Trajectory, format: str | None = None, *, time_text: Sequence[str] | None = None) -> str:
    """The text of a trajectory in ``format`` (default: the one it was read in); see the module notes.

    ``time_text``: the lines of the timestamps file its times were read from (``read_timestamps``), so
    that they are written as that text.
    """
    fmt = format or traj.format
    if fmt not in FORMATS:
        raise ValueError(f"unknown format {fmt!r}: expected one of {', '.join(FORMATS)}")
    bad = ~np.isfinite(traj.poses.reshape(len(traj), -1)).all(axis=1)
    if bad.any():
        raise ValueError(f"cannot write a non-finite pose (pose {int(np.argmax(bad))})")
    if fmt == "g2o":
        return _format_g2o(traj)
    src = traj.text_lines if fmt == traj.format else None  # kept lines go back into a file of their format
    at = _source_index(traj, src)
    same = _unchanged(traj, fmt)
    verbatim = _as_read(traj, fmt, same, src, at) if at is not None else np.zeros(len(traj), dtype=bool)
    redo = np.nonzero(~verbatim)[0]
    fields = source_fields(traj) if redo.size else None  # the text of the numbers of lines written anew
    drop = fmt == "euroc" and redo.size > 0 and _stale_columns(traj, fields)
    out = replace(traj, columns=None) if drop else traj
    newline = _newline(traj)
    ends = [newline] * redo.size if at is None else src.ends(at[redo].tolist())
    lines = _canonical(out, fmt, redo, same, fields, time_text, ends)
    del fields, ends  # the source's number texts (a few per pose): not needed for the rest
    if redo.size == len(traj):
        texts = lines
    else:
        texts = src.lines(at.tolist())
        if drop:
            texts = [_first_fields(text) for text in texts]
        for k, line in zip(redo.tolist(), lines):
            texts[k] = line
    extra = [(line, _kept_line(src, line, text, newline)) for line, text in traj.extra] if fmt == traj.format else []
    if drop:
        width = _EUROC_MIN + traj.columns.shape[1]
        extra = [(line, _first_fields(text) if _names_columns(text, width) else text) for line, text in extra]
    if fmt == "euroc" and _needs_header(traj, extra):
        extra = [(0, EUROC_HEADER + newline)] + extra
    return (src.bom if src is not None else "") + _merge_lines(texts, traj.lines, extra, newline)


def format_timestamps(traj: Trajectory, time_text: Sequence[str] | None = None) -> str:
    """The times of a trajectory, one a line in seconds (a KITTI / g2o side file): the source's own text
    where it has one (``seconds_texts``; ``time_text`` as in format_trajectory), else full precision."""
    return "".join(t + "\n" for t in seconds_texts(traj, time_text)[0])


def encode_text(text: str, gz: bool = False) -> bytes:
    """A file's text as its bytes: UTF-8, gzip-compressed (reproducibly) if ``gz``."""
    data = text.encode("utf-8")
    return gzip.compress(data, mtime=0) if gz else data


def encode_trajectory(traj: Trajectory, format: str | None = None, gz: bool = False) -> bytes:
    """The file's bytes (see format_trajectory), gzip-compressed if ``gz``."""
    return encode_text(format_trajectory(traj, format), gz)


def write_trajectory(
    traj: Trajectory, path: str | os.PathLike, format: str | None = None, *, timestamps: str | os.PathLike | None = None
) -> None:
    """Write ``traj`` to ``path`` atomically in ``format`` (default: the format read; '.gz' compresses).

    ``timestamps``: also write the times (seconds, one a line) there, for formats without times.
    """
    write_bytes(path, encode_trajectory(traj, format, str(path).endswith(".gz")))
    if timestamps is not None:
        write_bytes(timestamps, format_timestamps(traj).encode("utf-8"))


# ------------------------------------------------------------ pose numbers ---


def _unchanged(traj: Trajectory, fmt: str) -> np.ndarray:
    """(n,) True where the pose is the one the kept numbers give (so they can be written as read)."""
    n = len(traj)
    if traj.params is None or traj.format == "g2o" or traj.params.shape[0] != n:
        return np.zeros(n, dtype=bool)
    if (traj.format == "kitti") != (fmt == "kitti"):
        return np.zeros(n, dtype=bool)
    p = traj.params
    ok = np.isfinite(p).all(axis=1)
    if traj.format == "kitti":
        m = p.reshape(-1, 3, 4)
        again = rot.homogeneous(matrix_rotations(m[:, :, :3]), m[:, :, 3])
    else:
        again = rot.homogeneous(quaternion_rotations(p[:, 3:7])[0], p[:, :3])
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


def _number_cells(traj: Trajectory, fmt: str, rows: np.ndarray, same: np.ndarray, fields: Fields | None) -> np.ndarray:
    """(r, 12 or 7) the text of each number of poses ``rows`` in ``fmt``'s layout (KITTI's 12, else
    ``tx ty tz qx qy qz qw``): the source's own field where it still reads so, else ``repr``."""
    params = _pose_params(traj, fmt, rows, same)
    cells = np.full(params.shape, None, dtype=object)
    if fields is not None and rows.size:
        ti, ri, kind = _SLOTS["kitti" if fmt == "kitti" else "quaternion"]
        cells[:, ti] = np.where(fields.t_ok[rows], fields.translation[rows], None)
        if fields.kind == kind:
            ok = fields.r_ok[rows]
            if fmt == "g2o" and fields.norms is not None:
                from .g2o import QUAT_MAX

                ok = ok & (np.abs(fields.norms[rows] - 1.0) <= QUAT_MAX)  # g2o's reader refuses those further off
            cells[:, ri] = np.where(ok[:, None], fields.rotation[rows], None)
    return _fill_reprs(cells, params)


def _fill_reprs(cells: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``cells`` (object) with ``repr`` of ``values`` where a cell is None."""
    empty = np.equal(cells, None)
    if empty.any():
        cells[empty] = np.array(list(map(float.__repr__, values[empty].tolist())), dtype=object)
    return cells


def _column_cells(traj: Trajectory, rows: np.ndarray, fields: Fields | None) -> list[list[str]]:
    """EuRoC's columns after the quaternion of poses ``rows`` as text: as read where unchanged, else repr."""
    cols = traj.columns
    if cols is None or cols.shape[0] != len(traj):
        return [[] for _ in range(rows.size)]
    cells = np.full((rows.size, cols.shape[1]), None, dtype=object)
    if fields is not None and fields.c_ok is not None and fields.columns.shape[1] == cols.shape[1]:
        cells[fields.c_ok[rows]] = fields.columns[rows][fields.c_ok[rows]]
    return _fill_reprs(cells, cols[rows]).tolist()


def _canonical(
    traj: Trajectory, fmt: str, rows: np.ndarray, same: np.ndarray, fields: Fields | None, time_text, ends: list[str]
) -> list[str]:
    """The lines of poses ``rows`` in the format's own form (see the module notes), each with its line end
    ``ends`` (r,); made ``LINES_AT_ONCE`` at a time, so that only one chunk's number texts exist at once."""
    if not rows.size:
        return []
    heads = _heads(traj, fmt, rows, fields, time_text)
    out: list[str] = []
    for lo in range(0, rows.size, LINES_AT_ONCE):
        part, hi = rows[lo : lo + LINES_AT_ONCE], lo + LINES_AT_ONCE
        cells = _number_cells(traj, fmt, part, same, fields).tolist()
        if fmt == "euroc":
            extra = _column_cells(traj, part, fields)
            bodies = [",".join(c[:3] + [c[6], c[3], c[4], c[5]] + x) for c, x in zip(cells, extra)]
        else:
            bodies = [" ".join(c) for c in cells]
        out += [h + b + e for h, b, e in zip(heads[lo:hi], bodies, ends[lo:hi])]
    return out


def _heads(traj: Trajectory, fmt: str, rows: np.ndarray, fields: Fields | None, time_text) -> list[str]:
    """What the lines of poses ``rows`` start with before their numbers: TUM's time and a blank, g2o's tag
    and id, EuRoC's nanoseconds and a comma (KITTI: nothing)."""
    if fmt == "kitti":
        return [""] * rows.size
    if fmt == "tum":
        seconds = seconds_texts(traj, time_text, fields)[0]
        return [seconds[k] + " " for k in rows.tolist()]
    if fmt == "g2o":
        return [f"VERTEX_SE3:QUAT {k} " for k in rows.tolist()]
    ns, rounded = nanoseconds(traj, time_text, fields)
    if rounded:
        warn(
            f"{traj.source}: {rounded} times have digits beyond the nanosecond: EuRoC's integer nanoseconds "
            "hold them rounded to the nearest one",
            stacklevel=5,
        )
    return [f"{ns[k]}," for k in rows.tolist()]


# ---------------------------------------------------------------- the lines ---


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
    ns = int64s([r.split(",", 1)[0] for r in rows])
    if arr.shape[1] != width or ns is None or traj.stamps_ns is None or (cols is not None and len(cols) != len(traj)):
        return False
    same = (ns == traj.stamps_ns[idx]) & (arr[:, [1, 2, 3, 5, 6, 7, 4]] == traj.params[idx]).all(axis=1)
    if cols is not None:
        same &= (arr[:, _EUROC_MIN:] == cols[idx]).all(axis=1)
    return same


def _stale_columns(traj: Trajectory, fields: Fields | None) -> bool:
    """Whether EuRoC's columns are to be dropped: a pose changed while its columns are still the ones read
    with it (warned here)."""
    cols = traj.columns
    if traj.format != "euroc" or cols is None or traj.params is None or len(cols) != len(traj):
        return False
    read = fields.c_ok if fields is not None and fields.c_ok is not None else np.ones(len(traj), dtype=bool)
    stale = ~_unchanged(traj, "euroc") & read
    if not stale.any():
        return False
    warn(
        f"{traj.source}: EuRoC's {cols.shape[1]} columns after the quaternion (velocity, biases) were read with "
        f"poses that have changed ({int(stale.sum())} of {len(traj)}): dropped, not written stale",
        stacklevel=4,
    )
    return True


def _first_fields(line: str, count: int = _EUROC_MIN) -> str:
    """A CSV line (its line end kept) cut to its first ``count`` comma-separated fields, as written."""
    body = line.rstrip("\r\n")
    return ",".join(body.split(",")[:count]) + line[len(body) :]


def _names_columns(line: str, width: int) -> bool:
    """Whether a kept line is an EuRoC header naming ``width`` columns."""
    return line.lstrip().startswith("#") and line.rstrip("\r\n").count(",") + 1 == width


def _newline(traj: Trajectory) -> str:
    """The line end new lines get: the first line's of the text read (a g2o file's too), else LF."""
    if traj.text_lines is not None:
        return traj.text_lines.newline
    src = getattr(traj.graph, "source_text", None)
    return src.line_end if src is not None else "\n"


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


# ---------------------------------------------------------------------- g2o ---


def _format_g2o(traj: Trajectory) -> str:
    """A g2o trajectory through its graph (every line kept that can be); any other as VERTEX_SE3:QUAT lines."""
    from .g2o import format_g2o

    graph = traj.graph
    if graph is not None and graph.num_vertices == len(traj):
        return format_g2o(graph.with_poses(traj.poses if graph.dim == 3 else _planar(traj)))
    rows = np.arange(len(traj))
    fields = source_fields(traj)
    newline = _newline(traj)
    return "".join(_canonical(traj, "g2o", rows, _unchanged(traj, "g2o"), fields, None, [newline] * rows.size))


def _planar(traj: Trajectory) -> np.ndarray:
    """SE(2) poses (n, 3, 3) of poses in the plane: the x-y block as it is (exact for poses read from
    SE(2)); a pose with z or a tilt beyond PLANAR_TOL gets its x, y and yaw, with a warning."""
    p = traj.poses
    out = np.zeros((len(traj), 3, 3))
    out[:, :2, :2], out[:, :2, 2], out[:, 2, 2] = p[:, :2, :2], p[:, :2, 3], 1.0
    off = np.abs(np.concatenate([p[:, 2, :], p[:, :2, 2]], axis=1) - [0, 0, 1, 0, 0, 0]).max(axis=1)
    far = np.nonzero(off > PLANAR_TOL)[0]
    if far.size:
        out[far] = rot.se2_to_matrix(rot.matrix_to_se2(out[far]))
        warn(
            f"{traj.source}: {far.size} poses are not in the plane (z, roll or pitch up to {off.max():.3g}): "
            "a 2D g2o file holds x, y and yaw; the rest dropped",
            stacklevel=4,
        )
    return out
