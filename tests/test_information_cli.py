"""--information on the command line: optimize, info and conventions --graph on a graph with cubicle's defect."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from posegraph.graph import information as inf
from posegraph.graph.synthetic import break_information, make_graph
from posegraph.io.g2o import read_g2o, write_g2o

from helpers import assert_one_line_error, cli, quiet


@pytest.fixture(scope="module")
def broken(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("broken") / "broken.g2o"
    write_g2o(break_information(make_graph("grid", 125, seed=3).graph, fraction=1 / 3, seed=4), path)
    return path


def edge_lines(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines(keepends=True) if not line.startswith("VERTEX")]


@pytest.mark.parametrize("mode", ["clip", "block-diagonal", "isotropic"])
def test_optimize_reads_in_each_mode_writes_the_files_information_and_reports_it(broken, tmp_path, mode) -> None:
    out, report = tmp_path / "out.g2o", tmp_path / "r.json"
    run = cli("optimize", str(broken), "-o", str(out), "--report", str(report), "--information", mode)
    assert run.returncode == 0, run.stderr
    graph = quiet(read_g2o, broken, information=mode)
    [warning] = [line for line in run.stderr.splitlines() if "positive definite" in line]
    assert warning.startswith(f"warning: {broken}: {graph.repaired.size} of {graph.num_edges} information matrices")
    assert edge_lines(out) == edge_lines(broken)  # the file's information, byte for byte
    info = json.loads(report.read_text())["information"]
    assert info == {
        "mode": mode,
        "repaired": graph.repaired.size,
        "repaired_lines": graph.edge_lines[graph.repaired].tolist(),
    }


def test_strict_refuses_with_the_count_the_first_lines_and_the_cause(broken, tmp_path) -> None:
    out = tmp_path / "out.g2o"
    run = cli("optimize", str(broken), "-o", str(out), "--information", "strict")
    graph = quiet(read_g2o, broken)
    first = graph.edge_lines[graph.repaired[:5]].tolist()
    shown = f"lines {', '.join(map(str, first))}, ..."
    assert_one_line_error(run, f"{broken}:{first[0]}:", f"{graph.repaired.size} of {graph.num_edges}", shown, "cross")
    assert not out.exists()


def test_info_describes_a_broken_graph_in_the_default_mode(broken) -> None:
    run = cli("info", str(broken))
    assert run.returncode == 0, run.stderr
    [row] = [line for line in run.stdout.splitlines() if line.startswith("information matrices")]
    assert inf.diagnose(quiet(read_g2o, broken).information).ok  # what clip read is sound; the file is not:
    raw = quiet(read_g2o, broken)
    assert f"{raw.repaired.size} indefinite (cross terms at (z, roll), (z, pitch)) of {raw.num_edges}" in row
    assert row.endswith(f"{raw.repaired.size} read by clip")
    sound = cli("info", "smallGrid3D")
    assert "all 297 positive definite" in sound.stdout


def test_conventions_graph_takes_the_mode_too(broken, tmp_path) -> None:
    report = tmp_path / "r.json"
    run = cli("conventions", "--graph", str(broken), "--information", "isotropic", "--report", str(report), "-q")
    assert run.returncode == 0, run.stderr
    exact = next(line for line in run.stdout.splitlines() if line.startswith("exact "))
    cost = json.loads(report.read_text())["variants"]["exact"]["final_cost"]
    assert np.isfinite(cost) and f"{cost:.10g}" in exact
    assert cli("conventions", "--graph", str(broken), "--information", "strict").returncode == 2
