"""posegraph.io.g2o: GTSAM's cost on every dataset, bit-exact round trips, and malformed files
(hand-written cases and hypothesis mutations) each refused with one clear line or accepted losslessly
and written back byte for byte (see also test_g2o_roundtrip.py)."""

from __future__ import annotations

import gzip
import os
import re
import warnings
from pathlib import Path

import gtsam
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from posegraph.bridge import gtsam_cost, gtsam_information, to_gtsam, to_values
from posegraph.errors import InputError, InputWarning
from posegraph.graph import PoseGraph
from posegraph.io import datasets, encode_g2o, format_g2o, parse_g2o, read_g2o, write_g2o
from posegraph.lie import rotations as rot
from posegraph.lie import se3

from helpers import quiet

GTSAM_DATA = datasets.gtsam_data_dir()
ARRAYS = ("ids", "poses", "edge_i", "edge_j", "measured", "information")
SWAP = np.array([3, 4, 5, 0, 1, 2])


def same_graph(a: PoseGraph, b: PoseGraph) -> bool:
    """Every number equal to the bit (NaN padding included), and the same kept lines."""
    for name in ARRAYS + ("vertex_params", "edge_params"):
        x, y = getattr(a, name), getattr(b, name)
        if x.shape != y.shape or not np.array_equal(x, y, equal_nan=x.dtype.kind == "f"):
            return False
    return a.fixed == b.fixed and [t for _, t in a.extra] == [t for _, t in b.extra]


def graph_text(dim: int, n: int = 6, extra_edges: int = 4, seed: int = 0) -> str:
    """A small valid g2o graph: random poses and SPD information, numbers written with repr."""
    rng = np.random.default_rng(seed)
    fmt = lambda values: " ".join(repr(float(v)) for v in values)  # noqa: E731
    out = ["# test graph"]
    vtag, etag, k = ("VERTEX_SE3:QUAT", "EDGE_SE3:QUAT", 6) if dim == 3 else ("VERTEX_SE2", "EDGE_SE2", 3)

    def pose():
        if dim == 2:
            return [*rng.normal(size=2), rng.uniform(-3, 3)]
        q = rng.normal(size=4)
        return [*rng.normal(size=3), *(q / np.linalg.norm(q))]

    for v in range(n):
        out.append(f"{vtag} {v} {fmt(pose())}")
    pairs = [(v, v + 1) for v in range(n - 1)] + [tuple(rng.choice(n, 2, replace=False)) for _ in range(extra_edges)]
    for a, b in pairs:
        w = rng.normal(size=(k, k))
        info = w @ w.T + k * np.eye(k)
        out.append(f"{etag} {a} {b} {fmt(pose())} {fmt(info[np.triu_indices(k)])}")
    return "\n".join(out) + "\n"


TEXT3 = graph_text(3)
TEXT2 = graph_text(2)


def replace_line(text: str, number: int, new: str) -> str:
    lines = text.split("\n")
    lines[number - 1] = new
    return "\n".join(lines)


def line(text: str, number: int) -> str:
    return text.split("\n")[number - 1]


def plain(path: Path, tmp_path: Path) -> Path:
    """A plain copy of a (possibly gzip-compressed) g2o file, for gtsam.readG2o."""
    data = path.read_bytes()
    if data[:2] != b"\x1f\x8b":
        return path
    out = tmp_path / path.name.removesuffix(".gz")
    out.write_bytes(gzip.decompress(data))
    return out


# ------------------------------------------------------ GTSAM's cost, exactly ---


@pytest.mark.parametrize("name", list(datasets.DATASETS))
def test_cost_at_initial_guess_equals_gtsam_readG2o(name: str, tmp_path: Path) -> None:
    graph = quiet(datasets.load, name)
    path = plain(datasets.resolve(name), tmp_path)
    g_graph, g_values = gtsam.readG2o(str(path), graph.dim == 3)
    assert g_graph.size() == graph.num_edges
    ours = gtsam_cost(graph)
    assert ours > 0
    # the two factor graphs at the same values
    assert g_graph.error(to_values(graph)) == pytest.approx(ours, rel=1e-9)
    # and at each reader's own initial guess (for files without vertices GTSAM composes its own)
    assert g_graph.error(g_values) == pytest.approx(ours, rel=1e-9)
    if graph.dim == 3:  # the rotations are GTSAM's to the bit
        keys = graph.ids.tolist()
        gposes = np.stack([g_values.atPose3(k).matrix() for k in keys])
        assert np.array_equal(gposes, graph.poses)


