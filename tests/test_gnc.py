"""Graduated non-convexity (posegraph.optimizer.gnc): the TLS weights and mu schedule against their formulas,
outliers recovered on synthetic graphs, GTSAM's GncOptimizer alongside, and the command line's report,
summary, --drop-outliers output and plot."""

from __future__ import annotations

import json

import numpy as np
import pytest

from posegraph.graph.synthetic import add_false_loop_closures, make_graph
from posegraph.io import datasets
from posegraph.io.g2o import read_g2o, write_g2o
from posegraph.optimizer import GncParams, parse_robust, solve
from posegraph.optimizer.gnc import (
    CHI2_99,
    MU_MIN,
    default_threshold,
    edge_r2,
    initial_mu,
    known_inlier_edges,
    tls_costs,
    tls_weights,
)
from posegraph.optimizer.result import Result

from helpers import assert_one_line_error, cli


@pytest.fixture(scope="module")
def synth():
    return make_graph("grid", n_poses=64, seed=0, n_outliers=4)


@pytest.fixture(scope="module")
def gnc_result(synth):
    return solve(synth.graph, init="file", gnc=GncParams())


# -- the formulas -----------------------------------------------------------------------------------


def test_tls_weights_follow_the_paper_and_gtsam():
    """w = 1 below mu/(mu+1) c2, 0 above (mu+1)/mu c2, sqrt(c2 mu (mu+1) / r2) - mu between (eq. 14)."""
    rng = np.random.default_rng(1)
    c2 = 16.8
    for mu in (1e-6, 0.01, 0.5, 1.0, 7.0, 1e4):
        r2 = np.concatenate([rng.uniform(0, 3 * c2, 200), [mu / (mu + 1) * c2, (mu + 1) / mu * c2, 0.0]])
        w = tls_weights(r2, mu, c2)
        for x, got in zip(r2, w):
            if x <= mu / (mu + 1) * c2:
                want = 1.0
            elif x >= (mu + 1) / mu * c2:
                want = 0.0
            else:
                want = np.sqrt(c2 * mu * (mu + 1) / x) - mu
            assert got == pytest.approx(want, abs=1e-12)
        assert ((w >= 0) & (w <= 1)).all()
    # continuous at both ends of the middle band
    mu = 0.3
    lo, hi = mu / (mu + 1) * c2, (mu + 1) / mu * c2
    assert tls_weights(np.array([lo * (1 + 1e-12)]), mu, c2)[0] == pytest.approx(1.0, abs=1e-9)
    assert tls_weights(np.array([hi * (1 - 1e-12)]), mu, c2)[0] == pytest.approx(0.0, abs=1e-9)


def test_initial_mu_is_remark_5():
    c2 = 10.0
    r2 = np.array([1.0, 4.0, 40.0, 9.0])
    assert initial_mu(r2, c2) == pytest.approx(c2 / (2 * 40.0 - c2))
    assert initial_mu(np.array([1.0, 4.9]), c2) == -1.0  # 2 r2 <= c2 everywhere: nothing to do
    assert initial_mu(np.array([1e12]), c2) == MU_MIN


def test_thresholds_are_gtsams():
    """c2 = chi2_inv(0.99, dof) = 2 barcSq of GTSAM's setInlierCostThresholdsAtProbability(0.99)."""
    import gtsam

    g3 = make_graph("grid", n_poses=8, seed=1).graph
    from posegraph.bridge import to_gtsam

    edges, values = to_gtsam(g3)
    opt = gtsam.GncLMOptimizer(edges, values, gtsam.GncLMParams())
    opt.setInlierCostThresholdsAtProbability(0.99)
    assert 2 * opt.getInlierCostThresholds()[0] == pytest.approx(CHI2_99[6], rel=1e-12)
    assert default_threshold(3) == CHI2_99[6] and default_threshold(2) == CHI2_99[3]
    graph2 = gtsam.NonlinearFactorGraph()
    graph2.add(gtsam.BetweenFactorPose2(0, 1, gtsam.Pose2(1, 0, 0), gtsam.noiseModel.Unit.Create(3)))
    v2 = gtsam.Values()
    v2.insert(0, gtsam.Pose2())
    v2.insert(1, gtsam.Pose2())
    opt2 = gtsam.GncLMOptimizer(graph2, v2, gtsam.GncLMParams())
    assert 2 * opt2.getInlierCostThresholds()[0] == pytest.approx(CHI2_99[3], rel=1e-12)


