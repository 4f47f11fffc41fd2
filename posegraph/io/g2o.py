"""g2o pose graphs in and out, without loss.

Tags read, with the meaning ``gtsam.readG2o`` gives them (``is3D=True`` for
the 3D tags, ``is3D=False`` for the 2D ones), fields after the tag:

=================  ==========================================  =====================================
tag                fields                                      information (upper triangle, by rows)
=================  ==========================================  =====================================
VERTEX_SE3:QUAT    id x y z qx qy qz qw
VERTEX3            id x y z roll pitch yaw                     (C = Rz(yaw) Ry(pitch) Rx(roll))
VERTEX_SE2         id x y theta
VERTEX2            id x y theta
EDGE_SE3:QUAT      i j x y z qx qy qz qw  + 21                 order [x y z, rot]: ours; GTSAM swaps blocks
EDGE3              i j x y z roll pitch yaw  + 21              taken by GTSAM as it stands, i.e. in
                                                               GTSAM's order [rot, x y z]; we swap blocks
EDGE_SE2, EDGE2    i j x y theta  + 6                          order [x y theta] (both orders agree)
FIX                id [id ...]                                 vertices held fixed
=================  ==========================================  =====================================

Quaternions are normalised exactly as GTSAM does (``1/sqrt(w w + x x + y y
+ z z)``); within 1e-5 of unit norm silently (6-digit files are off by about
1e-6), up to 1e-2 with a warning, beyond that the line is refused.  No
information block is scaled.  The measurement of an edge ``i j`` is
``Z = T_i^-1 T_j`` and its information weighs ``log(Z^-1 T_i^-1 T_j)``; in
the graph it is stored in the sheet's order ``[rho, phi]`` (3D) or
``[x, y, theta]`` (2D), see ``posegraph.graph``.

Everything else is kept: comments, blank lines, FIX lines and lines with any
other tag (landmarks, parameters, ...) go to ``PoseGraph.extra`` as written
(without their line ends) with their line numbers and are written back in
place; lines with other tags are also named in a warning.  CRLF and CR line
ends (mixed, too), tabs, a UTF-8 byte-order mark and gzip-compressed files are
accepted.  The text itself is kept as well (``PoseGraph.source_text``: the
text, its line offsets and the ids each line names), for the writer.

Every malformed line raises :class:`posegraph.errors.InputError` naming the
file, the line and the reason: wrong field count, a field that is not a
number, NaN or infinity, an id that is not a non-negative integer or is
2^53 or more ("id too large": ids are read as doubles, exact below 2^53), an
information matrix that is not symmetric positive definite or has an entry
above 1e30 (``posegraph.graph.model.INFORMATION_MAX``), a quaternion far
from unit norm, a duplicate vertex id, an edge from a vertex to itself, a FIX
of an unknown vertex, 2D and 3D tags in one file, a file with no vertices or
edges.  Edges to vertices without a VERTEX line (``missing=``):

- ``"auto"`` (default): a file with no VERTEX line at all (CSAIL, manhattan,
  GTSAM's sphere2500.txt) has all its poses composed from the edges; a file
  with VERTEX lines that has an edge to an unknown vertex is refused;
- ``"compose"``: unknown vertices are always composed from the edges;
- ``"error"``: an edge to an unknown vertex is always refused.

Composed poses follow a spanning tree: the earliest edge in the file that
reaches a vertex from the vertices already placed, from the given vertices
(or, in a file without any, from the first vertex at the identity) -- the
tree ``gtsam.readG2o`` composes along for files whose edges come in odometry
order.  A disconnected graph is read with a warning naming its components;
its gauge policy is one fixed pose per component
(``PoseGraph.gauge_vertices``).

Where this reader and ``gtsam.readG2o`` part (same graph, same cost, but):
GTSAM stops reading in silence at a malformed line (its ``sphere_smallnoise.graph``,
whose EDGE3 lines carry no information, gives one factor) -- here it is an
error; GTSAM's 3D reader skips FIX lines and leaves vertices without a
VERTEX line out of the initial values, its 2D reader puts a vertex first
seen as an edge's start at the identity -- here both are composed along the
tree.  Note that TORO's own documentation puts translation first in EDGE3's
information; GTSAM (and so this reader) takes the numbers in its own order,
rotation first.  Ids may be written as integral floats (``7.0`` is read as 7).

The reader groups lines by tag and converts each group with one
``numpy.loadtxt`` call; the line at fault is looked for only on the error path.

The writer copies every line it does not change from the text read, byte for
byte: edges, FIX lines, comments, unknown tags, blank lines, tabs and runs of
blanks, each line's own line end (LF, CRLF, CR), the byte-order mark.  A
vertex line is copied when the vertex's pose is the one its numbers give (so
an unmoved vertex keeps its line), an edge line when its measurement, its
information and both vertex ids are the ones read, a kept line when its text
is unchanged; the record of each vertex and edge (``vertex_lines``,
``vertex_tags``, ``vertex_params`` and the edge ones) must travel with it, or
be dropped.  Everything else (moved poses, edges changed by the caller with
``dataclasses.replace``, renumbered ids, a FIX line that no longer says what
``PoseGraph.fixed`` says, vertices composed from the edges, added lines) is
written from the arrays, single-spaced, every float as ``repr`` (the shortest
string that reads back to the same double, at most 17 significant digits), in
place of the line it replaces and with that line's line end (a new line gets
the file's first line end).  Lines the graph no longer holds (edges removed
together with their records) are left out.  The output ends with a line end
exactly when the input did.  So writing a graph back unchanged gives the bytes
read (a gzip file is compressed anew), ``optimize`` changes VERTEX lines only,
and read -> write -> read is bit-exact.  A graph built in memory (no
``source_text``) is written with LF line ends.  ``write_g2o`` writes to a
temporary file in the target directory and renames it, so a failure leaves
nothing half-written behind.
"""