@pytest.mark.parametrize(
    "name, dim",
    [
        ("pose3example.txt", 3),
        ("pose3example-offdiagonal.txt", 3),
        ("sphere2500.txt", 3),
        ("pose2example.txt", 2),
        ("w100_30.g2o", 2),
        ("toyExample.g2o", 3),
        ("w20000.txt", 2),
    ],
)
def test_gtsam_example_files_give_gtsam_cost(name: str, dim: int) -> None:
    path = GTSAM_DATA / name
    graph = quiet(read_g2o, path)
    assert graph.dim == dim
    g_graph, g_values = gtsam.readG2o(str(path), dim == 3)
    assert g_graph.size() == graph.num_edges
    assert g_graph.error(to_values(graph)) == pytest.approx(gtsam_cost(graph), rel=1e-9)
    if g_values.size() == graph.num_vertices:
        assert g_graph.error(g_values) == pytest.approx(gtsam_cost(graph), rel=1e-9)


def test_information_orders_are_gtsams() -> None:
    """EDGE_SE3:QUAT: file [t, R] = ours, GTSAM swaps the blocks, nothing scaled.
    EDGE3 (TORO): GTSAM takes the 21 numbers in its own order [R, t]; ours is the swap."""
    path = GTSAM_DATA / "pose3example-offdiagonal.txt"
    graph = read_g2o(path)
    fields = np.array(line(path.read_text(), 3).split()[10:], dtype=float)
    upper = np.zeros((6, 6))
    upper[np.triu_indices(6)] = fields
    file_matrix = upper + np.triu(upper, 1).T
    assert np.array_equal(graph.information[0], file_matrix)
    g_graph, _ = gtsam.readG2o(str(path), True)
    r = g_graph.at(0).noiseModel().R()
    assert np.allclose(r.T @ r, file_matrix[SWAP][:, SWAP], rtol=1e-12)
    assert np.allclose(gtsam_information(graph)[0], r.T @ r, rtol=1e-12)

    path = GTSAM_DATA / "sphere2500.txt"
    graph = quiet(read_g2o, path)
    assert np.array_equal(np.diag(graph.information[0]), [100.0, 100.0, 25.0, 10.0, 10.0, 10.0])
    g_graph, _ = gtsam.readG2o(str(path), True)
    r = g_graph.at(0).noiseModel().R()
    assert np.allclose(np.diag(r.T @ r), [10.0, 10.0, 10.0, 100.0, 100.0, 25.0])
    rpy = np.array(line(path.read_text(), 1).split()[6:9], dtype=float)
    expected = gtsam.Rot3.Ypr(rpy[2], rpy[1], rpy[0]).matrix()
    assert np.allclose(graph.measured[0, :3, :3], expected, atol=1e-15)


def se2_log(t: np.ndarray) -> np.ndarray:
    """[x, y, theta] log of SE(2) poses (..., 3, 3)."""
    theta = np.arctan2(t[..., 1, 0], t[..., 0, 0])
    half = theta / 2
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(np.abs(theta) > 1e-4, half / np.tan(half), 1 - theta**2 / 12)
    x, y = t[..., 0, 2], t[..., 1, 2]
    return np.stack([a * x + half * y, -half * x + a * y, theta], axis=-1)


@pytest.mark.parametrize("name", ["tinyGrid3D", "smallGrid3D", "intel", "MIT"])
def test_cost_in_the_sheets_convention_equals_gtsam(name: str) -> None:
    """0.5 sum e^T Omega e with e = log(Z^-1 Ti^-1 Tj) in our order [rho, phi], from posegraph.lie."""
    graph = datasets.load(name)
    t_i, t_j = graph.poses[graph.edge_i], graph.poses[graph.edge_j]
    if graph.dim == 3:
        e = se3.log(se3.inverse(graph.measured) @ se3.inverse(t_i) @ t_j)
    else:
        e = se2_log(rot.homogeneous_inverse(graph.measured) @ rot.homogeneous_inverse(t_i) @ t_j)
    cost = 0.5 * np.einsum("mi,mij,mj->", e, graph.information, e)
    assert cost == pytest.approx(gtsam_cost(graph), rel=1e-9)


