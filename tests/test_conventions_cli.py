"""posegraph conventions end to end, and the Jacobian-variant comparison behind --graph."""

from __future__ import annotations

import json

import pytest

from posegraph.optimizer import LMParams
from posegraph.conventions.variants import compare_jacobians
from posegraph.graph.synthetic import make_graph

from test_cli import assert_one_line_error, cli


def test_twist_report_prints_every_chart_and_passes_its_checks(tmp_path):
    report = tmp_path / "r.json"
    proc = cli("conventions", "--xi", "0.1", "0.2", "0.3", "1.0", "-2.0", "0.5", "--chart", "gtsam", "--chart",
               "sophus", "--report", str(report))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    for text in ("chart gtsam", "chart sophus", "exp Jacobian", "log Jacobian", "between H_i", "conversion gtsam -> sophus"):
        assert text in proc.stdout
    r = json.loads(report.read_text())
    assert set(r["charts"]) == {"gtsam", "sophus"}
    assert r["checks"]["conversion"]["max_abs_error"] < 1e-8
    assert all(v < 1e-8 for c in r["checks"]["charts"].values() for v in c.values())


def test_random_twists_and_bad_chart():
    proc = cli("conventions", "--random", "12", "--chart", "barfoot", "--chart", "left-rot")
    assert proc.returncode == 0, proc.stderr
    assert "over 12 twist(s)" in proc.stdout
    assert_one_line_error(cli("conventions", "--chart", "euler"), "--chart")
    assert_one_line_error(cli("conventions", "--plot", "x.png"), "--plot")


def test_graph_comparison_table_and_plot(tmp_path):
    plot = tmp_path / "c.png"
    proc = cli("conventions", "--graph", "smallGrid3D", "--init", "file", "--plot", str(plot), "-q")
    assert proc.returncode == 0, proc.stderr
    for name in ("exact", "J ~ 1", "J ~ 1 + xi^/2", "right chart"):
        assert name in proc.stdout
    assert plot.read_bytes()[:4] == b"\x89PNG"
    assert_one_line_error(cli("conventions", "--graph", "intel"), "3D")


def test_exact_jacobians_reach_the_optimum_and_approximations_do_not_do_better():
    g = make_graph("sphere", n_poses=100, seed=9).graph
    used, results = compare_jacobians(g, "file", LMParams(relative_tol=1e-12, absolute_tol=1e-14))
    costs = dict((name, r.final_cost) for name, r in results)
    assert used == "file"
    assert costs["right chart"] == pytest.approx(costs["exact"], rel=1e-9)
    assert costs["J ~ 1"] >= costs["exact"] * (1 - 1e-12)
    assert costs["J ~ 1 + xi^/2"] >= costs["exact"] * (1 - 1e-12)
