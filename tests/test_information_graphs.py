"""Graphs whose information matrices are broken as cubicle.g2o's are: read in every mode, optimised
to a local minimum that GTSAM's own LM confirms, written back with the file's information text."""

from __future__ import annotations

import warnings
from dataclasses import replace

import gtsam
import numpy as np
import pytest

import posegraph
from posegraph.bridge import to_gtsam
from posegraph.errors import InputError
from posegraph.graph import information as inf
from posegraph.graph.synthetic import break_information, make_graph
from posegraph.io.g2o import format_g2o, parse_g2o


@pytest.fixture(scope="module")
def broken_text() -> str:
    graph = make_graph("sphere", 300, seed=5).graph
    return format_g2o(break_information(graph, fraction=1 / 3, seed=6))


def read(text: str, mode: str) -> tuple[posegraph.PoseGraph, list[str]]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        graph = parse_g2o(text, name="broken.g2o", information=mode)
    return graph, [str(w.message) for w in caught]


def gtsam_lm(graph: posegraph.PoseGraph, poses: np.ndarray) -> float:
    """GTSAM's own LM (default parameters, first pose held by a tight prior) from ``poses``: its final cost."""
    factors, values = to_gtsam(graph.with_poses(poses))
    factors.add(gtsam.PriorFactorPose3(0, gtsam.Pose3(poses[0]), gtsam.noiseModel.Isotropic.Sigma(6, 1e-6)))
    return float(factors.error(gtsam.LevenbergMarquardtOptimizer(factors, values).optimize()))


def non_vertex_lines(text: str) -> list[str]:
    return [line for line in text.splitlines(keepends=True) if not line.startswith("VERTEX")]


@pytest.mark.parametrize("mode", ["clip", "block-diagonal", "isotropic"])
def test_each_mode_reaches_a_local_minimum_and_keeps_the_files_information(broken_text, mode) -> None:
    graph, _ = read(broken_text, mode)
    assert inf.diagnose(graph.information).ok  # what the mode read is positive definite
    result = posegraph.solve(graph)
    assert result.final_cost < result.initial_cost
    written = format_g2o(graph.with_poses(result.poses))
    assert non_vertex_lines(written) == non_vertex_lines(broken_text)  # the information text as in the file
    again, _ = read(written, mode)
    np.testing.assert_array_equal(again.information, graph.information)  # read back the same way
    cost = posegraph.optimizer.graph_cost(again)
    assert cost == pytest.approx(result.final_cost, rel=1e-12)
    from_result = gtsam_lm(again, again.poses)
    assert cost - from_result < 1e-6 * cost  # GTSAM's LM cannot go lower: a local minimum
    assert cost <= gtsam_lm(graph, graph.poses) * (1 + 1e-9)  # and no higher than GTSAM from the file's poses


def test_the_warning_counts_and_names_the_broken_edges(broken_text) -> None:
    graph, notes = read(broken_text, "clip")
    m = graph.num_edges
    raw = break_information(make_graph("sphere", 300, seed=5).graph, fraction=1 / 3, seed=6).information
    count = inf.diagnose(raw).broken.size
    assert count == round(m / 3)
    [note] = [n for n in notes if "positive definite" in n]
    assert note.startswith(f"broken.g2o: {count} of {m} information matrices are not positive definite")
    assert "cross terms at (z, roll), (z, pitch)" in note or "cross terms at (z, pitch), (z, roll)" in note
    assert "repaired by clip" in note
    assert np.array_equal(graph.repaired, inf.diagnose(raw).broken)
    lines = graph.edge_lines[graph.repaired[:5]].tolist()
    assert f"lines {', '.join(map(str, lines))}, ..." in note


def test_strict_refuses_with_the_count_and_the_first_five_lines(broken_text) -> None:
    clip, _ = read(broken_text, "clip")
    with pytest.raises(InputError) as refused:
        parse_g2o(broken_text, name="broken.g2o", information="strict")
    text = str(refused.value)
    first = clip.edge_lines[clip.repaired[:5]].tolist()
    assert text.startswith(f"broken.g2o:{first[0]}: {clip.repaired.size} of {clip.num_edges} information matrices")
    assert f"lines {', '.join(map(str, first))}, ..." in text and "refused" in text


def test_a_sound_file_reads_the_same_in_clip_and_strict() -> None:
    text = format_g2o(make_graph("grid", 64, seed=2).graph)
    clip, notes = read(text, "clip")
    strict, _ = read(text, "strict")
    np.testing.assert_array_equal(clip.information, strict.information)
    assert clip.repaired.size == 0 and not [n for n in notes if "positive definite" in n]


@pytest.mark.parametrize("mode", ["block-diagonal", "isotropic"])
def test_a_block_with_no_positive_eigenvalue_is_refused_by_the_block_modes(mode) -> None:
    """Nothing to clip in a zero (or negative definite) rotation block: one line, the edge's line; clip reads it."""
    graph = make_graph("grid", 27, seed=1).graph
    info = graph.information.copy()
    info[5, 3:, 3:] *= -1.0  # the rotation block negative definite
    text = format_g2o(replace(graph, information=info))
    with pytest.raises(InputError) as refused:
        parse_g2o(text, name="b.g2o", information=mode)
    line = int(parse_g2o(format_g2o(graph), name="g").edge_lines[5])
    assert str(refused.value).startswith(f"b.g2o:{line}: --information {mode}: a diagonal block")
    clipped, _ = read(text, "clip")
    assert inf.diagnose(clipped.information).ok and clipped.repaired.tolist() == [5]
    with pytest.raises(ValueError, match="no positive eigenvalue"):
        inf.isotropic(info)