def test_rotation_conversions_agree_with_gtsam() -> None:
    rng = np.random.default_rng(3)
    rpy = rng.uniform(-3, 3, size=(50, 3))
    mats = rot.rpy_to_matrix(rpy)
    for m, (r, p, y) in zip(mats, rpy):
        assert np.allclose(m, gtsam.Rot3.Ypr(y, p, r).matrix(), atol=1e-15)
    assert np.allclose(rot.rpy_to_matrix(rot.matrix_to_rpy(mats)), mats, atol=1e-14)
    q = rng.normal(size=(200, 4))
    q[:3] = [[1, 0, 0, 1e-9], [0, 1, 0, 0], [0, 0, -1, 1e-12]]  # near 180 degrees
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    mats = rot.quaternion_to_matrix(q)
    back = rot.matrix_to_quaternion(mats)
    assert np.all(back[:, 3] >= 0)
    assert np.allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-12)
    assert np.allclose(rot.quaternion_to_matrix(back), mats, atol=1e-14)


# --------------------------------------------------------------- round trips ---


@pytest.mark.parametrize("name", list(datasets.DATASETS))
def test_round_trip_is_bit_exact(name: str, tmp_path: Path) -> None:
    graph = quiet(datasets.load, name)
    out = tmp_path / f"{name}.g2o"
    write_g2o(graph, out)
    again = quiet(read_g2o, out)
    assert same_graph(graph, again)
    write_g2o(again, tmp_path / "again.g2o.gz")
    assert gzip.decompress((tmp_path / "again.g2o.gz").read_bytes()) == out.read_bytes()
    if not graph.initialised_from_edges:  # every byte as in the file
        assert out.read_bytes() == gzip.decompress(datasets.resolve(name).read_bytes())


@pytest.mark.parametrize("dim", [2, 3])
def test_changed_graph_round_trips_and_full_precision_beats_gtsam(dim: int, tmp_path: Path) -> None:
    graph = parse_g2o(TEXT3 if dim == 3 else TEXT2)
    rng = np.random.default_rng(1)
    size = graph.tangent_dim
    if dim == 3:
        moved = se3.exp(rng.normal(scale=0.3, size=(graph.num_vertices, 6))) @ graph.poses
    else:
        moved = graph.poses @ rot.se2_to_matrix(rng.normal(size=(graph.num_vertices, 3)))
    changed = graph.with_poses(moved)
    write_g2o(changed, tmp_path / "a.g2o")
    a = read_g2o(tmp_path / "a.g2o")
    assert np.allclose(a.poses, moved, atol=1e-14)
    assert np.array_equal(a.measured, graph.measured) and np.array_equal(a.information, graph.information)
    write_g2o(a, tmp_path / "b.g2o")
    assert (tmp_path / "b.g2o").read_bytes() == (tmp_path / "a.g2o").read_bytes()
    assert same_graph(a, read_g2o(tmp_path / "b.g2o"))
    # gtsam.writeG2o writes 6 significant digits: its round trip moves the numbers
    factors, values = to_gtsam(changed)
    gtsam.writeG2o(factors, values, str(tmp_path / "gtsam.g2o"))
    g = read_g2o(tmp_path / "gtsam.g2o")
    assert g.num_edges == changed.num_edges and size in (3, 6)
    assert not np.array_equal(g.poses, a.poses)
    assert np.abs(g.poses - a.poses).max() > 1e-9