from __future__ import annotations

import gzip
import math
import os
import re
import warnings
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, warn
from ..graph import PoseGraph, compose_from_edges, connected_components
from ..graph import information as info_modes
from ..graph.model import SourceText, information_problem
from ..lie import rotations as rot
from ..lie.charts import swap_matrix
from .atomic import write_bytes
from .text import Source, line_starts, load_text, split_lines

__all__ = [
    "read_g2o",
    "parse_g2o",
    "write_g2o",
    "format_g2o",
    "encode_g2o",
    "file_information",
    "params_to_information",
    "information_to_params",
    "params_to_poses",
    "poses_to_params",
    "TAGS",
    "QUAT_SILENT",
    "QUAT_MAX",
    "ID_LIMIT",
]


QUAT_SILENT = 1e-5  # |norm - 1| up to this: normalised without a word (rounding in the file)
QUAT_MAX = 1e-2  # beyond this: refused; in between: normalised with a warning
ID_LIMIT = 2**53  # ids are read as doubles: every integer below this is exact
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|nan|inf|infinity)\Z", re.I | re.A)


@dataclass(frozen=True)
class Tag:
    """A g2o line type: ``ids`` ids, then the pose (``pose``: quat, rpy or se2), then the information."""

    name: str
    dim: int
    ids: int
    pose: str
    info: str | None = None  # None for vertices; "ours" or "gtsam": the order of the file's blocks

    @property
    def npose(self) -> int:
        return {"quat": 7, "rpy": 6, "se2": 3}[self.pose]

    @property
    def ninfo(self) -> int:
        return 0 if self.info is None else (21 if self.dim == 3 else 6)

    @property
    def nfields(self) -> int:
        return self.ids + self.npose + self.ninfo

    def describe(self) -> str:
        parts = [f"{self.ids} id{'s' if self.ids > 1 else ''}", f"{self.npose} pose"]
        if self.ninfo:
            parts.append(f"{self.ninfo} information")
        return ", ".join(parts)


TAGS: dict[str, Tag] = {
    t.name: t
    for t in (
        Tag("VERTEX_SE3:QUAT", 3, 1, "quat"),
        Tag("VERTEX3", 3, 1, "rpy"),
        Tag("VERTEX_SE2", 2, 1, "se2"),
        Tag("VERTEX2", 2, 1, "se2"),
        Tag("EDGE_SE3:QUAT", 3, 2, "quat", "ours"),
        Tag("EDGE3", 3, 2, "rpy", "gtsam"),
        Tag("EDGE_SE2", 2, 2, "se2", "ours"),
        Tag("EDGE2", 2, 2, "se2", "ours"),
    )
}
DEFAULT_VERTEX = {3: "VERTEX_SE3:QUAT", 2: "VERTEX_SE2"}
DEFAULT_EDGE = {3: "EDGE_SE3:QUAT", 2: "EDGE_SE2"}
_POSE_WIDTH = {3: 7, 2: 3}  # columns of vertex_params; edge_params add 21 or 6 information columns


# ------------------------------------------------------------------ reading ---


def read_g2o(source: Source, *, missing: str = "auto", name: str | None = None, information: str = "clip") -> PoseGraph:
    """Read a g2o file (path, or its content as bytes or as a str with a newline) -> PoseGraph.

    ``missing`` says what to do with edges to vertices that have no VERTEX
    line (see the module notes); ``name`` is used in messages instead of the path;
    ``information`` how to read information matrices that are not positive definite
    (``posegraph.graph.information.MODES``; the file's text is written back unchanged).
    Raises InputError (one line: path, line, reason) for anything it cannot read.
    """
    text, label = load_text(source, name, "g2o file")
    return parse_g2o(text, name=label, missing=missing, information=information)


