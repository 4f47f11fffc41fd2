"""posegraph.io.g2o writes every line it does not change byte for byte as read: edges, FIX lines,
comments, unknown tags, blank lines and line ends; changed VERTEX lines (and edges the caller
changed) are printed from the arrays at full precision, in place."""

from __future__ import annotations

import gzip
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from posegraph.graph import PoseGraph
from posegraph.io import datasets, encode_g2o, format_g2o, parse_g2o, read_g2o, write_g2o
from posegraph.lie import rotations as rot
from posegraph.lie import se3
from posegraph.optimizer import LMParams, solve

from helpers import quiet

OPTIMISED = ("tinyGrid3D", "smallGrid3D", "intel", "CSAIL", "MIT")  # the others: poses moved, not optimised


def pieces(text: str) -> list[str]:
    """The lines of a g2o text with their line ends (LF, CRLF or CR-only files)."""
    sep = "\n" if "\n" in text else "\r"
    return [p for p in re.split(f"(?<={re.escape(sep)})", text) if p]


def is_vertex(line: str) -> bool:
    return line.lstrip(" \t").startswith(("VERTEX_SE3:QUAT", "VERTEX3", "VERTEX_SE2", "VERTEX2"))


def non_vertex(text: str) -> list[str]:
    return [p for p in pieces(text) if not is_vertex(p)]


def moved(graph: PoseGraph, every: int = 1, seed: int = 0) -> np.ndarray:
    """The graph's poses with every ``every``-th one moved a little (the others exactly as they were)."""
    rng = np.random.default_rng(seed)
    poses = graph.poses.copy()
    pick = np.arange(0, graph.num_vertices, every)
    if graph.dim == 3:
        poses[pick] = se3.exp(rng.normal(scale=1e-3, size=(pick.size, 6))) @ poses[pick]
    else:
        poses[pick] = poses[pick] @ rot.se2_to_matrix(rng.normal(scale=1e-3, size=(pick.size, 3)))
    return poses


# ---------------------------------------------------------- bundled datasets ---


@pytest.mark.parametrize("name", [d.name for d in datasets.list_datasets()])
def test_every_dataset_changes_only_vertex_lines(name: str, tmp_path: Path) -> None:
    graph = quiet(datasets.load, name)
    source = gzip.decompress(datasets.resolve(name).read_bytes()).decode()
    if name in OPTIMISED:
        poses = solve(graph, params=LMParams(max_iters=3)).poses
    else:
        poses = moved(graph)
    out = tmp_path / f"{name}.g2o.gz"
    write_g2o(graph.with_poses(poses), out)
    written = gzip.decompress(out.read_bytes()).decode()
    assert non_vertex(written) == non_vertex(source)  # edges and every other line, byte for byte
    vertex_in = [p for p in pieces(source) if is_vertex(p)]
    vertex_out = [p for p in pieces(written) if is_vertex(p)]
    assert len(vertex_out) == graph.num_vertices
    if not graph.initialised_from_edges:
        assert len(vertex_in) == len(vertex_out) and vertex_out != vertex_in
        assert pieces(written).index(vertex_out[0]) == pieces(source).index(vertex_in[0])  # in place
    back = quiet(read_g2o, out)
    assert np.abs(back.poses - poses).max() <= 1e-14 * max(1.0, np.abs(poses).max())
    assert np.array_equal(back.measured, graph.measured) and np.array_equal(back.information, graph.information)


@pytest.mark.parametrize("name", ["parking-garage", "sphere2500"])
def test_unmoved_vertices_keep_their_lines(name: str) -> None:
    graph = quiet(datasets.load, name)
    source = gzip.decompress(datasets.resolve(name).read_bytes()).decode()
    written = format_g2o(graph.with_poses(moved(graph, every=2)))
    before = [p for p in pieces(source) if is_vertex(p)]
    after = [p for p in pieces(written) if is_vertex(p)]
    assert after[1::2] == before[1::2]  # the unmoved ones: as read
    assert all(a != b for a, b in zip(after[::2], before[::2]))
    numbers = after[0].split()[2:]
    assert max(len(x.lstrip("-").replace(".", "").replace("e", "")) for x in numbers) > 12  # repr, not 6 digits
    assert format_g2o(graph) == source