def test_graph_built_in_memory_writes_and_reads_back(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    poses = se3.exp(rng.normal(size=(4, 6)))
    i, j = np.array([0, 1, 2, 0]), np.array([1, 2, 3, 3])
    graph = PoseGraph(
        dim=3,
        ids=np.array([10, 11, 12, 13]),
        poses=poses,
        edge_i=i,
        edge_j=j,
        measured=se3.inverse(poses[i]) @ poses[j],
        information=np.tile(np.eye(6) * 4, (4, 1, 1)),
        fixed=(0,),
    )
    write_g2o(graph, tmp_path / "m.g2o")
    text = (tmp_path / "m.g2o").read_text()
    assert text.count("VERTEX_SE3:QUAT") == 4 and text.count("EDGE_SE3:QUAT") == 4 and "FIX 10" in text
    back = read_g2o(tmp_path / "m.g2o")
    assert np.allclose(back.poses, poses, atol=1e-14) and back.fixed == (0,)
    assert np.array_equal(back.information, graph.information)
    assert gtsam_cost(back) == pytest.approx(0.0, abs=1e-20)


def test_unknown_lines_comments_and_fix_are_kept_in_order() -> None:
    lines = TEXT3.rstrip("\n").split("\n")
    lines.insert(1, "PARAMS_SE3OFFSET 0 0 0 0 0 0 0 1")
    lines.insert(4, "VERTEX_TRACKXYZ 99 1.5 2.5 3.5")
    lines.insert(6, "FIX 0 2")
    lines.insert(9, "# a comment between vertices")
    lines.append("EDGE_SE3_TRACKXYZ 0 99 0 1.0 2.0 3.0 1 0 0 1 0 1")
    text = "\n".join(lines) + "\n"
    with pytest.warns(InputWarning, match=r"PARAMS_SE3OFFSET x1.*first at line 2"):
        graph = parse_g2o(text)
    assert format_g2o(graph) == text
    assert graph.fixed == (0, 2)
    assert [t for _, t in graph.extra] == [lines[0], lines[1], lines[4], lines[6], lines[9], lines[-1]]
    refixed = format_g2o(PoseGraph(**{**graph.__dict__, "fixed": (1,)}))
    assert "FIX 1" in refixed and "FIX 0 2" not in refixed
    assert refixed.split("\n").index("FIX 1") == 6


# --------------------------------------------------------- atomic writing ---


def test_write_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    graph = parse_g2o(TEXT3)
    target = tmp_path / "out.g2o"
    target.write_text("old content\n")
    os.chmod(target, 0o640)

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        write_g2o(graph, target)
    assert target.read_text() == "old content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.g2o"]
    monkeypatch.undo()
    write_g2o(graph, target)
    assert target.read_text() == format_g2o(graph)
    assert os.stat(target).st_mode & 0o777 == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.g2o"]
    bad = graph.with_poses(np.where(np.arange(4) == 0, np.nan, graph.poses))
    with pytest.raises(ValueError, match="non-finite pose"):
        write_g2o(bad, target)
    assert target.read_text() == format_g2o(graph)
    with pytest.raises(FileNotFoundError):
        write_g2o(graph, tmp_path / "no" / "such" / "dir.g2o")


# -------------------------------------------------------- malformed input ---

V3 = line(TEXT3, 2)  # VERTEX_SE3:QUAT 0 ...
E3 = line(TEXT3, 8)  # EDGE_SE3:QUAT 0 1 ...


def field(text_line: str, k: int, value: str) -> str:
    parts = text_line.split(" ")
    parts[k] = value
    return " ".join(parts)