def test_tls_costs_and_known_inliers():
    r2 = np.array([1.0, 30.0, 50.0])
    assert tls_costs(r2, 10.0, np.array([2])).tolist() == [0.5, 5.0, 25.0]
    ids = np.array([0, 1, 2, 5])
    i, j = np.array([0, 1, 0, 3]), np.array([1, 2, 3, 2])
    assert known_inlier_edges(ids, i, j, "odometry").tolist() == [0, 1]
    assert known_inlier_edges(ids, i, j, "none").size == 0


# -- the run ----------------------------------------------------------------------------------------


def test_gnc_recovers_the_outliers_exactly(synth, gnc_result):
    robust = gnc_result.robust
    np.testing.assert_array_equal(robust.rejected, synth.outliers)
    assert robust.weights.shape == (synth.graph.num_edges,)
    np.testing.assert_array_equal(robust.weights[synth.outliers], 0.0)
    assert (np.delete(robust.weights, synth.outliers) == 1.0).all()
    assert gnc_result.termination.startswith("converged")
    assert gnc_result.final_cost < gnc_result.initial_cost


@pytest.mark.parametrize("seed", [1, 2])
def test_gnc_recovers_the_outliers_of_other_graphs(seed):
    s = make_graph("grid", n_poses=64, seed=seed, n_outliers=4)
    np.testing.assert_array_equal(solve(s.graph, init="file", gnc=GncParams()).robust.rejected, s.outliers)


def test_the_schedule_is_the_documented_one(synth, gnc_result):
    """mu0 from the start's residuals (Remark 5), then x1.4 per reweighted solve; the weights at the end are the
    TLS weights of the last mu at the poses before the last reweighted solve (binary, within the tolerance)."""
    g = synth.graph
    robust = gnc_result.robust
    c2 = CHI2_99[6]
    assert robust.threshold == c2
    assert robust.mu[0] == pytest.approx(initial_mu(edge_r2(g), c2), rel=1e-12)
    ratios = np.array(robust.mu[1:]) / np.array(robust.mu[:-1])
    np.testing.assert_allclose(ratios, 1.4, rtol=1e-12)
    assert np.all(np.abs(robust.weights - np.round(robust.weights)) <= 1e-4)
    assert gnc_result.iterations == len(robust.mu) + 2  # the least-squares solve, the reweighted ones, the polish
    # at the result, every kept edge is an inlier by the threshold, every rejected one an outlier
    r2 = edge_r2(g, gnc_result.poses)
    assert (r2[robust.weights == 1] <= c2).all() and (r2[robust.rejected] > c2).all()


def test_gnc_matches_gtsams_gnc(synth, gnc_result):
    other = solve(synth.graph, backend="gtsam", init="file", gnc=GncParams())
    np.testing.assert_array_equal(other.robust.rejected, gnc_result.robust.rejected)
    assert other.final_cost == pytest.approx(gnc_result.final_cost, rel=1e-6)
    assert other.iterations > 1  # read from GTSAM's summary


def test_the_result_is_the_optimum_without_the_outliers(synth, gnc_result):
    from posegraph.cli.optimize_cmd import without_edges
    from posegraph.optimizer import LMParams, graph_cost

    clean = without_edges(synth.graph, synth.outliers)
    best = solve(clean, init="file", params=LMParams(relative_tol=1e-12))
    assert graph_cost(clean, gnc_result.poses) == pytest.approx(best.final_cost, rel=1e-6)


@pytest.fixture(scope="module")
def small_grid():
    """smallGrid3D with 10% false loop closures (seed 0), where TLS at the 0.99 quantile also drops true edges."""
    graph = datasets.load("smallGrid3D")
    noisy, outliers = add_false_loop_closures(graph, 0.1, seed=0)
    return graph, noisy, outliers