def test_optimize_command_changes_only_vertex_lines(tmp_path: Path) -> None:
    from posegraph.cli import main

    source = gzip.decompress(datasets.resolve("tinyGrid3D").read_bytes()).decode()
    out = tmp_path / "out.g2o"
    assert main(["optimize", "tinyGrid3D", "-o", str(out), "-q"]) == 0
    written = out.read_text()
    assert non_vertex(written) == non_vertex(source)
    assert "100.000000 0.000000" in written  # the numbers as read, not re-printed


# ----------------------------------------------------------- synthetic text ---

SYNTHETIC = (
    "# a pose graph with everything a writer must keep\n"
    "PARAMS_SE3OFFSET 0 0 0 0 0 0 0 1\n"
    "\n"
    "VERTEX_SE3:QUAT 0 0.000000 0.000000 0.000000 0 0 0 1\n"
    "VERTEX_SE3:QUAT\t1  1.000000 0.000000 0.000000 0 0 0 1   \n"
    "   \n"
    "  VERTEX_SE3:QUAT 2 2.0e0 0.1 0 0 0 0 1.0000000\n"
    "FIX 0\n"
    "VERTEX_TRACKXYZ 99 1.5 2.5 3.5\n"
    "EDGE_SE3:QUAT 0 1 1.000000 0 0 0 0 0 1 100.000000 0 0 0 0 0 100 0 0 0 0 100 0 0 0 25 0 0 25 0 25\n"
    "EDGE_SE3:QUAT\t1\t2 1.0 0.1 0 0 0 0 1 100 0 0 0 0 0 100 0 0 0 0 100 0 0 0 25 0 0 25 0 25\n"
    "\t\n"
    "EDGE_SE3:QUAT 0 2 2.000001 0.1 0 0 0 0 1 1e2 0 0 0 0 0 1E2 0 0 0 0 100. 0 0 0 25 0 0 25 0 25\n"
    "EDGE_SE3_TRACKXYZ 0 99 0 1.0 2.0 3.0 1 0 0 1 0 1\n"
    "# the end\n"
)

VARIANTS = {
    "lf": lambda t: t,
    "crlf": lambda t: t.replace("\n", "\r\n"),
    "cr": lambda t: t.replace("\n", "\r"),
    "bom": lambda t: "\ufeff" + t,
    "no final newline": lambda t: t.rstrip("\n"),
    "mixed line ends": lambda t: t.replace("\n", "\r\n", 4),
    "trailing blank without line end": lambda t: t + "   ",
}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_synthetic_file_is_written_back_byte_for_byte(variant: str) -> None:
    text = VARIANTS[variant](SYNTHETIC)
    graph = quiet(parse_g2o, text)
    assert graph.fixed == (0,) and graph.num_edges == 3
    assert format_g2o(graph) == text
    assert encode_g2o(graph) == text.encode()
    poses = moved(graph)
    poses[0] = graph.poses[0]  # the gauge: unchanged
    out = format_g2o(graph.with_poses(poses))
    assert non_vertex(out) == non_vertex(text)
    before, after = pieces(text), pieces(out)
    assert len(before) == len(after)
    for a, b in zip(before, after):
        if is_vertex(a) and not a.lstrip().startswith("VERTEX_SE3:QUAT 0 "):
            assert a != b and b.startswith("VERTEX_SE3:QUAT ")
            assert a[len(a.rstrip("\r\n")) :] == b[len(b.rstrip("\r\n")) :]  # its own line end
        else:
            assert a == b
    back = quiet(parse_g2o, out)
    assert np.abs(back.poses - poses).max() <= 1e-14
    assert format_g2o(back) == out


def test_blank_lines_and_comments_are_kept_in_the_graph() -> None:
    graph = quiet(parse_g2o, SYNTHETIC)
    blank = [(k, t) for k, t in graph.extra if not t.strip()]
    assert blank == [(3, ""), (6, "   "), (12, "\t")]
    assert len(graph.extra) + graph.num_vertices + graph.num_edges == SYNTHETIC.count("\n")


# ------------------------------------------------ arrays changed by the caller ---


