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
    assert r["checks"]["conversion"]["max_error"] < 1e-14 and r["checks"]["conversion"]["judge"] == "complex-step"
    entries = [v for c in r["checks"]["charts"].values() for v in c.values()]
    assert len(entries) == 2 * len(cv.JACOBIANS) and all(v["max_error"] < 1e-13 for v in entries)


def test_random_twists_and_bad_chart():
    proc = cli("conventions", "--random", "12", "--chart", "barfoot", "--chart", "left-rot")
    assert proc.returncode == 0, proc.stderr
    assert "over 12 example(s)" in proc.stdout and "n/a" not in proc.stdout  # complex step: near pi too
    near_pi = ["--xi", "0.1", "0.2", "0.3", "0", "0", str(np.pi - 1e-4)]
    five = cli("conventions", *near_pi, "--chart", "ceres", "--judge", "five-point")
    assert five.returncode == 0, five.stderr
    log_row = next(line for line in five.stdout.splitlines() if line.startswith("log "))
    assert "n/a (near pi)" in log_row and "0.0e+00" not in log_row  # the twist at pi - 1e-4 is not judged
    assert_one_line_error(cli("conventions", "--chart", "euler"), "--chart")
    assert_one_line_error(cli("conventions", "--plot", "x.png"), "--plot")
    assert_one_line_error(cli("conventions", "--random", "0"), "--random must be at least 1")


def test_help_names_every_chart_of_the_library():
    proc = cli("conventions", "--help")
    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())
    for name in [*cv.CHARTS, *cv.ALIASES]:
        assert name in text, name
    assert "sophus = manif = jaxlie" in text and "ceres = ceres-eigen" in text


def test_ceres_and_g2o_charts_given_poses_point_and_alpha(tmp_path):
    report = tmp_path / "r.json"
    poses = ["--ti", "1", "2", "3", "0.1", "0.2", "0.3", "0.9", "--tj", "-1", "0.5", "2", "0", "0.6", "0", "0.8"]
    poses += ["--z", "-2", "-1.5", "-1", "-0.1", "0.4", "-0.2", "0.9", "--point", "1", "1", "1", "--alpha", "0.7"]
    proc = cli("conventions", "--chart", "ceres", "--chart", "g2o", *poses, "--report", str(report))
    assert proc.returncode == 0, proc.stderr
    for text in ("chart ceres", "chart g2o", "act d(Tp)/dT", "interpolation", "conversion ceres -> g2o"):
        assert text in proc.stdout
    r = json.loads(report.read_text())
    assert r["example"]["alpha"] == 0.7 and r["example"]["point"] == [1.0, 1.0, 1.0]
    np.testing.assert_allclose(np.array(r["example"]["ti"])[:3, 3], [1, 2, 3])
    assert_one_line_error(cli("conventions", "--ti", "0", "0", "0", "0", "0", "0", "0"), "--ti")


def test_convert_covariance_from_the_command_line(tmp_path):
    cov = tmp_path / "cov.txt"
    rng = np.random.default_rng(3)
    g = rng.normal(size=(6, 6))
    sigma = g @ g.T + np.eye(6)
    cov.write_text("\n".join(" ".join(repr(float(v)) for v in row) for row in sigma) + "\n")
    pose = ["--pose", "1", "2", "3", "0.1", "0.2", "0.3", "0.9"]
    for a, b in (("gtsam", "barfoot"), ("g2o", "ceres")):
        proc = cli("conventions", "--convert-covariance", a, b, *pose, "--cov", str(cov))
        assert proc.returncode == 0, proc.stderr
        printed = np.array(
            [[float(v) for v in line.split()] for line in proc.stdout.split("Sigma_b =\n")[1].splitlines()]
        )
        from posegraph.lie.rotations import homogeneous, normalise_quaternion, quaternion_to_matrix

        q, _ = normalise_quaternion(np.array([0.1, 0.2, 0.3, 0.9]))
        t = homogeneous(quaternion_to_matrix(q), np.array([1.0, 2.0, 3.0]))
        np.testing.assert_array_equal(printed, cv.convert_covariance(sigma, cv.chart(a), cv.chart(b), t))
        assert ("D = diag(1, 1, 1, 1/2, 1/2, 1/2)" in proc.stdout) == (a == "g2o")
    cov.write_text("1 2 3\n")
    assert_one_line_error(cli("conventions", "--convert-covariance", "gtsam", "g2o", *pose, "--cov", str(cov)), "36")
    assert_one_line_error(cli("conventions", "--convert-covariance", "gtsam", "g2o", "--cov", str(cov)), "--pose")
    assert_one_line_error(cli("conventions", *pose), "--pose goes with --convert-covariance")


@dataclass(frozen=True)
class _WrongExp(cv.Chart):
    def exp_jacobian(self, xi):
        return np.eye(6)  # J ~ 1: wrong away from zero


def test_the_checks_judge_every_chart_by_central_differences():
    twists = cv.sample_twists(5)  # angles 0, 1e-9, 1e-5, pi - 1e-4 and one at random
    assert twists.shape == (5, 6) and np.linalg.norm(twists[3, 3:]) == pytest.approx(np.pi - 1e-4)
    checks = cv.check_jacobians(list(cv.ALL_CHARTS.values()), twists)
    assert checks.passed and checks.twists == 5 and set(checks.charts) == set(cv.ALL_CHARTS)
    assert checks.worst < 1e-13  # the complex step resolves what five-point (~1e-11) cannot
    conversion = checks.to_dict()["conversion"]
    assert conversion == {"from": "barfoot", "to": "g2o", "max_error": checks.conversion_error, "judge": "complex-step"}
    five = cv.check_jacobians([cv.chart("barfoot")], twists, judge="five-point")
    assert five.passed and five.charts["barfoot"]["log"] is not None and five.judges["barfoot"]["log"] == "five-point"
    near_pi = cv.check_jacobians([cv.chart("barfoot")], twists[3:4], judge="five-point")
    assert near_pi.charts["barfoot"]["log"] is None and near_pi.judges["barfoot"]["log"] == "n/a (near pi)"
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