def test_readmission_gives_back_the_true_edges_tls_rejects(small_grid):
    graph, noisy, outliers = small_grid
    plain = solve(noisy, init="file", gnc=GncParams(readmit=False))
    full = solve(noisy, init="file", gnc=GncParams())
    wrongly = np.setdiff1d(plain.robust.rejected, outliers)
    assert wrongly.size > 0 and np.isin(outliers, plain.robust.rejected).all()
    assert plain.robust.readmitted == ()
    np.testing.assert_array_equal(full.robust.rejected, outliers)
    np.testing.assert_array_equal(np.sort(full.robust.readmitted), wrongly)
    # TLS prefers dropping them (its cost is lower), yet each fits within the threshold once it is back
    c2 = CHI2_99[6]
    known = known_inlier_edges(noisy.ids, noisy.edge_i, noisy.edge_j, "odometry")
    assert (
        tls_costs(edge_r2(noisy, plain.poses), c2, known).sum() < tls_costs(edge_r2(noisy, full.poses), c2, known).sum()
    )
    r2 = edge_r2(noisy, full.poses)
    assert (r2[list(full.robust.readmitted)] <= c2).all()
    assert (r2[outliers] > c2).all()
    # and the result is the optimum of the graph without the false edges
    from posegraph.optimizer import LMParams, graph_cost

    best = solve(graph, init="file", params=LMParams(relative_tol=1e-12))
    assert graph_cost(graph, full.poses) == pytest.approx(best.final_cost, rel=1e-6)
    assert full.robust.to_dict()["readmitted_edges"] == list(full.robust.readmitted)


def test_readmission_stops_at_the_first_edge_that_does_not_fit(small_grid):
    """Every rejected edge has a larger residual at the result than any readmitted one had when it was tried:
    the pass goes in increasing order and the first misfit (a false edge here) ends it."""
    _, noisy, outliers = small_grid
    plain = solve(noisy, init="file", gnc=GncParams(readmit=False))
    full = solve(noisy, init="file", gnc=GncParams())
    r2 = edge_r2(noisy, plain.poses)
    tried = r2[list(full.robust.readmitted)]
    np.testing.assert_array_equal(tried, np.sort(tried))
    assert r2[outliers].min() > tried.max()


def test_refusals_name_the_parameter():
    g = make_graph("grid", n_poses=8, seed=1).graph
    from factors.loss import Huber

    with pytest.raises(ValueError, match=r"^robust"):
        solve(g, loss=Huber(1.0), gnc=GncParams())
    with pytest.raises(ValueError, match=r"^backend gtsam-custom"):
        solve(g, backend="gtsam-custom", gnc=GncParams())
    with pytest.raises(ValueError, match=r"^robust gnc threshold"):
        GncParams(threshold=-1.0)
    with pytest.raises(ValueError, match=r"^known_inliers"):
        GncParams(known_inliers="loops")
    assert parse_robust("gnc:20")[1].threshold == 20.0
    assert parse_robust("gnc")[1].threshold is None
    assert parse_robust("huber:1")[1] is None


def test_edge_r2_2d_is_gtsams_error():
    """2D: 2 x GTSAM's BetweenFactorPose2 error, where the edge's angle is not small (below, GTSAM's Pose2
    Logmap cancels; posegraph's is the accurate one, see test_solve's test_se2_log_is_accurate_at_every_angle)."""
    from posegraph.bridge import to_gtsam
    from posegraph.io import datasets

    from helpers import quiet

    g = quiet(datasets.load, "intel")
    edges, values = to_gtsam(g)
    want = 2 * np.array([edges.at(k).error(values) for k in range(edges.size())])
    rel = np.linalg.inv(g.poses[g.edge_i] @ g.measured) @ g.poses[g.edge_j]
    large = np.abs(np.arctan2(rel[:, 1, 0], rel[:, 0, 0])) > 1e-2
    assert large.sum() > 100
    np.testing.assert_allclose(edge_r2(g)[large], want[large], rtol=1e-12, atol=1e-14)


# -- the command line -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def graph_file(tmp_path_factory, synth):
    path = tmp_path_factory.mktemp("gnc") / "outliers.g2o"
    write_g2o(synth.graph, path)
    return path


