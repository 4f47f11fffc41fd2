"""Each pose's numbers and time as the text it was read from wrote them, for a writer that carries them to
another format digit for digit; and the rotations the readers make of the numbers they read.

A trajectory read from a file keeps its text (``Trajectory.text_lines`` for TUM, KITTI and EuRoC;
``PoseGraph.source_text`` for g2o).  ``source_fields`` takes from each pose's line its translation and its
rotation in the file's own parametrisation, as the text of the fields:

==============================================  ==============  =========================================
source line                                     translation     rotation
==============================================  ==============  =========================================
TUM ``t tx ty tz qx qy qz qw``                  ``tx ty tz``    quaternion ``qx qy qz qw``
EuRoC ``t_ns, px, py, pz, qw, qx, qy, qz, ..``  ``px py pz``    quaternion ``qx qy qz qw`` (reordered)
KITTI ``r11 r12 r13 tx r21 .. r33 tz``          ``tx ty tz``    matrix ``r11 r12 r13 r21 .. r33`` by rows
g2o ``VERTEX_SE3:QUAT id x y z qx qy qz qw``    ``x y z``       quaternion ``qx qy qz qw``
g2o ``VERTEX3 id x y z roll pitch yaw``         none            none (written from the pose)
g2o ``VERTEX_SE2 id x y theta``                 ``x y`` (z: 0)  ``0 0 sin(theta/2) cos(theta/2)`` (repr)
==============================================  ==============  =========================================

A field is given only where it still reads as the trajectory holds it: a translation number where it
parses to the pose's own, a rotation where the pose's rotation is the one a reader makes of it
(``quaternion_rotations``, ``matrix_rotations``), EuRoC's columns where they parse to
``Trajectory.columns``; so a moved pose, or arrays replaced by the caller, are never written with stale
text.  Times: ``seconds_texts`` (TUM's field, a timestamps file's line, EuRoC's nanoseconds as exact
decimals) and ``nanoseconds`` (the decimal text, exactly, in integer nanoseconds).
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace
from decimal import Decimal, localcontext

import numpy as np

from ..lie import rotations as rot
from ..trajectory.model import Trajectory

__all__ = [
    "QUATERNION",
    "MATRIX",
    "Fields",
    "source_fields",
    "quaternion_rotations",
    "matrix_rotations",
    "planar_quaternions",
    "seconds_texts",
    "nanoseconds",
    "int64s",
    "EXACT",
]

QUATERNION, MATRIX = "quaternion", "matrix"  # the kinds of rotation fields
EXACT = 1e-12  # KITTI rotations closer than this to orthonormal are taken as read (else projected onto SO(3))
_NS = 1_000_000_000
# where the fields are in each kind of source line: (translation, rotation) field indices
_LAYOUT = {
    "tum": ((1, 2, 3), (4, 5, 6, 7)),
    "euroc": ((1, 2, 3), (5, 6, 7, 4)),
    "kitti": ((3, 7, 11), (0, 1, 2, 4, 5, 6, 8, 9, 10)),
    "g2o3": ((2, 3, 4), (5, 6, 7, 8)),
    "g2o2": ((2, 3), (4,)),
}
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z", re.A)
_PLAIN = re.compile(r"([+-]?)(\d*)(?:\.(\d{0,9}))?\Z", re.A)  # no exponent, at most 9 decimals


@dataclass(frozen=True)
class Fields:
    """The source text of every pose's numbers, where they still read as the trajectory's.

    Attributes:
        translation: (n, 3) object, the text of ``tx ty tz``; ``t_ok`` (n, 3) bool says where it is valid.
        rotation: (n, 4) ``qx qy qz qw`` or (n, 9) the matrix by rows (``kind``), object; ``r_ok`` (n,) bool.
        kind: QUATERNION, MATRIX, or "" (no rotation fields).
        columns: (n, c) object, EuRoC's columns after the quaternion, or None; ``c_ok`` (n,) bool.
        norms: (n,) the norms of the quaternions read (1 where none), for writers with a stricter reader.
        time: (n,) object, TUM's time fields as written, or None (``seconds_texts`` checks them).
    """

    translation: np.ndarray
    t_ok: np.ndarray
    rotation: np.ndarray
    r_ok: np.ndarray
    kind: str
    columns: np.ndarray | None = None
    c_ok: np.ndarray | None = None
    norms: np.ndarray | None = None
    time: np.ndarray | None = None


def quaternion_rotations(q_xyzw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rotations (n, 3, 3), norms (n,)) the readers make of quaternions [x y z w] as read (normalised as GTSAM)."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        q, norm = rot.normalise_quaternion(q_xyzw)
        return rot.quaternion_to_matrix(q), norm


def matrix_rotations(c: np.ndarray) -> np.ndarray:
    """The rotations (n, 3, 3) the KITTI reader makes of matrices as read: as read where orthonormal to
    ``EXACT``, else the nearest rotation (SVD)."""
    with np.errstate(over="ignore", invalid="ignore"):
        dev = np.abs(np.swapaxes(c, 1, 2) @ c - np.eye(3)).max(axis=(1, 2))
    out = np.array(c, dtype=float)
    fix = np.nonzero(np.isfinite(dev) & (dev > EXACT))[0]
    if fix.size:
        out[fix] = rot.nearest_rotation(c[fix])
    return out


def planar_quaternions(theta: np.ndarray) -> np.ndarray:
    """Quaternions [0 0 sin(theta/2) cos(theta/2)] (n, 4) of rotations about z by theta, w >= 0."""
    half = 0.5 * np.asarray(theta, dtype=float)
    q = np.zeros(half.shape + (4,))
    q[..., 2], q[..., 3] = np.sin(half), np.cos(half)
    return np.where(q[..., 3:4] < 0.0, -q, q)


def source_fields(traj: Trajectory) -> Fields | None:
    """The fields of every pose's source line (see the module notes), or None (no text to take them from)."""
    if traj.format == "g2o":
        return _g2o_fields(traj)
    rows = _source_rows(traj)
    if rows is None:
        return None
    cells = _cells(rows, {"tum": 8, "kitti": 12}.get(traj.format), comma=traj.format == "euroc")
    values = None if cells is None or cells.shape[1] < 8 else _floats(cells)
    if values is None:
        return None
    fields = _pose_fields(traj, traj.format, cells, values)
    if traj.format == "tum":
        return replace(fields, time=cells[:, 0])
    if traj.format == "euroc" and cells.shape[1] > 8:
        cols = traj.columns
        fits = cols is not None and cols.shape == (len(traj), cells.shape[1] - 8)
        c_ok = (values[:, 8:] == cols).all(axis=1) if fits else None
        return replace(fields, columns=cells[:, 8:], c_ok=c_ok)
    return fields