def parse_g2o(text: str, *, name: str = "<string>", missing: str = "auto", information: str = "clip") -> PoseGraph:
    """Parse g2o text (see read_g2o); ``name`` is the file name used in messages."""
    if missing not in ("auto", "compose", "error"):
        raise ValueError(f"missing must be 'auto', 'compose' or 'error', not {missing!r}")
    mode = information  # how to read matrices that are not positive definite
    if "\x00" in text:
        raise InputError(name, text.count("\n", 0, text.index("\x00")) + 1, "NUL byte: binary data, not a g2o file")
    lines, plines = split_lines(text)
    groups, fix_k, extra_k, others = _classify(plines)
    present = [t for t, ks in groups.items() if ks]
    if not present:
        kept = f"; {sum(others.values())} lines with other tags ({_tag_list(others)})" if others else ""
        raise InputError(name, None, f"no pose vertices or edges: empty graph{kept}")
    dim = _dimension(name, groups, present)
    parsed = _parse_groups(name, groups, present, plines)
    notes: list[str] = []

    vtags = [t for t in present if TAGS[t].ids == 1]
    etags = [t for t in present if TAGS[t].ids == 2]
    v_k, v_tag, v_arr = _stack(groups, parsed, vtags, dim, vertex=True)
    e_k, e_tag, e_arr = _stack(groups, parsed, etags, dim, vertex=False)
    vid = v_arr[:, 0].astype(np.int64)
    v_params = v_arr[:, 1:]
    ei_id = e_arr[:, 0].astype(np.int64)
    ej_id = e_arr[:, 1].astype(np.int64)
    e_params = e_arr[:, 2:]
    width = _POSE_WIDTH[dim]

    problems: list[tuple[int, str]] = []
    poses, v_norm = params_to_poses(v_tag, v_params, dim)
    measured, e_norm = params_to_poses(e_tag, e_params[:, :width], dim)
    read = params_to_information(e_tag, e_params[:, width:], dim)
    _check_quaternions(v_k, v_norm, e_k, e_norm, problems, notes)
    information, repaired, note = _read_information(name, read, mode, e_k, e_arr[:, :2], e_params[:, width:])
    notes += [note] if note else []
    _check_information(e_k, e_tag, e_params[:, width:], information, problems)
    loops = np.nonzero(ei_id == ej_id)[0]
    if loops.size:
        problems.append((e_k[loops[0]], f"edge from vertex {ei_id[loops[0]]} to itself"))
    _check_duplicates(v_k, vid, problems)
    edge_i, edge_j, unknown = _index_edges(vid, ei_id, ej_id)
    all_ids = vid
    if unknown.size and (missing == "error" or (missing == "auto" and vid.size)):
        first = int(unknown[0])
        bad = ei_id[first] if edge_i[first] < 0 else ej_id[first]
        problems.append(
            (
                e_k[first],
                f"edge refers to vertex {bad}, which has no VERTEX line "
                "(read with missing='compose' to compose its pose from the edges)",
            )
        )
    elif unknown.size:
        all_ids = _with_missing_ids(vid, ei_id, ej_id)
    fixed = _parse_fix(fix_k, plines, all_ids, problems)
    if problems:
        line, reason = min(problems)
        raise InputError(name, line + 1, reason)

    source_text = _source_text(text, lines, v_k, vid, e_k, ei_id, ej_id)
    n_read = vid.size
    composed: tuple[int, ...] = ()
    if unknown.size:
        vid = all_ids
        edge_i, edge_j, _ = _index_edges(vid, ei_id, ej_id)
        new_tag = np.full(vid.size - n_read, DEFAULT_VERTEX[dim])
        # composed poses are rounded through the file's parameters, so that they read back bit-exact
        new_params = poses_to_params(
            new_tag, compose_from_edges(poses, vid.size, edge_i, edge_j, measured)[n_read:], dim
        )
        poses = np.concatenate([poses, params_to_poses(new_tag, new_params, dim)[0]])
        composed = tuple(range(n_read, vid.size))
        notes.append(_composed_note(vid[n_read:], dim, n_read))
        v_k = np.concatenate([v_k, np.full(len(composed), -1)])
        v_tag = np.concatenate([v_tag, new_tag])
        v_params = np.concatenate([v_params, new_params])

    labels = connected_components(vid.size, edge_i, edge_j)
    if labels.size and labels.max() > 0:
        notes.append(_components_note(labels, vid, fixed))
    if others:
        first = min(k for k in extra_k if (plines[k].split(None, 1) or [""])[0] in others)
        notes.append(
            f"kept {sum(others.values())} lines with tags this toolkit does not optimise "
            f"({_tag_list(others)}; first at line {first + 1}); they are written back verbatim"
        )
    for note in notes:
        warn(f"{name}: {note}", stacklevel=3)
    return PoseGraph(
        dim=dim,
        ids=vid,
        poses=poses,
        edge_i=edge_i,
        edge_j=edge_j,
        measured=measured,
        information=information,
        fixed=fixed,
        edge_lines=e_k + 1,
        extra=tuple((k + 1, lines[k]) for k in extra_k),
        initialised_from_edges=composed,
        source=name,
        vertex_lines=v_k + 1,
        vertex_tags=v_tag,
        vertex_params=v_params,
        edge_tags=e_tag,
        edge_params=e_params,
        warnings=tuple(f"{name}: {note}" for note in notes),
        information_mode=mode,
        repaired=repaired,
        source_text=source_text,
    )


def _source_text(text, lines, v_k, vid, e_k, ei_id, ej_id) -> SourceText:
    """The text with its line offsets and the ids each vertex and edge line names, for the writer."""
    ids = np.full((len(lines), 2), -1, dtype=np.int64)
    ids[v_k, 0] = vid
    ids[e_k, 0] = ei_id
    ids[e_k, 1] = ej_id
    return SourceText(text, line_starts(text, lines), ids)


def _classify(plines: list[str]) -> tuple[dict[str, list[int]], list[int], list[int], Counter]:
    """Line indices by known tag, FIX lines, lines kept verbatim, counts of other tags."""
    groups: dict[str, list[int]] = {t: [] for t in TAGS}
    get = groups.get
    slow = []
    for k, line in enumerate(plines):
        g = get(line.partition(" ")[0])
        if g is None:
            slow.append(k)
        else:
            g.append(k)
    fix, extra, others, resort = [], [], Counter(), set()
    for k in slow:
        s = plines[k].strip()
        if not s or s[0] == "#":  # blank lines and comments
            extra.append(k)
            continue
        tag = s.split(None, 1)[0]
        if tag in groups:  # leading blanks, or nothing after the tag
            plines[k] = s
            groups[tag].append(k)
            resort.add(tag)
        elif tag == "FIX":
            fix.append(k)
            extra.append(k)
        else:
            others[tag] += 1
            extra.append(k)
    for tag in resort:
        groups[tag].sort()
    return groups, fix, extra, others


def _tag_list(counts: Counter) -> str:
    items = [f"{tag} x{n}" for tag, n in counts.most_common(6)]
    return ", ".join(items) + (", ..." if len(counts) > 6 else "")


def _dimension(name: str, groups: dict[str, list[int]], present: list[str]) -> int:
    first = min(present, key=lambda t: groups[t][0])
    dim = TAGS[first].dim
    other = [t for t in present if TAGS[t].dim != dim]
    if other:
        t = min(other, key=lambda t: groups[t][0])
        raise InputError(
            name,
            groups[t][0] + 1,
            f"{t} is a {TAGS[t].dim}D tag but line {groups[first][0] + 1} ({first}) is {dim}D; "
            "a file holds either a 2D or a 3D graph",
        )
    return dim