def test_cli_report_summary_plot_and_drop(tmp_path, graph_file, synth):
    kept, dropped = tmp_path / "all.g2o", tmp_path / "dropped.g2o"
    report, plot = tmp_path / "r.json", tmp_path / "p.png"
    args = ("optimize", str(graph_file), "--robust", "gnc", "--init", "file", "-q")
    proc = cli(*args, "-o", str(kept), "--report", str(report), "--plot", str(plot))
    assert proc.returncode == 0, proc.stderr
    assert f"GNC rejected {synth.outliers.size} of {synth.graph.num_edges} edges" in proc.stdout
    data = json.loads(report.read_text())
    gnc = data["gnc"]
    assert gnc["rejected"] == synth.outliers.size and gnc["known_inliers"] == "odometry"
    assert len(gnc["edge_weights"]) == synth.graph.num_edges
    source = graph_file.read_text().splitlines()
    lines = [e["line"] for e in gnc["rejected_edges"]]
    for e in gnc["rejected_edges"]:
        fields = source[e["line"] - 1].split()
        assert fields[0] == "EDGE_SE3:QUAT" and (int(fields[1]), int(fields[2])) == (e["from"], e["to"])
        assert e["weight"] < 0.5
    assert [e["edge"] for e in gnc["rejected_edges"]] == synth.outliers.tolist()
    assert plot.stat().st_size > 0

    # every edge kept verbatim by default; --drop-outliers leaves out the rejected edges' lines only
    out_all = kept.read_text().splitlines()
    edges_in = [s for s in source if s.startswith("EDGE")]
    assert [s for s in out_all if s.startswith("EDGE")] == edges_in
    proc = cli(*args, "-o", str(dropped), "--drop-outliers")
    assert proc.returncode == 0, proc.stderr
    out_dropped = dropped.read_text().splitlines()
    assert out_dropped == [s for k, s in enumerate(out_all, 1) if k not in set(lines)]
    assert read_g2o(dropped).num_edges == synth.graph.num_edges - synth.outliers.size


def test_cli_refusals(tmp_path, graph_file):
    out = str(tmp_path / "o.g2o")
    assert_one_line_error(cli("optimize", str(graph_file), "-o", out, "--drop-outliers"), "--drop-outliers")
    assert_one_line_error(cli("optimize", str(graph_file), "-o", out, "--robust", "gnc:abc"), "--robust")
    assert_one_line_error(cli("optimize", str(graph_file), "-o", out, "--robust", "gnc:-2"), "--robust")
    assert_one_line_error(cli("optimize", str(graph_file), "--robust", "gnc", "--drop-outliers"), "--output")


def test_readmission_refuses_an_edge_that_pushes_a_kept_one_over_the_threshold():
    """Edge 1 fits once back (r2 12 < c2), but edge 0, kept, then goes to 20 > c2: edge 1 stays out, and the
    pass ends there (edge 2 is not tried).  A fake problem stands for the solver: r2 by the weights solved."""
    from types import SimpleNamespace

    from posegraph.optimizer.gnc import readmit

    c2 = 16.8
    table = {
        "start": np.array([10.0, 30.0, 40.0]),
        (1.0, 1.0, 0.0): np.array([20.0, 12.0, 40.0]),
        (1.0, 0.0, 1.0): np.array([10.0, 30.0, 5.0]),
    }

    class Problem:
        def __init__(self) -> None:
            self.tried: list[tuple[float, ...]] = []

        def r2(self, poses):
            return table[poses]

        def solve(self, weights, start):
            key = tuple(float(w) for w in weights)
            self.tried.append(key)
            return SimpleNamespace(poses=key, iterations=1, termination="converged: relative decrease")

    problem = Problem()
    weights = np.array([1.0, 0.0, 0.0])
    start = SimpleNamespace(poses="start")
    out_weights, result, readmitted, iterations = readmit(problem, weights, start, np.zeros(0, dtype=np.intp), c2)
    assert readmitted == [] and result is start and iterations == 1
    np.testing.assert_array_equal(out_weights, weights)
    assert problem.tried == [(1.0, 1.0, 0.0)]