def _cells(rows: list[str], width: int | None, comma: bool = False) -> np.ndarray | None:
    """(n, width) object: the fields of the lines ``rows``, blank- or comma-separated, split in one go
    (``width`` None: the first line's count); None if they do not come to ``width`` a line.  (A line with
    more fields and one with fewer would come out shifted: the callers check every field's value.)"""
    text = " ".join(rows)
    if comma:
        width = width or rows[0].count(",") + 1
        text = text.replace(",", " ")
    toks = text.split()
    if not rows or not width or len(toks) != len(rows) * width:
        return None
    return np.array(toks, dtype=object).reshape(len(rows), width)


def _floats(cells: np.ndarray) -> np.ndarray | None:
    """The cells as floats (every one a number the reader took), or None if one is not."""
    try:
        return cells.astype(float)
    except (ValueError, TypeError):
        return None


def _source_rows(traj: Trajectory) -> list[str] | None:
    """Each pose's line of the text read, or None (no text, or the lines do not fit)."""
    src, lines = traj.text_lines, traj.lines
    if src is None or lines is None or len(lines) != len(traj) or not len(traj):
        return None
    at = np.asarray(lines, dtype=np.int64) - 1
    if at.min() < 0 or at.max() >= src.num_lines:
        return None
    return src.lines(at.tolist())


def _pose_fields(traj: Trajectory, layout: str, cells: np.ndarray, values: np.ndarray) -> Fields:
    """Translation and rotation fields of a layout (see _LAYOUT), checked against the poses."""
    ti, ri = _LAYOUT[layout]
    poses = traj.poses
    n = len(traj)
    translation = np.full((n, 3), None, dtype=object)
    t_ok = np.zeros((n, 3), dtype=bool)
    translation[:, : len(ti)] = cells[:, list(ti)]
    t_ok[:, : len(ti)] = values[:, list(ti)] == poses[:, : len(ti), 3]
    if layout == "kitti":
        c = matrix_rotations(values[:, list(ri)].reshape(n, 3, 3))
        return Fields(translation, t_ok, cells[:, list(ri)], (c == poses[:, :3, :3]).all(axis=(1, 2)), MATRIX)
    if layout == "g2o2":
        se2 = rot.se2_to_matrix(values[:, 2:5])
        lifted = np.zeros((n, 3, 3))
        lifted[:, :2, :2], lifted[:, 2, 2] = se2[:, :2, :2], 1.0
        text = np.array([list(map(float.__repr__, q)) for q in planar_quaternions(values[:, 4]).tolist()], dtype=object)
        same = (lifted == poses[:, :3, :3]).all(axis=(1, 2))
        return Fields(translation, t_ok, text.reshape(n, 4), same, QUATERNION)
    c, norms = quaternion_rotations(values[:, list(ri)])
    return Fields(
        translation, t_ok, cells[:, list(ri)], (c == poses[:, :3, :3]).all(axis=(1, 2)), QUATERNION, norms=norms
    )