def _parse_groups(name: str, groups, present, plines) -> dict[str, np.ndarray]:
    parsed, errors = {}, []
    for t in present:
        try:
            parsed[t] = _parse_group(name, TAGS[t], groups[t], plines)
        except InputError as exc:
            errors.append(exc)
    if errors:
        raise min(errors, key=lambda e: e.line)
    return parsed


def _ids_ok(ids: np.ndarray) -> bool:
    return bool(np.all((ids >= 0) & (ids < ID_LIMIT) & (ids == np.floor(ids))))


def _parse_group(name: str, tag: Tag, ks: list[int], plines: list[str]) -> np.ndarray:
    """(len(ks), tag.nfields) numbers of the lines ks, all checked; one loadtxt call on the good path."""
    cut = len(tag.name)
    rows = [plines[k][cut:] for k in ks]
    arr = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = np.loadtxt(rows, dtype=float, comments=None, ndmin=2)
    except ValueError:
        pass
    if (
        arr is None
        or arr.shape != (len(ks), tag.nfields)
        or not np.isfinite(arr).all()
        or not _ids_ok(arr[:, : tag.ids])
    ):
        arr = _parse_slow(name, tag, ks, rows)
    return arr


def _parse_slow(name: str, tag: Tag, ks: list[int], rows: list[str]) -> np.ndarray:
    """Line-by-line parse: raises InputError at the first bad line, else returns the numbers."""
    out = np.empty((len(ks), tag.nfields))
    for r, (k, row) in enumerate(zip(ks, rows)):
        toks = row.split()
        if len(toks) != tag.nfields:
            raise InputError(
                name,
                k + 1,
                f"{tag.name} needs {tag.nfields} fields after the tag ({tag.describe()}), found {len(toks)}",
            )
        for c, tok in enumerate(toks):
            if not _NUMBER.match(tok):
                raise InputError(name, k + 1, f"{tag.name} field {c + 1} ({_show(tok)}) is not a number")
        vals = [float(tok) for tok in toks]
        for c, v in enumerate(vals):
            if not math.isfinite(v):
                raise InputError(name, k + 1, f"{tag.name} field {c + 1} ({_show(toks[c])}) is not finite")
        for c in range(tag.ids):
            v = vals[c]
            if v >= ID_LIMIT:
                raise InputError(name, k + 1, f"{tag.name} field {c + 1} ({_show(toks[c])}): {_ID_TOO_LARGE}")
            if not (0 <= v and v == math.floor(v)):
                raise InputError(
                    name,
                    k + 1,
                    f"{tag.name} field {c + 1} ({_show(toks[c])}) is not a vertex id (a non-negative integer)",
                )
        out[r] = vals
    return out


_ID_TOO_LARGE = "id too large (limit 2^53 = 9007199254740992: ids are read as doubles, exact below it)"


def _show(tok: str) -> str:
    return repr(tok if len(tok) <= 24 else tok[:21] + "...")


def _stack(groups, parsed, tags, dim, vertex):
    """(0-based lines, tags, numbers [ids, params]) of all lines of the given tags, in file order.

    Parameters are padded with NaN to the common layout: vertices ``(n, 7)``
    ``[x y z qx qy qz qw]`` or ``[x y z roll pitch yaw nan]`` in 3D, ``[x y theta]`` in 2D;
    edges add the file's 21 or 6 information numbers after them.
    """
    ids = 1 if vertex else 2
    width = ids + _POSE_WIDTH[dim] + (0 if vertex else (21 if dim == 3 else 6))
    if not tags:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype="<U15"), np.zeros((0, width))
    ks, names, arrs = [], [], []
    for t in tags:
        spec, arr = TAGS[t], parsed[t]
        if arr.shape[1] != width:  # rpy tags: one column fewer than a quaternion
            full = np.full((arr.shape[0], width), np.nan)
            full[:, : ids + spec.npose] = arr[:, : ids + spec.npose]
            full[:, ids + _POSE_WIDTH[dim] :] = arr[:, ids + spec.npose :]
            arr = full
        ks.append(np.asarray(groups[t], dtype=np.intp))
        names.append(np.full(arr.shape[0], t, dtype="<U15"))
        arrs.append(arr)
    if len(tags) == 1:
        return ks[0], names[0], arrs[0]
    k = np.concatenate(ks)
    order = np.argsort(k, kind="stable")
    return k[order], np.concatenate(names)[order], np.concatenate(arrs)[order]


# --------------------------------------------------------- params <-> arrays ---