def test_a_ctrl_c_during_readmission_is_passed_on():
    """A trial solve interrupted: readmission stops and hands back the last accepted poses marked interrupted,
    so that GNC (and its restarts) stop too."""
    from types import SimpleNamespace

    from posegraph.optimizer.gnc import readmit

    class Problem:
        def r2(self, poses):
            return np.array([10.0, 12.0])

        def solve(self, weights, start):
            return SimpleNamespace(poses="partial", iterations=2, termination="interrupted")

    start = Result.unchanged("start", 1.0, "converged: GNC weights binary")
    weights, result, readmitted, iterations = readmit(Problem(), np.array([1.0, 0.0]), start, np.zeros(0, int), 16.8)
    np.testing.assert_array_equal(weights, [1.0, 0.0])
    assert readmitted == [] and iterations == 2
    assert result.termination == "interrupted" and result.poses == "start"


def test_the_variance_factor_is_one_where_the_information_is_the_noise(synth, gnc_result):
    """Synthetic noise drawn from the information: the kept edges' a posteriori variance factor is 1 within
    5 standard deviations of its chi-square (sqrt(2 / r), r the redundancy); no note then."""
    robust = gnc_result.robust
    g = synth.graph
    r = 6 * (int((robust.weights >= 0.5).sum()) - (g.num_vertices - 1))
    assert abs(robust.variance_factor - 1.0) < 5 * np.sqrt(2.0 / r)
    assert robust.to_dict()["variance_factor"] == robust.variance_factor
    assert not any("variance factor" in note for note in gnc_result.notes)


def test_information_far_weaker_than_the_noise_is_noted(synth):
    """The same graph with every information matrix divided by 1e4: the variance factor is 1e-4 of the
    calibrated one at the same result, and the note says so and points to a threshold in the graph's units."""
    from dataclasses import replace as dc_replace

    from posegraph.optimizer.gnc import variance_factor

    weak = dc_replace(synth.graph, information=synth.graph.information * 1e-4)
    result = solve(weak, init="file", gnc=GncParams())
    factor = result.robust.variance_factor
    g = synth.graph
    calibrated = variance_factor(
        edge_r2(g, result.poses), result.robust.weights, g.edge_i, g.edge_j, g.num_vertices, [0], 6
    )
    assert factor == pytest.approx(1e-4 * calibrated, rel=1e-12)
    (note,) = [n for n in result.notes if "variance factor" in n]
    assert f"{factor:.3g}" in note and "weaker" in note and "gnc:THRESH" in note


def test_the_variance_factor_counts_the_free_poses_of_each_kept_piece():
    """Redundancy = dof (kept edges - free poses), a piece of the kept edges without a fixed pose having one
    pose fewer (its gauge): poses 0-1-2 (0 fixed) with 4 kept edges, poses 3-4 floating with 2, one edge
    rejected: 6 (6 - (5 - 1 - 1)) = 18."""
    from posegraph.optimizer.gnc import variance_factor

    i = np.array([0, 1, 0, 0, 3, 3, 2])
    j = np.array([1, 2, 2, 2, 4, 4, 3])
    weights = np.array([1, 1, 1, 1, 1, 1, 0.0])
    r2 = np.array([1, 2, 3, 4, 5, 6, 1000.0])
    assert variance_factor(r2, weights, i, j, 5, np.array([0]), 6) == pytest.approx(21 / 18, rel=1e-15)
    assert np.isnan(variance_factor(r2[:2], weights[:2], i[:2], j[:2], 3, np.array([0]), 6))  # no redundancy


def test_a_graph_that_fits_exactly_has_variance_factor_zero_and_no_note():
    poses = np.tile(np.eye(4), (4, 1, 1))
    poses[:, 0, 3] = np.arange(4.0)
    step = np.eye(4)
    step[0, 3] = 1.0
    close = np.eye(4)
    close[0, 3] = 3.0
    from posegraph.graph import PoseGraph

    graph = PoseGraph(
        dim=3,
        ids=np.arange(4),
        poses=poses,
        edge_i=np.array([0, 1, 2, 0]),
        edge_j=np.array([1, 2, 3, 3]),
        measured=np.stack([step, step, step, close]),
        information=np.tile(np.eye(6), (4, 1, 1)),
    )
    result = solve(graph, init="file", gnc=GncParams())
    assert result.robust.variance_factor == 0.0
    assert not any("variance factor" in note for note in result.notes)