BAD_CASES = {
    "truncated line": (replace_line(TEXT3, 8, E3[: len(E3) // 2]), 8, r"needs 30 fields .* found"),
    "truncated file": (TEXT3[: TEXT3.index(E3) + 40], 8, r"needs 30 fields"),
    "nan": (
        replace_line(TEXT3, 3, field(line(TEXT3, 3), 3, "nan")),
        3,
        r"VERTEX_SE3:QUAT field 3 \('nan'\) is not finite",
    ),
    "inf in information": (replace_line(TEXT3, 9, field(line(TEXT3, 9), 12, "-inf")), 9, "not finite"),
    "overflow": (replace_line(TEXT3, 9, field(line(TEXT3, 9), 5, "1e999")), 9, "not finite"),
    "not a number": (replace_line(TEXT3, 4, field(line(TEXT3, 4), 4, "0.5.1")), 4, r"'0\.5\.1'\) is not a number"),
    "comma decimal": (replace_line(TEXT3, 4, field(line(TEXT3, 4), 4, "0,5")), 4, "is not a number"),
    "inline comment": (replace_line(TEXT3, 4, line(TEXT3, 4) + " # note"), 4, "found 10"),
    "extra field": (replace_line(TEXT3, 9, line(TEXT3, 9) + " 1.0"), 9, "found 31"),
    "bad matrix": (replace_line(TEXT3, 10, field(line(TEXT3, 10), 10, "-5.0")), 10, "not positive definite"),
    "zero information": (
        replace_line(TEXT3, 8, " ".join(E3.split(" ")[:10] + ["0"] * 21)),
        8,
        "not symmetric positive definite",
    ),
    "duplicate id": (
        replace_line(TEXT3, 5, field(line(TEXT3, 5), 1, "1")),
        5,
        r"vertex id 1 is defined twice \(first at line 3\)",
    ),
    "unknown vertex": (
        replace_line(TEXT3, 11, field(line(TEXT3, 11), 2, "77")),
        11,
        "vertex 77, which has no VERTEX line",
    ),
    "self loop": (replace_line(TEXT3, 9, field(line(TEXT3, 9), 2, "1")), 9, "edge from vertex 1 to itself"),
    "fractional id": (replace_line(TEXT3, 3, field(line(TEXT3, 3), 1, "1.5")), 3, "is not a vertex id"),
    "negative id": (replace_line(TEXT3, 3, field(line(TEXT3, 3), 1, "-1")), 3, "is not a vertex id"),
    "huge id": (replace_line(TEXT3, 3, field(line(TEXT3, 3), 1, "1" + "0" * 21)), 3, r"id too large \(limit 2\^53"),
    "id 1e18": (replace_line(TEXT3, 3, field(line(TEXT3, 3), 1, "1e18")), 3, r"field 1 \('1e18'\): id too large"),
    "id 2^53": (replace_line(TEXT3, 9, field(line(TEXT3, 9), 2, str(2**53))), 9, r"field 2 .* id too large"),
    "FIX huge id": (TEXT3 + "FIX " + "9" * 5000 + "\n", 17, "FIX field .* id too large"),
    "information 1e308": (replace_line(TEXT3, 9, field(line(TEXT3, 9), 10, "1e308")), 9, r"above the limit 1e\+30"),
    "zero quaternion": (
        replace_line(TEXT3, 2, " ".join(V3.split(" ")[:5] + ["0", "0", "0", "0"])),
        2,
        "quaternion norm",
    ),
    "long quaternion": (
        replace_line(TEXT3, 2, " ".join(V3.split(" ")[:5] + ["0", "0", "0", "1.5"])),
        2,
        r"quaternion norm 1\.5 is far from 1",
    ),
    "mixed 2D/3D": (TEXT3 + "VERTEX_SE2 50 1 2 3\n", 17, "VERTEX_SE2 is a 2D tag but line 2"),
    "FIX unknown": (TEXT3 + "FIX 42\n", 17, "FIX refers to vertex 42"),
    "FIX not an id": (TEXT3 + "FIX x\n", 17, "FIX field 'x' is not a vertex id"),
    "FIX empty": (TEXT3 + "FIX\n", 17, "FIX without a vertex id"),
    "TORO 2D order": ("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 0 0\n", 3, "TORO's order"),
    "NUL byte": (replace_line(TEXT3, 4, line(TEXT3, 4) + "\x00"), 4, "NUL byte"),
    "earliest line wins": (
        replace_line(replace_line(TEXT3, 12, E3[:20]), 4, field(line(TEXT3, 4), 2, "x")),
        4,
        "is not a number",
    ),
}


@pytest.mark.parametrize("case", list(BAD_CASES))
def test_malformed_file_gives_one_clear_line(case: str, tmp_path: Path) -> None:
    text, number, reason = BAD_CASES[case]
    path = tmp_path / "bad.g2o"
    path.write_bytes(text.encode())
    with pytest.raises(InputError) as info:
        read_g2o(path, information="strict")  # strict: what the default (clip) repairs is refused too
    err = info.value
    assert err.path == str(path) and err.line == number
    assert re.search(reason, err.reason), err.reason
    assert str(err) == f"{path}:{number}: {err.reason}" and "\n" not in str(err)


@pytest.mark.parametrize("case", ["bad matrix", "TORO 2D order"])
def test_matrices_that_are_not_positive_definite_are_read_by_clip_with_a_warning(case: str) -> None:
    text, number, reason = BAD_CASES[case]
    with pytest.warns(InputWarning) as caught:
        graph = parse_g2o(text, name="bad.g2o")
    [note] = [str(w.message) for w in caught if "positive definite" in str(w.message)]
    assert note.startswith("bad.g2o: 1 of ") and f"lines {number})" in note and "repaired by clip" in note
    assert re.search(reason, note) or case == "bad matrix"
    assert graph.repaired.tolist() == [int(np.flatnonzero(graph.edge_lines == number)[0])]
    assert np.linalg.eigvalsh(graph.information).min() > 0


@pytest.mark.parametrize(
    "content, reason",
    [
        (b"", "empty graph"),
        (b"# only a comment\n\n   \n", "empty graph"),
        (b"VERTEX_TRACKXYZ 1 0 0 0\n", r"empty graph; 1 lines with other tags \(VERTEX_TRACKXYZ x1\)"),
        (b"\xff\xfe\x00V", "not UTF-8"),
        (b"\x1f\x8b\x08\x00garbage", "corrupt gzip data"),
    ],
)
def test_files_that_are_not_graphs(content: bytes, reason: str, tmp_path: Path) -> None:
    path = tmp_path / "x.g2o"
    path.write_bytes(content)
    with pytest.raises(InputError, match=reason) as info:
        read_g2o(path)
    assert str(info.value).startswith(f"{path}:")


def test_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(InputError, match=r"nothere\.g2o: no such file"):
        read_g2o(tmp_path / "nothere.g2o")
    with pytest.raises(InputError, match="is a directory"):
        read_g2o(tmp_path)


def test_input_error_is_one_line_and_picklable() -> None:
    import pickle

    err = InputError("f.g2o", 3, "two\nlines")
    assert str(err) == "f.g2o:3: two lines"
    assert str(InputError("f.g2o", None, "why")) == "f.g2o: why"
    again = pickle.loads(pickle.dumps(err))
    assert (again.path, again.line, again.reason) == ("f.g2o", 3, "two lines")


# ------------------------------------------------ documented acceptances ---


@pytest.mark.parametrize(
    "variant",
    [
        "crlf",
        "cr",
        "tabs",
        "spaces",
        "bom",
        "blank lines",
        "no final newline",
        "gzip",
        "integral float id",
        "leading blanks",
    ],
)
def test_accepted_variants_read_the_same_graph(variant: str, tmp_path: Path) -> None:
    text = TEXT3
    data = {
        "crlf": lambda: text.replace("\n", "\r\n").encode(),
        "cr": lambda: text.replace("\n", "\r").encode(),
        "tabs": lambda: text.replace(" ", "\t").encode(),
        "spaces": lambda: text.replace(" ", "   ").replace("\n", "  \n").encode(),
        "bom": lambda: b"\xef\xbb\xbf" + text.encode(),
        "blank lines": lambda: text.replace("\n", "\n\n  \n").encode(),
        "no final newline": lambda: text.rstrip("\n").encode(),
        "gzip": lambda: gzip.compress(text.encode()),
        "integral float id": lambda: replace_line(text, 3, field(line(text, 3), 1, "1.0")).encode(),
        "leading blanks": lambda: text.replace("\nEDGE", "\n   EDGE").encode(),
    }[variant]()
    path = tmp_path / "v.g2o"
    path.write_bytes(data)
    reference = parse_g2o(text)
    graph = read_g2o(path)
    for name in ARRAYS:
        assert np.array_equal(getattr(graph, name), getattr(reference, name)), name
    comments = [text for _, text in graph.extra if text.strip()]
    assert len(comments) == 1 and comments[0].split() == ["#", "test", "graph"]
    assert same_graph(graph, parse_g2o(format_g2o(graph)))
    if variant != "gzip":  # written back byte for byte, line ends, blanks, BOM and tabs included
        assert encode_g2o(graph) == data


def test_text_and_bytes_sources() -> None:
    a = parse_g2o(TEXT2, name="t")
    b = read_g2o(TEXT2)
    c = read_g2o(TEXT2.encode(), name="bytes.g2o")
    assert same_graph(a, b) and same_graph(a, c) and c.source == "bytes.g2o"
    assert a.dim == 2 and a.poses.shape == (6, 3, 3) and a.information.shape == (9, 3, 3)


def test_mixed_3d_tags_and_toro_vertices() -> None:
    text = (
        "VERTEX3 0 0 0 0 0 0 0\n"
        "VERTEX_SE3:QUAT 1 1 0 0 0 0 0.2 0.9797958971132712\n"
        "EDGE3 0 1 1 0 0 0 0 0.4 " + " ".join(["1" if r == c else "0" for r in range(6) for c in range(r, 6)]) + "\n"
    )
    graph = parse_g2o(text)
    assert graph.vertex_tags.tolist() == ["VERTEX3", "VERTEX_SE3:QUAT"]
    assert np.isnan(graph.vertex_params[0, 6])
    assert format_g2o(graph) == text  # as read
    moved = format_g2o(graph.with_poses(graph.poses[[1, 0]]))  # changed: repr, in the vertex's own tag
    assert moved.split("\n")[0].split()[:2] == ["VERTEX3", "0"] and moved.split("\n")[2] == text.split("\n")[2]
    assert moved.split("\n")[0].split()[2:5] == ["1.0", "0.0", "0.0"]
    assert same_graph(graph, parse_g2o(format_g2o(graph)))


def test_quaternion_slightly_off_is_normalised_with_a_warning() -> None:
    parts = V3.split(" ")
    q = np.array(parts[5:9], dtype=float) * 1.001
    text = replace_line(TEXT3, 2, " ".join(parts[:5] + [repr(float(x)) for x in q]))
    with pytest.warns(InputWarning, match=r"1 quaternions were off unit norm .*first at line 2"):
        graph = parse_g2o(text)
    assert np.allclose(graph.poses[0, :3, :3] @ graph.poses[0, :3, :3].T, np.eye(3), atol=1e-15)
    assert np.array_equal(graph.poses, parse_g2o(TEXT3).poses) or np.allclose(
        graph.poses, parse_g2o(TEXT3).poses, atol=1e-15
    )
    assert graph.warnings and "normalised" in graph.warnings[0]
    assert format_g2o(graph).split("\n")[1] == line(text, 2)  # written back as read
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_g2o(TEXT3)  # 17-digit unit quaternions: no warning


def test_disconnected_graph_is_reported_and_gets_one_gauge_per_component() -> None:
    text = TEXT2 + "VERTEX_SE2 100 0 0 0\nVERTEX_SE2 101 1 0 0\nEDGE_SE2 100 101 1 0 0 1 0 0 1 0 1\nFIX 101\n"
    with pytest.warns(InputWarning, match=r"disconnected: 2 components \(6 poses from id 0, 2 poses from id 100\)"):
        graph = parse_g2o(text)
    assert graph.components().tolist() == [0] * 6 + [1, 1]
    assert graph.gauge_vertices().tolist() == [0, 7]


def test_missing_vertices(tmp_path: Path) -> None:
    lines = TEXT2.rstrip("\n").split("\n")
    without_3 = "\n".join(l for l in lines if not l.startswith("VERTEX_SE2 3 ")) + "\n"
    with pytest.raises(InputError, match=r"vertex 3, which has no VERTEX line \(read with missing='compose'"):
        parse_g2o(without_3)
    with pytest.warns(InputWarning, match=r"1 vertices have no VERTEX line \(ids 3\)"):
        graph = parse_g2o(without_3, missing="compose")
    assert graph.initialised_from_edges == (5,) and graph.ids.tolist() == [0, 1, 2, 4, 5, 3]
    full = parse_g2o(TEXT2)
    # vertex 3 is reached first by the edge 2 -> 3: T3 = T2 Z23
    expected = full.poses[2] @ full.measured[2]
    assert np.allclose(graph.poses[5], expected, atol=1e-14)
    no_vertices = "\n".join(l for l in lines if not l.startswith("VERTEX")) + "\n"
    with pytest.raises(InputError, match="has no VERTEX line"):
        parse_g2o(no_vertices, missing="error")
    graph = quiet(parse_g2o, no_vertices)
    chain = [np.eye(3)]
    for z in full.measured[:5]:
        chain.append(chain[-1] @ z)  # odometry order: the composed poses are the dead reckoning
    assert np.allclose(graph.poses, np.stack(chain), atol=1e-13)
    text = format_g2o(graph)
    assert text.split("\n")[1].startswith("VERTEX_SE2 0 0.0 0.0 0.0")
    assert same_graph(graph, quiet(parse_g2o, text))


def test_spanning_tree_uses_the_earliest_edge_and_inverts_backward_edges() -> None:
    rng = np.random.default_rng(5)
    truth = rot.se2_to_matrix(rng.normal(size=(4, 3)))
    truth = rot.homogeneous_inverse(truth[0]) @ truth

    def edge(a, b, noise=0.0):
        z = rot.homogeneous_inverse(truth[a]) @ truth[b] @ rot.se2_to_matrix(np.array([noise, 0, 0]))
        p = rot.matrix_to_se2(z)
        return f"EDGE_SE2 {a} {b} {' '.join(map(repr, p.tolist()))} 1 0 0 1 0 1"

    # vertex 2 is reached by 0 -> 2 (exact) before 1 -> 2 (noisy); vertex 3 only by 3 -> 0 (backward)
    text = "\n".join([edge(0, 1), edge(0, 2), edge(1, 2, 0.5), edge(3, 0)]) + "\n"
    graph = quiet(parse_g2o, text)
    assert graph.ids.tolist() == [0, 1, 2, 3]
    assert np.allclose(graph.poses, truth, atol=1e-12)


# ------------------------------------------------------- mutation testing ---

TOKENS = [
    "nan",
    "inf",
    "-inf",
    "1e400",
    "abc",
    "",
    "0",
    "-1",
    "1.5",
    "0x10",
    "1_0",
    "+.5",
    "9" * 30,
    "#",
    "FIX",
    "EDGE_SE2",
    "VERTEX_SE3:QUAT",
    "\t",
    "\r",
    "\x0b",
    "0.0",
    "-0",
    "1e-320",
    "²",
    "٣",
]


def split_like_reader(text: str) -> list[str]:
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\r" in text:
        if "\n" not in text:
            text = text.replace("\r", "\n")
        else:
            text = re.sub(r"\r+(?:\n|\Z)", "\n", text)
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


@st.composite
def mutated(draw) -> str:
    text = draw(st.sampled_from([graph_text(3, 4, 2, 7), graph_text(2, 4, 2, 8)]))
    for _ in range(draw(st.integers(1, 3))):
        lines = text.split("\n")
        kind = draw(
            st.sampled_from(["token", "chars", "cut", "delete line", "duplicate line", "swap", "crlf", "insert line"])
        )
        k = draw(st.integers(0, len(lines) - 1))
        if kind == "token":
            parts = lines[k].split(" ")
            parts[draw(st.integers(0, len(parts) - 1))] = draw(st.sampled_from(TOKENS))
            lines[k] = " ".join(parts)
        elif kind == "chars":
            pos = draw(st.integers(0, len(lines[k])))
            lines[k] = lines[k][:pos] + draw(st.text(" \t\r.-+e0123456789nax#", max_size=4)) + lines[k][pos:]
        elif kind == "cut":
            lines[k] = lines[k][: draw(st.integers(0, len(lines[k])))]
        elif kind == "delete line":
            del lines[k]
        elif kind == "duplicate line":
            lines.insert(k, lines[k])
        elif kind == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[k], lines[j] = lines[j], lines[k]
        elif kind == "crlf":
            lines[k] += "\r"
        else:
            lines.insert(
                k,
                draw(
                    st.sampled_from(
                        [
                            "UNKNOWN_TAG 1 2 3",
                            "FIX 0",
                            "FIX 1 2",
                            "# c",
                            "",
                            "   ",
                            "EDGE_SE2 0 1 0 0 0 1 0 0 1 0 1",
                            "VERTEX_SE2 9 0 0 0",
                            "VERTEX3 9 0 0 0 0 0 0",
                        ]
                    )
                ),
            )
        text = "\n".join(lines)
    return text


@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_files_are_refused_clearly_or_read_losslessly(text: str) -> None:
    try:
        graph = quiet(parse_g2o, text, name="mut.g2o")
    except InputError as err:
        message = str(err)
        assert "\n" not in message and message.startswith("mut.g2o:") and err.reason
        assert err.line is None or 1 <= err.line <= len(split_like_reader(text))
        return
    lines = split_like_reader(text)
    read_as_vertex = int((graph.vertex_lines > 0).sum())
    assert read_as_vertex + graph.num_edges + len(graph.extra) == len(lines)  # nothing dropped, blanks included
    out = format_g2o(graph)
    # byte for byte as read; the only addition: VERTEX lines composed for a file without any
    assert without_composed_vertices(out, graph) == text
    again = quiet(parse_g2o, out, name="out.g2o")
    assert same_graph(graph, again)
    assert format_g2o(again) == out
    # poses moved: the VERTEX lines read are the only lines that change
    if graph.dim == 3:
        poses = se3.exp(np.full((graph.num_vertices, 6), 1e-3)) @ graph.poses
    else:
        poses = graph.poses @ rot.se2_to_matrix(np.full((graph.num_vertices, 3), 1e-3))
    before = pieces_like_reader(text)
    after = pieces_like_reader(without_composed_vertices(format_g2o(graph.with_poses(poses)), graph))
    assert len(after) == len(before)
    vertex = set((graph.vertex_lines[graph.vertex_lines > 0] - 1).tolist())
    assert all(a == b for k, (a, b) in enumerate(zip(before, after)) if k not in vertex)


def pieces_like_reader(text: str) -> list[str]:
    """The lines of ``text`` as the reader counts them, each with its line end as written."""
    body = text[1:] if text.startswith("\ufeff") else text
    sep = "\n" if "\n" in body or "\r" not in body else "\r"
    return [p for p in re.split(f"(?<={re.escape(sep)})", body) if p]


def without_composed_vertices(out: str, graph: PoseGraph) -> str:
    """``out`` without the VERTEX lines a reader composed (a file with composed ones has no VERTEX line)."""
    if not graph.initialised_from_edges:
        return out
    pieces = re.split(r"(?<=\n)", out)
    return "".join(p for p in pieces if not p.startswith(("VERTEX_SE2 ", "VERTEX_SE3:QUAT ")))