def params_to_poses(tags: np.ndarray, params: np.ndarray, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """(poses (n, d+1, d+1), quaternion norms (n,), 1 where none) from file parameters (n, 7 or 3)."""
    n = params.shape[0]
    norms = np.ones(n)
    if dim == 2:
        return rot.se2_to_matrix(params[:, :3]), norms
    poses = np.empty((n, 4, 4))
    quat = np.char.endswith(tags, ":QUAT") if n else np.zeros(0, dtype=bool)
    if quat.all():
        q, norms = rot.normalise_quaternion(params[:, 3:7])
        return rot.homogeneous(rot.quaternion_to_matrix(q), params[:, :3]), norms
    q, norms[quat] = rot.normalise_quaternion(params[quat, 3:7])
    poses[quat] = rot.homogeneous(rot.quaternion_to_matrix(q), params[quat, :3])
    poses[~quat] = rot.homogeneous(rot.rpy_to_matrix(params[~quat, 3:6]), params[~quat, :3])
    return poses, norms


def file_information(graph: PoseGraph) -> np.ndarray:
    """(m, k, k) the information matrices as the file wrote them, before any ``information`` mode
    repaired them (the graph's own where it was not read from a file)."""
    width = _POSE_WIDTH[graph.dim]
    if graph.edge_params is None or graph.edge_tags is None:
        return graph.information
    return params_to_information(graph.edge_tags, graph.edge_params[:, width:], graph.dim)


def params_to_information(tags: np.ndarray, upper: np.ndarray, dim: int) -> np.ndarray:
    """Information (m, k, k) in our order from the file's upper triangles (m, k(k+1)/2).

    EDGE_SE3:QUAT, EDGE_SE2 and EDGE2 are in our order already; EDGE3's numbers
    are in GTSAM's order [rot, trans] (as GTSAM's load3D takes them) and are
    block-swapped into ours.
    """
    k = 6 if dim == 3 else 3
    rows, cols = np.triu_indices(k)
    info = np.empty((upper.shape[0], k, k))
    info[:, rows, cols] = upper
    info[:, cols, rows] = upper
    if dim == 3 and upper.shape[0]:
        swap = tags == "EDGE3"
        if swap.any():
            info[swap] = swap_matrix(info[swap])
    return info


def information_to_params(tags: np.ndarray, information: np.ndarray, dim: int) -> np.ndarray:
    """The file's upper triangles (m, 21 or 6) of information matrices (m, k, k) in our order."""
    k = 6 if dim == 3 else 3
    info = np.array(information, dtype=float)
    if dim == 3 and info.shape[0]:
        swap = tags == "EDGE3"
        info[swap] = swap_matrix(info[swap])
    rows, cols = np.triu_indices(k)
    return info[:, rows, cols]


def poses_to_params(tags: np.ndarray, poses: np.ndarray, dim: int) -> np.ndarray:
    """File parameters (n, 7 or 3) of poses (n, d+1, d+1); NaN-padded for roll-pitch-yaw tags."""
    if dim == 2:
        return rot.matrix_to_se2(poses)
    out = np.full((poses.shape[0], 7), np.nan)
    out[:, :3] = poses[:, :3, 3]
    quat = np.char.endswith(tags, ":QUAT") if poses.shape[0] else np.zeros(0, dtype=bool)
    out[quat, 3:7] = rot.matrix_to_quaternion(poses[quat, :3, :3])
    out[~quat, 3:6] = rot.matrix_to_rpy(poses[~quat, :3, :3])
    return out


# ------------------------------------------------------------------- checks ---


def _check_quaternions(v_k, v_norm, e_k, e_norm, problems, notes) -> None:
    ks = np.concatenate([v_k, e_k])
    dev = np.abs(np.concatenate([v_norm, e_norm]) - 1.0)
    bad = np.nonzero(~(dev <= QUAT_MAX))[0]
    if bad.size:
        b = bad[np.argmin(ks[bad])]
        problems.append(
            (
                ks[b],
                f"quaternion norm {np.concatenate([v_norm, e_norm])[b]:.6g} is far from 1 "
                f"(more than {QUAT_MAX:g} off): not a rotation",
            )
        )
        return
    off = np.nonzero(dev > QUAT_SILENT)[0]
    if off.size:
        notes.append(
            f"{off.size} quaternions were off unit norm by more than {QUAT_SILENT:g} "
            f"(up to {dev[off].max():.3g}, first at line {ks[off].min() + 1}); normalised, as GTSAM does"
        )


def _read_information(
    name: str, read: np.ndarray, mode: str, e_k: np.ndarray, ends: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray, str | None]:
    """(the information as ``mode`` reads it, the edges repaired, the warning or None).

    ``strict`` refuses not positive definite matrices (the count, the first five lines, the likely
    cause); a matrix with no positive eigenvalue, or not finite, is left to ``_check_information``.
    """
    info_modes.check_mode(mode)
    finite = np.isfinite(read).all(axis=(1, 2))
    diagnosis = info_modes.diagnose(np.where(finite[:, None, None], read, 0.0))
    broken = diagnosis.broken
    broken = broken[finite[broken]]
    if mode == "strict" and broken.size:
        raise InputError(name, int(e_k[broken[0]]) + 1, _broken_summary(read, broken, e_k, ends, upper, "strict"))
    if not finite.all() or diagnosis.empty.size or mode == "strict":
        return read, np.zeros(0, dtype=np.intp), None
    empty = info_modes.empty_blocks(read) if mode in ("block-diagonal", "isotropic") else []
    if len(empty):
        raise InputError(
            name,
            int(e_k[empty[0]]) + 1,
            f"--information {mode}: a diagonal block of the information matrix has no positive eigenvalue "
            f"(no information to read; {len(empty)} such matrices); --information clip reads the whole matrix",
        )
    repaired_all, _ = info_modes.repair(read, mode, broken=broken)  # clip: no second diagnosis
    note = _broken_summary(read, broken, e_k, ends, upper, mode) if broken.size else None
    return repaired_all, broken, note


def _broken_summary(
    read: np.ndarray, broken: np.ndarray, e_k: np.ndarray, ends: np.ndarray, upper: np.ndarray, mode: str
) -> str:
    """One line on the matrices that are not positive definite: how many, which kind of edge, the
    likely cause, the first lines, and what the mode did with them."""
    odometry = np.abs(ends[broken, 0] - ends[broken, 1]) == 1
    all_odometry = int(np.count_nonzero(np.abs(ends[:, 0] - ends[:, 1]) == 1))
    lines = ", ".join(str(int(k) + 1) for k in e_k[broken[:5]]) + (", ..." if broken.size > 5 else "")
    pairs = info_modes.cross_term_causes(read[broken])
    cause = f"; cross terms at {', '.join(f'({a}, {b})' for a, b in pairs)}" if pairs else ""
    if _toro_order(upper[broken[0]]):
        cause += f"; {_TORO_HINT}"
    done = {
        "strict": "refused (--information clip repairs them; block-diagonal and isotropic drop the cross terms)",
        "clip": f"repaired by clip (eigenvalues raised to {info_modes.FLOOR:g} lambda_max)",
        "block-diagonal": "read block-diagonal (cross terms dropped, blocks clipped)",
        "isotropic": "read isotropic, as every edge (SE-Sync's precisions)",
    }[mode]
    return (
        f"{broken.size} of {len(read)} information matrices are not positive definite "
        f"({np.count_nonzero(odometry)} of {all_odometry} odometry edges, {np.count_nonzero(~odometry)} of "
        f"{len(read) - all_odometry} loop closures{cause}; lines {lines}): {done}"
    )


_TORO_HINT = (
    "the numbers look like TORO's order (xx xy yy tt xt yt), but this tag is read "
    "in g2o's order (xx xy xt yy yt tt), as gtsam.readG2o reads it"
)


def _toro_order(u: np.ndarray) -> bool:
    """Whether a 2D upper triangle (6,) looks like TORO's order read as g2o's: xx, yy, tt set, no cross terms."""
    return u.size == 6 and bool(u[0] and u[2] and u[3] and not (u[1] or u[4] or u[5]))


def _check_information(e_k, e_tag, upper, information, problems) -> None:
    """The first edge whose information is not usable (``posegraph.graph.model.information_problem``)."""
    found = information_problem(information, symmetric=True)
    if found is None:
        return
    r, reason = found
    if "definite" in reason and _toro_order(upper[r]):
        reason += f"; {_TORO_HINT}"
    problems.append((e_k[r], f"{e_tag[r]}: {reason}"))


def _check_duplicates(v_k, vid, problems) -> None:
    if vid.size < 2:
        return
    order = np.argsort(vid, kind="stable")
    s = vid[order]
    dup = np.nonzero(s[1:] == s[:-1])[0]
    if dup.size:
        later = order[dup + 1]
        pick = np.argmin(v_k[later])
        second = later[pick]
        first = order[np.searchsorted(s, vid[second])]
        problems.append((v_k[second], f"vertex id {vid[second]} is defined twice (first at line {v_k[first] + 1})"))


def _index_edges(vid, ei_id, ej_id):
    """(edge_i, edge_j) indices into vid (-1 where unknown), and the edges with an unknown end."""
    order = np.argsort(vid, kind="stable")
    s = vid[order]

    def find(x):
        if not s.size:
            return np.full(x.shape, -1, dtype=np.intp)
        pos = np.minimum(np.searchsorted(s, x), s.size - 1)
        return np.where(s[pos] == x, order[pos], -1).astype(np.intp)

    edge_i, edge_j = find(ei_id), find(ej_id)
    return edge_i, edge_j, np.nonzero((edge_i < 0) | (edge_j < 0))[0]


def _with_missing_ids(vid, ei_id, ej_id) -> np.ndarray:
    """The vertex ids followed by the ids only edges name, in order of first appearance."""
    both = np.stack([ei_id, ej_id], axis=1).ravel()
    new_ids, first = np.unique(both[~np.isin(both, vid)], return_index=True)
    return np.concatenate([vid, new_ids[np.argsort(first)]])


def _parse_fix(fix_k: list[int], plines: list[str], vid: np.ndarray, problems) -> tuple[int, ...]:
    """Sorted indices of the vertices named by FIX lines; a bad FIX line goes to ``problems``."""
    if not fix_k:
        return ()
    index = {v: k for k, v in enumerate(vid.tolist())}
    fixed = set()
    for k in fix_k:
        toks = plines[k].split()[1:]
        if not toks:
            problems.append((k, "FIX without a vertex id"))
        for tok in toks:
            if not (tok.isascii() and tok.isdigit()):
                problems.append((k, f"FIX field {_show(tok)} is not a vertex id (a non-negative integer)"))
            elif len(tok.lstrip("0")) > 16 or int(tok) >= ID_LIMIT:
                problems.append((k, f"FIX field {_show(tok)}: {_ID_TOO_LARGE}"))
            elif int(tok) not in index:
                problems.append((k, f"FIX refers to vertex {int(tok)}, which is not in the graph"))
            else:
                fixed.add(index[int(tok)])
                continue
            break
    return tuple(sorted(fixed))


def _composed_note(new_ids: np.ndarray, dim: int, n_read: int) -> str:
    shown = ", ".join(str(v) for v in new_ids[:5].tolist()) + (", ..." if new_ids.size > 5 else "")
    origin = "from the given vertices" if n_read else "from the first vertex at the identity"
    return (
        f"{new_ids.size} vertices have no VERTEX line (ids {shown}); their initial poses were composed "
        f"from the edges along a spanning tree (the earliest edge reaching each vertex), {origin}"
    )


def _components_note(labels: np.ndarray, vid: np.ndarray, fixed: tuple[int, ...]) -> str:
    count = np.bincount(labels)
    first = np.unique(labels, return_index=True)[1]
    shown = ", ".join(f"{c} pose{'s' if c > 1 else ''} from id {vid[f]}" for c, f in zip(count[:5].tolist(), first[:5]))
    more = ", ..." if count.size > 5 else ""
    return (
        f"the graph is disconnected: {count.size} components ({shown}{more}); "
        "gauge: one pose per component is held fixed (PoseGraph.gauge_vertices: its FIX vertex, "
        "else its first vertex)"
    )


# ------------------------------------------------------------------ writing ---


def format_g2o(graph: PoseGraph) -> str:
    """The g2o text of a graph (see the module notes): every line it can copy from the text read,
    byte for byte; the others written from the arrays, every float as ``repr``; in file order."""
    _check_finite(graph)
    dim = graph.dim
    n, m = graph.num_vertices, graph.num_edges
    src = graph.source_text if isinstance(graph.source_text, SourceText) else None
    vtags = _valid_tags(graph.vertex_tags, n, dim, vertex=True)
    etags = _valid_tags(graph.edge_tags, m, dim, vertex=False)
    vparams, vsame = _vertex_params(graph, vtags)
    eparams, esame = _edge_params(graph, etags)
    ids = np.asarray(graph.ids, dtype=np.int64)
    a, b = ids[graph.edge_i], ids[graph.edge_j]
    extra = _extra_lines(graph)

    vk, ek = _lines(graph.vertex_lines, n), _lines(graph.edge_lines, m)
    xk = np.array([line for line, _ in extra], dtype=float)
    homes = [_homes(src, k) for k in (vk, ek, xk)]
    copy = np.concatenate(
        [
            _copyable(src, homes[0], np.stack([ids, np.full(n, -1)], axis=1), vsame),
            _copyable(src, homes[1], np.stack([a, b], axis=1), esame),
            _copyable_extra(src, homes[2], extra),
        ]
    )
    texts: list[str | None] = [None] * copy.size
    for v in np.flatnonzero(copy[:n] < 0).tolist():
        tag = str(vtags[v])
        texts[v] = f"{tag} {ids[v]} " + " ".join(map(float.__repr__, vparams[v, : TAGS[tag].npose].tolist()))
    width = _POSE_WIDTH[dim]
    for e in np.flatnonzero(copy[n : n + m] < 0).tolist():
        tag = str(etags[e])
        row = eparams[e].tolist()
        texts[n + e] = f"{tag} {a[e]} {b[e]} " + " ".join(map(float.__repr__, row[: TAGS[tag].npose] + row[width:]))
    for x in np.flatnonzero(copy[n + m :] < 0).tolist():
        texts[n + m + x] = extra[x][1]
    order = _file_order(vk, ek, xk)
    return _assemble(src, order, copy, np.concatenate(homes), texts)


def _check_finite(graph: PoseGraph) -> None:
    for what, arr, ids in (
        ("pose", graph.poses, graph.ids),
        ("measurement", graph.measured, None),
        ("information", graph.information, None),
    ):
        bad = ~np.isfinite(arr.reshape(arr.shape[0], int(np.prod(arr.shape[1:])))).all(axis=1)
        if bad.any():
            where = f"vertex id {ids[np.argmax(bad)]}" if ids is not None else f"edge {np.argmax(bad)}"
            raise ValueError(f"cannot write a non-finite {what} ({where})")


def _homes(src: SourceText | None, lines: np.ndarray) -> np.ndarray:
    """0-based index of the source line each 1-based line number names, -1 where none."""
    if src is None or not lines.size:
        return np.full(lines.shape, -1, dtype=np.intp)
    k = lines - 1
    ok = (k == np.floor(k)) & (k >= 0) & (k < src.num_lines)
    return np.where(ok, k, -1).astype(np.intp)


def _copyable(src: SourceText | None, homes: np.ndarray, ids: np.ndarray, same: np.ndarray) -> np.ndarray:
    """The source line to copy for each vertex or edge, -1 where it must be written from the arrays:
    copied when its numbers are the ones read and its home line names the same ids."""
    if src is None or not homes.size:
        return np.full(homes.shape, -1, dtype=np.intp)
    read = src.ids[np.maximum(homes, 0)]
    return np.where((homes >= 0) & same & (read == ids).all(axis=1), homes, -1)


def _copyable_extra(src: SourceText | None, homes: np.ndarray, extra: list[tuple[float, str]]) -> np.ndarray:
    """The source line to copy for each kept line: its home line when the text is still the one read."""
    out = np.full(len(extra), -1, dtype=np.intp)
    if src is None:
        return out
    for x in np.flatnonzero(homes >= 0).tolist():
        if src.line(homes[x]).rstrip("\r\n") == extra[x][1]:
            out[x] = homes[x]
    return out


def _file_order(vk: np.ndarray, ek: np.ndarray, xk: np.ndarray) -> np.ndarray:
    """The order of the items [vertices, edges, kept lines] in the file: by line number; vertices
    without one after the last read vertex (or before the first edge), edges without one at the end."""
    vk, ek = vk.copy(), ek.copy()
    known = np.concatenate([vk[vk > 0], ek[ek > 0], xk[xk > 0]])
    if (vk <= 0).any():
        if (vk > 0).any():
            vk[vk <= 0] = vk[vk > 0].max() + 0.25
        else:
            vk[vk <= 0] = ek[ek > 0].min() - 0.5 if (ek > 0).any() else 0.0
    if (ek <= 0).any():
        ek[ek <= 0] = (known.max() if known.size else 0.0) + 0.5
    keys = np.concatenate([vk, ek, xk])
    kind = np.concatenate([np.zeros(vk.size), np.ones(ek.size), np.full(xk.size, 2.0)])
    return np.lexsort((np.arange(keys.size), kind, keys))


def _assemble(
    src: SourceText | None, order: np.ndarray, copy: np.ndarray, homes: np.ndarray, texts: list[str | None]
) -> str:
    """The file: runs of consecutive copied lines as one slice of the source text, the other items
    with the line end of their home line (the source's first line end for new lines; LF without a source).
    The output ends with a line end exactly when the source did."""
    if src is None:
        return "".join(texts[i] + "\n" for i in order.tolist())
    last = src.num_lines - 1
    default = src.line_end
    r = copy[order]
    follows = np.zeros(r.size, dtype=bool)
    follows[1:] = (r[:-1] >= 0) & (r[1:] == r[:-1] + 1)
    heads = np.flatnonzero(~follows)
    tails = np.append(heads[1:], r.size) - 1
    pieces = [src.text[: src.starts[0]]]
    text, starts = src.text, src.starts
    end = ""
    for h, t in zip(heads.tolist(), tails.tolist()):
        if r[h] >= 0:
            pieces.append(text[starts[r[h]] : starts[r[t] + 1]])
            end = _line_end(src, int(r[t]))
            if r[t] == last and not src.ends_with_line_end:
                pieces.append(default)
                end = default
        else:
            item = int(order[h])
            home = int(homes[item])
            end = _line_end(src, home) if home >= 0 else default
            pieces.append(texts[item] + (end or default))
            end = end or default
    out = "".join(pieces)
    if not src.ends_with_line_end and end:
        out = out[: -len(end)]
    return out


def _line_end(src: SourceText, k: int) -> str:
    """The line end of source line k as read ("" for a last line without one)."""
    line = src.line(k)
    return line[len(line.rstrip("\r\n")) :]


def encode_g2o(graph: PoseGraph, compress: bool = False) -> bytes:
    """The g2o file's bytes (UTF-8 text of ``format_g2o``; gzip-compressed if asked, reproducibly)."""
    data = format_g2o(graph).encode("utf-8")
    return gzip.compress(data, mtime=0) if compress else data


def write_g2o(graph: PoseGraph, path: str | os.PathLike) -> None:
    """Write ``graph`` to ``path`` atomically (gzip-compressed if the name ends in .gz)."""
    write_bytes(path, encode_g2o(graph, os.fspath(path).endswith(".gz")))


def _valid_tags(tags, count: int, dim: int, vertex: bool) -> np.ndarray:
    """The graph's tags where they are tags of this kind and dimension, else the default tag."""
    default = (DEFAULT_VERTEX if vertex else DEFAULT_EDGE)[dim]
    if tags is None or len(tags) != count:
        return np.full(count, default, dtype="<U15")
    valid = [t for t, spec in TAGS.items() if spec.dim == dim and (spec.ids == 1) == vertex]
    tags = np.asarray(tags, dtype="<U15")
    return np.where(np.isin(tags, valid), tags, default)


def _read_tags(tags, given) -> np.ndarray:
    """Where the tags to write are the ones read (a replaced or missing tag is not)."""
    if given is None or len(given) != len(tags):
        return np.zeros(len(tags), dtype=bool)
    return tags == np.asarray(given, dtype="<U15")


def _vertex_params(graph: PoseGraph, tags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(parameters to write, unchanged (n,)): the ones read where the pose is unchanged, else derived."""
    dim, width = graph.dim, _POSE_WIDTH[graph.dim]
    raw = graph.vertex_params
    if raw is None or raw.shape != (graph.num_vertices, width) or graph.vertex_tags is None:
        return poses_to_params(tags, graph.poses, dim), np.zeros(graph.num_vertices, dtype=bool)
    same = _unchanged_poses(tags, raw, graph.poses, dim) & _read_tags(tags, graph.vertex_tags)
    out = np.array(raw, dtype=float)
    if not same.all():
        out[~same] = poses_to_params(tags[~same], graph.poses[~same], dim)
    return out, same


def _edge_params(graph: PoseGraph, tags: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(parameters to write, unchanged (m,)): measurement and information as read where unchanged."""
    dim, width = graph.dim, _POSE_WIDTH[graph.dim]
    ninfo = 21 if dim == 3 else 6
    raw = graph.edge_params
    if raw is None or raw.shape != (graph.num_edges, width + ninfo) or graph.edge_tags is None:
        params = [poses_to_params(tags, graph.measured, dim), information_to_params(tags, graph.information, dim)]
        return np.concatenate(params, axis=1), np.zeros(graph.num_edges, dtype=bool)
    out = np.array(raw, dtype=float)
    same_z = _unchanged_poses(tags, raw[:, :width], graph.measured, dim) & _read_tags(tags, graph.edge_tags)
    if not same_z.all():
        out[~same_z, :width] = poses_to_params(tags[~same_z], graph.measured[~same_z], dim)
    info = params_to_information(tags, raw[:, width:], dim)
    if graph.information_mode in ("block-diagonal", "isotropic") or (
        graph.repaired is not None and graph.repaired.size
    ):  # the file's text stands for the matrices as the mode read them
        with np.errstate(invalid="ignore"):
            info = info_modes.repair(info, graph.information_mode)[0]
    same_info = (info == graph.information).all(axis=(1, 2))
    if not same_info.all():
        out[~same_info, width:] = information_to_params(tags[~same_info], graph.information[~same_info], dim)
    return out, same_z & same_info


def _unchanged_poses(tags: np.ndarray, raw: np.ndarray, poses: np.ndarray, dim: int) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        again, _ = params_to_poses(tags, raw, dim)
    return (again == poses).all(axis=(1, 2)) & np.isfinite(raw[:, 0])


def _lines(lines, count: int) -> np.ndarray:
    if lines is None or len(lines) != count:
        return np.zeros(count)
    return np.asarray(lines, dtype=float).copy()


def _extra_lines(graph: PoseGraph) -> list[tuple[int, str]]:
    """The extra lines, with the FIX lines rewritten if they no longer say what ``graph.fixed`` says."""
    extra = list(graph.extra)
    fix_at = [k for k, (_, text) in enumerate(extra) if text.split(None, 1)[:1] == ["FIX"]]
    said = set()
    for k in fix_at:
        said.update(int(t) for t in extra[k][1].split()[1:] if t.isascii() and t.isdigit())
    ids = np.asarray(graph.ids)
    want = [int(ids[i]) for i in graph.fixed]
    if said == set(want) and (want or not fix_at):
        return extra
    line = extra[fix_at[0]][0] if fix_at else 0
    if not fix_at:
        vl = _lines(graph.vertex_lines, graph.num_vertices)
        line = float(vl.max()) + 0.375 if vl.size and vl.max() > 0 else 0
    kept = [item for k, item in enumerate(extra) if k not in set(fix_at)]
    if want:
        kept.append((line, "FIX " + " ".join(map(str, want))))
    return kept