def test_changed_edges_are_reprinted_the_others_copied() -> None:
    text = SYNTHETIC.replace("\n", "\r\n")
    graph = quiet(parse_g2o, text)
    measured = graph.measured.copy()
    measured[1, 0, 3] += 0.5
    information = graph.information.copy()
    information[2] *= 2.0
    out = format_g2o(replace(graph, measured=measured, information=information))
    before, after = pieces(text), pieces(out)
    assert len(before) == len(after)
    changed = [k for k, (a, b) in enumerate(zip(before, after)) if a != b]
    assert changed == [10, 12]  # the edges 1-2 and 0-2, in place
    assert after[10].startswith("EDGE_SE3:QUAT 1 2 1.5 ") and after[10].endswith("\r\n")
    assert " 200.0 " in after[12] and after[12].endswith("\r\n")
    back = quiet(parse_g2o, out)
    assert np.array_equal(back.measured, measured) and np.array_equal(back.information, information)


def test_rewired_removed_and_added_edges_are_never_written_stale() -> None:
    graph = quiet(parse_g2o, SYNTHETIC)
    # rewired: 0 -> 2 becomes 1 -> 2 with the same numbers: printed from the arrays
    out = format_g2o(replace(graph, edge_i=np.array([0, 1, 1])))
    assert "EDGE_SE3:QUAT 1 2 2.000001 0.1 0.0" in out and "EDGE_SE3:QUAT 0 2 " not in out
    # removed, with the record of each edge kept in step: its line goes, the others are copied
    keep = np.array([0, 2])
    fewer = replace(
        graph,
        edge_i=graph.edge_i[keep],
        edge_j=graph.edge_j[keep],
        measured=graph.measured[keep],
        information=graph.information[keep],
        edge_lines=graph.edge_lines[keep],
        edge_tags=graph.edge_tags[keep],
        edge_params=graph.edge_params[keep],
    )
    lines = pieces(SYNTHETIC)
    assert pieces(format_g2o(fewer)) == lines[:10] + lines[11:]
    # removed without the record: every edge printed from the arrays, after the lines read
    bare = replace(
        graph,
        edge_i=graph.edge_i[keep],
        edge_j=graph.edge_j[keep],
        measured=graph.measured[keep],
        information=graph.information[keep],
    )
    out = pieces(format_g2o(bare))
    assert [p for p in out if p.startswith("EDGE_SE3:QUAT")] == out[-2:]
    assert out[-2].startswith("EDGE_SE3:QUAT 0 1 1.0 0.0 0.0 0.0 0.0 0.0 1.0 100.0 ")
    assert same_arrays(quiet(parse_g2o, "".join(out)), bare)


def test_renumbered_vertices_and_changed_fix_are_reprinted() -> None:
    graph = quiet(parse_g2o, SYNTHETIC)
    out = pieces(format_g2o(replace(graph, ids=np.array([10, 11, 12]), fixed=(1,))))
    assert [p.split()[:2] for p in out if is_vertex(p)] == [["VERTEX_SE3:QUAT", str(i)] for i in (10, 11, 12)]
    assert out[7] == "FIX 11\n"  # in place of the old FIX line
    assert [p.split()[1:3] for p in out if p.startswith("EDGE_SE3:QUAT")] == [["10", "11"], ["11", "12"], ["10", "12"]]
    assert out[8] == pieces(SYNTHETIC)[8] and out[-1] == "# the end\n"


def test_composed_vertices_take_the_files_line_end() -> None:
    text = "".join(p for p in pieces(SYNTHETIC) if not is_vertex(p) and not p.startswith("FIX")).replace("\n", "\r\n")
    graph = quiet(parse_g2o, text)
    assert graph.initialised_from_edges == (0, 1, 2)
    out = format_g2o(graph)
    added = [p for p in pieces(out) if is_vertex(p)]
    assert len(added) == 3 and all(p.endswith("\r\n") for p in added)
    assert non_vertex(out) == pieces(text)


def test_graph_without_source_text_writes_lf_and_repr() -> None:
    graph = quiet(parse_g2o, SYNTHETIC.replace("\n", "\r\n"))
    bare = replace(graph, source_text=None)
    out = format_g2o(bare)
    assert "\r" not in out and out.endswith("\n")
    assert "VERTEX_SE3:QUAT 1 1.0 0.0 0.0 0.0 0.0 0.0 1.0\n" in out
    assert "# a pose graph with everything a writer must keep\n" in out and "\n\n" in out
    assert same_arrays(quiet(parse_g2o, out), graph)


def same_arrays(a: PoseGraph, b: PoseGraph) -> bool:
    names = ("ids", "poses", "edge_i", "edge_j", "measured", "information")
    return all(np.array_equal(getattr(a, n), getattr(b, n)) for n in names) and a.fixed == b.fixed