def _g2o_fields(traj: Trajectory) -> Fields | None:
    """The fields of a g2o trajectory's VERTEX lines (VERTEX3 lines give their translation only)."""
    graph = traj.graph
    src = getattr(graph, "source_text", None)
    lines = getattr(graph, "vertex_lines", None)
    if src is None or lines is None or len(lines) != len(traj) or not len(traj):
        return None
    at = np.asarray(lines, dtype=np.int64) - 1
    if at.min() < 0 or at.max() >= src.num_lines:
        return None
    cells = _cells([src.line(k) for k in at.tolist()], 5 if graph.dim == 2 else 9)
    values = None if cells is None else _floats(cells[:, 2:])
    if values is None:
        return None
    values = np.concatenate([np.zeros((len(traj), 2)), values], axis=1)
    fields = _pose_fields(traj, "g2o2" if graph.dim == 2 else "g2o3", cells, values)
    if graph.dim == 3:
        quat = np.char.endswith(np.asarray(graph.vertex_tags, dtype=str), ":QUAT")
        fields = replace(fields, r_ok=fields.r_ok & quat, norms=np.where(quat, fields.norms, 1.0))
    return fields


# ------------------------------------------------------------------- times ---


def seconds_texts(
    traj: Trajectory, side: Sequence[str] | None = None, fields: Fields | None = None
) -> tuple[list[str], np.ndarray]:
    """(the time of each pose in seconds as text, (n,) bool where that text is the source's own).

    The source's own: EuRoC's nanoseconds as exact decimals (trailing zeros dropped), the line of the
    timestamps file ``side`` (the texts of ``read_timestamps``), or TUM's time field (``fields``, from
    source_fields, else taken from the text), each where it still reads as the trajectory's time;
    elsewhere ``repr`` of the float seconds.
    """
    n = len(traj)
    if traj.stamps_ns is not None and len(traj.stamps_ns) == n:
        return [_ns_seconds(v) for v in traj.stamps_ns.tolist()], np.ones(n, dtype=bool)
    given = np.array(side, dtype=object) if side is not None and len(side) == n else None
    if given is None and traj.format == "tum":
        fields = fields if fields is not None else source_fields(traj)
        given = fields.time if fields is not None else None
    values = _floats(given) if given is not None else None
    if values is None:
        return [repr(v) for v in traj.timestamps.tolist()], np.zeros(n, dtype=bool)
    own = values == traj.timestamps
    return [g if ok else repr(v) for g, v, ok in zip(given.tolist(), traj.timestamps.tolist(), own.tolist())], own


def _ns_seconds(ns: int) -> str:
    """Integer nanoseconds as the exact decimal seconds, trailing zeros dropped (one decimal kept)."""
    sign, ns = ("-", -ns) if ns < 0 else ("", ns)
    return f"{sign}{ns // _NS}." + (f"{ns % _NS:09d}".rstrip("0") or "0")


def nanoseconds(
    traj: Trajectory, side: Sequence[str] | None = None, fields: Fields | None = None
) -> tuple[list[int], int]:
    """(EuRoC's integer nanoseconds of each pose, how many of the source's own time texts had digits
    beyond the nanosecond and were rounded to the nearest one).

    The nanoseconds read, else the decimal text of the seconds (``seconds_texts``) exactly; ValueError for
    a time that int64 nanoseconds cannot hold.
    """
    if traj.stamps_ns is not None and len(traj.stamps_ns) == len(traj):
        return traj.stamps_ns.tolist(), 0
    far = np.nonzero(~(np.abs(traj.timestamps) < 9.2e9))[0]
    if far.size:
        raise ValueError(f"cannot write time {traj.timestamps[far[0]]!r} s as int64 nanoseconds (pose {far[0]})")
    texts, own = seconds_texts(traj, side, fields)
    ns = [_plain_ns(t) for t in texts]
    rounded = 0
    for k in [k for k, v in enumerate(ns) if v is None]:
        with localcontext(prec=80):  # exact for any time text of up to 70 digits
            exact = Decimal(texts[k] if _DECIMAL.match(texts[k]) else repr(float(texts[k]))).scaleb(9)
        ns[k] = int(exact.to_integral_value())
        rounded += bool(own[k] and exact != ns[k])
    return ns, rounded


def _plain_ns(text: str) -> int | None:
    """The nanoseconds of a plain decimal of seconds with at most 9 decimals ('12', '-1.5', '.25'), else None."""
    m = _PLAIN.match(text)
    if m is None:
        return None
    sign, whole, frac = m.groups()
    if not (whole or frac):
        return None
    ns = int(whole or "0") * _NS + int((frac or "").ljust(9, "0"))
    return -ns if sign == "-" else ns


def int64s(tokens: list[str]) -> np.ndarray | None:
    """The tokens as int64 in one loadtxt call (digits and a sign only), or None if one is not."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ns = np.loadtxt(tokens, dtype=np.int64, comments=None, ndmin=1)
    except (ValueError, OverflowError):
        return None
    return ns if ns.shape == (len(tokens),) else None
