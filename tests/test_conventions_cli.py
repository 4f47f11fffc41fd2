"""posegraph conventions end to end, and the Jacobian-variant comparison behind --graph."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest

from posegraph import conventions as cv
from posegraph.conventions.variants import compare_jacobians
from posegraph.graph.synthetic import make_graph
from posegraph.optimizer import LMParams

from helpers import assert_one_line_error, cli


def test_twist_report_prints_every_chart_and_passes_its_checks(tmp_path):
    report = tmp_path / "r.json"
    xi = ["--xi", "0.1", "0.2", "0.3", "1.0", "-2.0", "0.5"]
    proc = cli("conventions", *xi, "--chart", "gtsam", "--chart", "sophus", "--report", str(report))
    assert proc.returncode == 0, proc.stderr
    shown = ("chart gtsam", "chart sophus", "exp Jacobian", "log Jacobian", "between H_i", "conversion gtsam -> sophus")
    for text in shown:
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
    assert_one_line_error(cli("conventions", "--random", "0"), "--random must be at least 1")


def test_help_names_every_chart_of_the_library():
    proc = cli("conventions", "--help")
    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())
    for name in [*cv.CHARTS, *cv.ALIASES]:
        assert name in text, name
    assert "sophus = manif = jaxlie" in text


@dataclass(frozen=True)
class _WrongExp(cv.Chart):
    def exp_jacobian(self, xi):
        return np.eye(6)  # J ~ 1: wrong away from zero


def test_the_checks_judge_every_chart_by_central_differences():
    twists = cv.sample_twists(5)  # angles 0, 1e-9, 1e-5, pi - 1e-4 and one at random
    assert twists.shape == (5, 6) and np.linalg.norm(twists[3, 3:]) == pytest.approx(np.pi - 1e-4)
    checks = cv.check_jacobians(list(cv.CHARTS.values()), twists)
    assert checks.passed and checks.twists == 5 and set(checks.charts) == set(cv.CHARTS)
    conversion = checks.to_dict()["conversion"]
    assert conversion == {"from": "barfoot", "to": "left-rot", "max_abs_error": checks.conversion_error}
    bad = cv.check_jacobians([_WrongExp("wrong", "left", "rho-phi")], twists[4:])
    assert not bad.passed and bad.charts["wrong"]["exp"] > 0.1 and bad.charts["wrong"]["log"] < cv.CHECK_TOL
    with pytest.raises(ValueError, match="n must be at least 1"):
        cv.sample_twists(0)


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
    comparison = compare_jacobians(g, "file", LMParams(relative_tol=1e-12, absolute_tol=1e-14))
    costs = {v.name: v.result.final_cost for v in comparison.variants}
    assert comparison.init == "file"
    assert costs["right chart"] == pytest.approx(costs["exact"], rel=1e-9)
    assert costs["J ~ 1"] >= costs["exact"] * (1 - 1e-12)
    assert costs["J ~ 1 + xi^/2"] >= costs["exact"] * (1 - 1e-12)
