"""posegraph.optimizer: every backend and initialisation on synthetic graphs, gauge handling,
robust losses against an outlier loop closure, and the result's bookkeeping."""

from __future__ import annotations

from dataclasses import replace
from itertools import pairwise

import numpy as np
import pytest

from factors import Cauchy, Huber
from posegraph.bridge import custom_factors
from posegraph.graph import PoseGraph
from posegraph.graph.synthetic import make_graph
from posegraph.lie import se3
from posegraph.optimizer import BACKENDS, INITS, LMParams, graph_cost, solve
from posegraph.optimizer.lm import LevenbergMarquardt
from posegraph.optimizer.params import CHORDAL_LAMBDA_INITIAL, GTSAM_LAMBDA_INITIAL
from posegraph.optimizer.problem import between_factors

from helpers import gtsam_poses, gtsam_values

TIGHT = LMParams(relative_tol=1e-12, absolute_tol=1e-14)


@pytest.fixture(scope="module")
def sphere():
    return make_graph("sphere", n_poses=64, seed=4)


def mean_position_error(poses, truth):
    return float(np.mean(np.linalg.norm(poses[:, :3, 3] - truth[:, :3, 3], axis=1)))


@pytest.mark.parametrize("shape", ["sphere", "grid", "random_walk"])
def test_backends_reach_the_same_cost(shape):
    g = make_graph(shape, n_poses=60, seed=1).graph
    results = {b: solve(g, backend=b, init="file", params=TIGHT) for b in BACKENDS}
    costs = {b: r.final_cost for b, r in results.items()}
    for b, c in costs.items():
        assert c == pytest.approx(costs["gtsam"], rel=1e-9), costs
        assert results[b].final_cost < results[b].initial_cost
        # at these tight tolerances a run at the optimum may also end because no step decreases
        # the cost in double precision, even at the largest damping
        assert results[b].termination.startswith("converged") or results[b].termination == "lambda limit"
    np.testing.assert_allclose(results["posegraph"].poses, results["gtsam"].poses, atol=1e-6)
    assert graph_cost(g, results["posegraph"].poses) == pytest.approx(costs["posegraph"], rel=1e-12)


def test_repeated_edges_share_a_jacobian_factor_and_reach_gtsams_optimum():
    """Edges on the same two poses (either direction) stack into one JacobianFactor; mixed with single ones."""
    g = make_graph("sphere", n_poses=40, seed=2).graph
    rng = np.random.default_rng(5)
    again = rng.choice(g.num_edges, size=15, replace=False)
    flip = again[:7]  # these come back as j -> i, measured inverted
    i, j = np.concatenate([g.edge_i, g.edge_i[again]]), np.concatenate([g.edge_j, g.edge_j[again]])
    i[g.num_edges : g.num_edges + 7], j[g.num_edges : g.num_edges + 7] = g.edge_j[flip], g.edge_i[flip]
    noise = se3.exp(0.01 * rng.standard_normal((15, 6)))
    z = g.measured[again] @ noise
    z[:7] = se3.inverse(z[:7])
    info = g.information[again]
    stacked = replace(
        g,
        edge_i=i,
        edge_j=j,
        measured=np.concatenate([g.measured, z]),
        information=np.concatenate([g.information, info]),
        edge_lines=None,
        edge_tags=None,
        edge_params=None,
    )
    # the Gauss-Newton step through the JacobianFactors (stacked, and one per edge) is the dense one
    for graph in (stacked, g):
        lm = LevenbergMarquardt([between_factors(graph)], graph.poses, fixed=(0,))
        (lin,) = lm.linearize(graph.poses)
        rows = np.arange(len(lin.residual))
        dense = np.zeros((len(lin.residual), 6, g.num_vertices, 6))
        for k in range(lin.keys.shape[1]):
            np.add.at(dense, (rows, slice(None), lin.keys[:, k]), lin.jacobians[:, k])
        dense = dense[:, :, 1:].reshape(6 * len(lin.residual), -1)
        expected = np.linalg.lstsq(dense, -lin.residual.ravel(), rcond=None)[0].reshape(-1, 6)
        np.testing.assert_allclose(lm.step(), expected, rtol=1e-9, atol=1e-12)
    ours = solve(stacked, backend="posegraph", init="file", params=TIGHT)
    theirs = solve(stacked, backend="gtsam", init="file", params=TIGHT)
    assert ours.final_cost == pytest.approx(theirs.final_cost, rel=1e-9)
    np.testing.assert_allclose(ours.poses, theirs.poses, atol=1e-6)


@pytest.mark.parametrize("init", INITS)
def test_every_initialisation_reaches_the_optimum(sphere, init):
    best = solve(sphere.graph, init="chordal", params=TIGHT).final_cost
    r = solve(sphere.graph, init=init, params=TIGHT)
    assert r.final_cost == pytest.approx(best, rel=1e-9)
    assert r.init in ("file", "chordal", "spanning-tree")
    if init != "auto":
        assert r.init == init


def test_chordal_start_is_much_better_than_dead_reckoning(sphere):
    from posegraph.optimizer.initialise import chordal

    g = sphere.graph
    guess = chordal(g, g.gauge_vertices())
    assert graph_cost(g, guess) < 0.05 * graph_cost(g)
    rotations = guess[:, :3, :3]
    np.testing.assert_allclose(
        np.swapaxes(rotations, 1, 2) @ rotations, np.broadcast_to(np.eye(3), rotations.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(rotations), 1.0, atol=1e-12)
    np.testing.assert_array_equal(guess[0], g.poses[0])
    r = solve(g, init="auto")
    assert r.init == "chordal" and any("auto" in note for note in r.notes)


def test_spanning_tree_matches_dead_reckoning_on_a_chain():
    from posegraph.optimizer.initialise import spanning_tree

    g = make_graph("random_walk", n_poses=30, seed=2).graph
    chain = g.with_edges(slice(29))
    np.testing.assert_allclose(spanning_tree(chain, chain.gauge_vertices()), g.poses, atol=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_fixed_vertex_is_the_gauge(sphere, backend):
    g = replace(sphere.graph, fixed=(10,))
    r = solve(g, backend=backend, init="chordal")
    tol = 0 if backend == "posegraph" else 1e-6
    np.testing.assert_allclose(r.poses[10], g.poses[10], atol=tol, rtol=0)
    assert abs(r.poses[0] - g.poses[0]).max() > 1e-3  # vertex 0 is free now


def test_disconnected_graph_gets_one_gauge_per_component():
    a = make_graph("grid", n_poses=27, seed=3)
    b = make_graph("grid", n_poses=27, seed=4)
    ga, gb = a.graph, b.graph
    shift = np.eye(4)
    shift[:3, 3] = [100.0, 0, 0]
    g = PoseGraph(
        dim=3,
        ids=np.arange(ga.num_vertices + gb.num_vertices),
        poses=np.concatenate([ga.poses, shift @ gb.poses]),
        edge_i=np.concatenate([ga.edge_i, gb.edge_i + ga.num_vertices]),
        edge_j=np.concatenate([ga.edge_j, gb.edge_j + ga.num_vertices]),
        measured=np.concatenate([ga.measured, gb.measured]),
        information=np.concatenate([ga.information, gb.information]),
    )
    np.testing.assert_array_equal(g.gauge_vertices(), [0, ga.num_vertices])
    for backend in ("posegraph", "gtsam"):
        r = solve(g, backend=backend, init="chordal", params=TIGHT)
        separate = (
            solve(ga, init="chordal", params=TIGHT).final_cost + solve(gb, init="chordal", params=TIGHT).final_cost
        )
        assert r.final_cost == pytest.approx(separate, rel=1e-8)
        np.testing.assert_allclose(r.poses[ga.num_vertices], g.poses[ga.num_vertices], atol=1e-6)


@pytest.mark.parametrize(
    "backend, loss, optimizer",
    [
        ("posegraph", Huber(1.0), "lm"),
        ("posegraph", Cauchy(1.0), "lm"),
        ("gtsam", Huber(1.0), "lm"),
        ("gtsam", Cauchy(1.0), "lm"),
        ("gtsam", None, "gnc"),
    ],
)
def test_robust_losses_down_weight_an_outlier_loop_closure(backend, loss, optimizer):
    """With two gross loop closures, the robust result's error against the truth is much closer
    to that of the graph without them than the plain least-squares result is."""
    synth = make_graph("grid", n_poses=64, seed=6, n_outliers=2)
    g = synth.graph
    keep = np.setdiff1d(np.arange(g.num_edges), synth.outliers)
    clean = g.with_edges(keep)
    err_clean = mean_position_error(solve(clean, backend="gtsam", init="file").poses, synth.truth)
    err_plain = mean_position_error(solve(g, backend="gtsam", init="file").poses, synth.truth)
    robust = solve(g, backend=backend, init="file", loss=loss, optimizer=optimizer)
    err_robust = mean_position_error(robust.poses, synth.truth)
    assert err_plain > 1.3 * err_clean  # the outliers do hurt plain least squares
    assert err_robust - err_clean < 0.5 * (err_plain - err_clean), (err_clean, err_robust, err_plain)


def test_robust_costs_agree_between_backends(sphere):
    for loss in (Huber(2.0), Cauchy(2.0)):
        d = solve(sphere.graph, backend="posegraph", init="chordal", loss=loss, params=TIGHT)
        g = solve(sphere.graph, backend="gtsam", init="chordal", loss=loss, params=TIGHT)
        assert d.final_cost == pytest.approx(g.final_cost, rel=1e-9)
        assert d.final_cost == pytest.approx(graph_cost(sphere.graph, d.poses, loss), rel=1e-12)


@pytest.mark.parametrize("backend", ["posegraph", "gtsam"])
def test_history_is_monotone_and_reported(sphere, backend):
    seen = []
    r = solve(sphere.graph, backend=backend, init="file", progress=seen.append)
    costs = [h.cost for h in r.history]
    assert costs[0] == pytest.approx(r.initial_cost) and costs[-1] == pytest.approx(r.final_cost)
    assert all(b <= a * (1 + 1e-12) for a, b in pairwise(costs))
    assert [h.iteration for h in r.history] == list(range(r.iterations + 1))
    assert seen == list(r.history)
    report = r.to_dict()
    for key in ("initial_cost", "final_cost", "iterations", "time_s", "backend", "init", "termination", "history"):
        assert key in report
    assert r.improved


@pytest.mark.parametrize("shape", ["random_walk", "sphere"])
@pytest.mark.parametrize("scale", [1e-3, 1e-4])
def test_weak_information_costs_no_iterations_from_the_chordal_guess(shape, scale):
    """Information scaled by ``scale`` is the same problem (cost times ``scale``); from the chordal guess
    the LM starts nearly undamped, so the weak version takes no more iterations (GTSAM's 1e-5 takes more)."""
    g = make_graph(shape, n_poses=300, seed=0).graph
    weak = replace(g, information=g.information * scale)
    strong_run, weak_run = solve(g), solve(weak)
    assert weak_run.init == strong_run.init == "chordal"
    assert weak_run.history[0].lambda_ == CHORDAL_LAMBDA_INITIAL
    assert weak_run.iterations == strong_run.iterations
    assert weak_run.final_cost / scale == pytest.approx(strong_run.final_cost, rel=1e-9)
    gtsam_default = solve(weak, params=LMParams(lambda_initial=GTSAM_LAMBDA_INITIAL))
    assert gtsam_default.final_cost == pytest.approx(weak_run.final_cost, rel=1e-9)
    assert gtsam_default.iterations >= weak_run.iterations


def test_a_failed_first_step_from_the_chordal_guess_goes_on_as_gtsams_lm(monkeypatch):
    """Where the nearly undamped first step fails (rough rotations: a poor chordal guess), the damping
    jumps to GTSAM's 1e-5: the run is GTSAM-default's, step for step, after one extra trial."""
    g = make_graph("torus", n_poses=100, seed=1, sigma_rot=0.2, sigma_trans=0.2).graph
    trials = []
    original = LevenbergMarquardt._trial

    def counted(self, poses, cost, lam):
        trials.append(lam)
        return original(self, poses, cost, lam)

    monkeypatch.setattr(LevenbergMarquardt, "_trial", counted)
    default = solve(g)
    default_trials, trials[:] = list(trials), []
    gtsams = solve(g, params=LMParams(lambda_initial=GTSAM_LAMBDA_INITIAL))
    assert default.init == "chordal" and default_trials[0] == CHORDAL_LAMBDA_INITIAL
    assert default_trials[1] == GTSAM_LAMBDA_INITIAL and default_trials[1:] == trials
    assert default.final_cost == gtsams.final_cost and default.iterations == gtsams.iterations


def test_the_first_damping_is_gtsams_unless_least_squares_from_a_chordal_guess(sphere):
    def first(**kwargs):
        return solve(sphere.graph, **kwargs).history[0].lambda_

    assert first() == first(init="chordal") == CHORDAL_LAMBDA_INITIAL
    assert first(init="file") == first(init="spanning-tree") == GTSAM_LAMBDA_INITIAL
    assert first(backend="gtsam") == first(loss=Huber(1.0)) == GTSAM_LAMBDA_INITIAL
    assert first(params=LMParams(lambda_initial=3e-4)) == 3e-4
    assert LMParams().initial_damping == GTSAM_LAMBDA_INITIAL
    assert LMParams().for_start("chordal").lambda_retry == GTSAM_LAMBDA_INITIAL
    assert LMParams(lambda_retry=1e-3).for_start("chordal").lambda_retry == 1e-3
    assert LMParams().for_start("file").lambda_retry is None


@pytest.mark.parametrize("field", ["lambda_initial", "lambda_retry"])
@pytest.mark.parametrize("value", [0.0, -1e-5, float("nan"), float("inf")])
def test_a_damping_that_no_lm_can_start_from_is_refused(field, value):
    with pytest.raises(ValueError, match=f"^{field} must be None or a finite number > 0"):
        LMParams(**{field: value})
    assert getattr(LMParams(**{field: 1e-7}), field) == 1e-7


def test_a_run_that_does_not_improve_says_so(sphere):
    first = solve(sphere.graph, init="chordal", params=TIGHT)
    poses = first.poses
    for _ in range(5):  # rerun from the last result until one makes no decrease at all (a fixed point)
        again = solve(sphere.graph.with_poses(poses), init="file", params=TIGHT)
        if not again.improved:
            break
        assert "the optimisation did not reduce the cost" not in again.notes
        poses = again.poses
    assert again.final_cost == pytest.approx(first.final_cost, rel=1e-12)
    assert not again.improved
    assert "the optimisation did not reduce the cost" in again.notes


@pytest.mark.parametrize("backend", ["posegraph", "gtsam"])
def test_interrupt_returns_the_best_poses_so_far(sphere, backend):
    def stop_at_two(it):
        if it.iteration == 2:
            raise KeyboardInterrupt

    r = solve(sphere.graph, backend=backend, init="file", progress=stop_at_two)
    assert r.termination == "interrupted"
    assert r.iterations == 2
    assert r.final_cost == pytest.approx(graph_cost(sphere.graph, r.poses), rel=1e-9)
    assert r.final_cost < r.initial_cost


def test_2d_graphs_go_through_gtsam():
    rng = np.random.default_rng(8)
    n = 40
    theta = np.cumsum(rng.normal(0, 0.3, n))
    xy = np.cumsum(np.stack([np.cos(theta), np.sin(theta)], 1), axis=0)
    truth = np.zeros((n, 3, 3))
    truth[:, 0, 0] = truth[:, 1, 1] = np.cos(theta)
    truth[:, 1, 0], truth[:, 0, 1] = np.sin(theta), -np.sin(theta)
    truth[:, :2, 2], truth[:, 2, 2] = xy, 1.0
    i = np.concatenate([np.arange(n - 1), [0, 5, 10]])
    j = np.concatenate([np.arange(1, n), [20, 30, 39]])
    z = np.linalg.inv(truth[i]) @ truth[j]
    g = PoseGraph(
        dim=2,
        ids=np.arange(n),
        poses=truth.copy(),
        edge_i=i,
        edge_j=j,
        measured=z,
        information=np.broadcast_to(np.diag([100.0, 100.0, 1000.0]), (len(i), 3, 3)).copy(),
    )
    d = rng.normal(0, 0.05, n)
    d[0] = 0.0
    bump = np.zeros((n, 3, 3))
    bump[:, 0, 0] = bump[:, 1, 1] = np.cos(d)
    bump[:, 1, 0], bump[:, 0, 1] = np.sin(d), -np.sin(d)
    bump[:, :2, 2], bump[:, 2, 2] = rng.normal(0, 0.1, (n, 2)) * (d[:, None] != 0), 1.0
    noisy = g.with_poses(truth @ bump)
    assert graph_cost(noisy) > 1.0
    for init in ("file", "chordal"):
        r = solve(noisy, backend="gtsam", init=init)
        assert r.final_cost < 1e-12  # consistent measurements: zero cost at the truth
    assert solve(noisy, backend="posegraph").backend == "gtsam"  # posegraph's own LM is for SE(3)
    with pytest.raises(ValueError, match="3D"):
        solve(g, backend="gtsam-custom")


def test_bad_choices_are_refused(sphere):
    with pytest.raises(ValueError, match="backend"):
        solve(sphere.graph, backend="ceres")
    with pytest.raises(ValueError, match="initialisation"):
        solve(sphere.graph, init="magic")
    with pytest.raises(ValueError, match="optimizer"):
        solve(sphere.graph, backend="gtsam", optimizer="adam")


# ----------------------------------------------------------------- edge cases ---


def _shifted(graph: PoseGraph, offset) -> PoseGraph:
    shift = np.eye(4)
    shift[:3, 3] = offset
    return graph.with_poses(shift @ graph.poses)


def test_spanning_tree_keeps_every_fixed_vertex_exactly():
    from posegraph.optimizer.initialise import spanning_tree

    g = make_graph("random_walk", n_poses=30, seed=5).graph
    g = replace(g, fixed=(0, 17))
    poses = spanning_tree(g, g.gauge_vertices())
    np.testing.assert_array_equal(poses[[0, 17]], g.poses[[0, 17]])


def test_auto_on_a_tree_is_the_spanning_tree_and_the_optimum():
    g = make_graph("random_walk", n_poses=30, seed=6).graph
    tree = g.with_edges(slice(29))
    tree = tree.with_poses(np.broadcast_to(np.eye(4), tree.poses.shape).copy())
    r = solve(tree)
    assert r.init == "spanning-tree"
    assert r.initial_cost < 1e-18 and r.final_cost < 1e-18


def test_gauss_newton_divergence_is_reported_and_the_better_poses_kept():
    g = make_graph("sphere", n_poses=64, seed=7, sigma_rot=0.05).graph
    far = g.with_poses(g.poses @ se3.exp(np.tile([0, 0, 0, 0.0, 0.0, 2.5], (g.num_vertices, 1))))
    r = solve(far, backend="gtsam", init="file", optimizer="gn")
    assert r.final_cost <= r.initial_cost
    assert r.final_cost == pytest.approx(graph_cost(far, r.poses), rel=1e-9)
    if r.termination.startswith("diverged"):
        assert r.history[-1].cost == pytest.approx(r.final_cost)


def test_a_graph_without_edges_is_an_input_error():
    from posegraph.errors import InputError

    g = make_graph("grid", n_poses=8, seed=1).graph
    empty = g.with_edges(slice(0))
    with pytest.raises(InputError, match="no edges"):
        solve(empty)


def test_gnc_with_a_robust_loss_is_refused():
    g = make_graph("grid", n_poses=8, seed=1).graph
    with pytest.raises(ValueError, match="GNC"):
        solve(g, backend="gtsam", optimizer="gnc", loss=Huber(1.0))


@pytest.mark.parametrize("backend", ["posegraph", "gtsam"])
def test_far_from_the_origin(backend):
    """UTM-like coordinates (5e6 m) change nothing: the cost is invariant under moving the world."""
    g = make_graph("sphere", n_poses=100, seed=8).graph
    near = solve(g, backend=backend, init="chordal")
    far_graph = _shifted(g, [4.5e5, 5.4e6, 30.0])
    far = solve(far_graph, backend=backend, init="chordal")
    assert far.termination.startswith("converged")
    assert far.final_cost == pytest.approx(near.final_cost, rel=1e-6)


@pytest.mark.parametrize("backend", ["posegraph", "gtsam"])
def test_zero_cost_and_all_fixed_graphs_stop_at_once(backend):
    n = 10  # identity rotations, whole-metre steps: every residual is exactly zero
    poses = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    poses[:, 0, 3] = np.arange(n)
    i = np.concatenate([np.arange(n - 1), np.arange(n - 2)])
    j = np.concatenate([np.arange(1, n), np.arange(2, n)])
    perfect = PoseGraph(
        dim=3,
        ids=np.arange(n),
        poses=poses,
        edge_i=i,
        edge_j=j,
        measured=se3.inverse(poses[i]) @ poses[j],
        information=np.broadcast_to(np.eye(6) * 100, (len(i), 6, 6)).copy(),
    )
    assert graph_cost(perfect) == 0.0
    r = solve(perfect, backend=backend, init="file")
    assert r.iterations == 0 and r.termination == "converged: cost below tolerance"
    fixed = replace(make_graph("grid", n_poses=27, seed=2).graph, fixed=tuple(range(27)))
    r = solve(fixed, backend=backend, init="file")
    assert r.iterations == 0 and r.termination == "nothing to optimise"
    np.testing.assert_array_equal(r.poses, fixed.poses)


def test_a_non_finite_cost_is_an_input_error():
    from posegraph.errors import InputError

    g = make_graph("grid", n_poses=8, seed=1).graph
    poses = g.poses.copy()
    poses[3, 0, 3] = np.inf
    for backend in ("posegraph", "gtsam"):
        with pytest.raises(InputError, match="not finite"), np.errstate(invalid="ignore"):
            solve(g.with_poses(poses), backend=backend, init="file")


def test_document_lm_handles_factors_on_four_poses():
    """Interpolated-between factors whose two instants lie in different state pairs touch four
    poses; with odometry between the states, the optimum equals GTSAM's on the same factors."""
    import gtsam

    from factors import BetweenFactors, InterpolatedBetweenFactors
    from posegraph.optimizer.lm import LevenbergMarquardt

    rng = np.random.default_rng(10)
    n = 12
    truth = make_graph("random_walk", n_poses=n, seed=10).truth
    a1 = np.arange(0, 8)
    b1 = a1 + 2
    alpha_a, alpha_b = rng.uniform(0.1, 0.9, 8), rng.uniform(0.1, 0.9, 8)
    ta = se3.interpolate(truth[a1], truth[a1 + 1], alpha_a)
    tb = se3.interpolate(truth[b1], truth[b1 + 1], alpha_b)
    z = se3.inverse(ta) @ tb @ se3.exp(rng.normal(scale=0.01, size=(8, 6)))
    info = np.broadcast_to(np.eye(6) * 10, (8, 6, 6)).copy()
    f = InterpolatedBetweenFactors(
        a1=a1, a2=a1 + 1, alpha_a=alpha_a, b1=b1, b2=b1 + 1, alpha_b=alpha_b, measured=z, sqrt_information=info
    )
    odo_z = se3.inverse(truth[:-1]) @ truth[1:] @ se3.exp(rng.normal(scale=0.01, size=(n - 1, 6)))
    odo = BetweenFactors(
        i=np.arange(n - 1),
        j=np.arange(1, n),
        measured=odo_z,
        sqrt_information=np.broadcast_to(np.eye(6) * 10, (n - 1, 6, 6)).copy(),
    )
    start = truth @ se3.exp(rng.normal(scale=0.05, size=(n, 6)))
    start[0] = truth[0]
    r = LevenbergMarquardt([f, odo], start, fixed=[0], params=TIGHT).run()
    assert r.final_cost < 0.5 * r.initial_cost
    graph = gtsam.NonlinearFactorGraph()
    for c in custom_factors(f) + custom_factors(odo):
        graph.add(c)
    graph.add(gtsam.PriorFactorPose3(0, gtsam.Pose3(start[0]), gtsam.noiseModel.Isotropic.Sigma(6, 1e-6)))
    params = gtsam.LevenbergMarquardtParams()
    params.setRelativeErrorTol(1e-14)
    params.setAbsoluteErrorTol(1e-16)
    ref = gtsam.LevenbergMarquardtOptimizer(graph, gtsam_values(start), params).optimize()
    ref_poses = gtsam_poses(ref, n)
    assert r.final_cost == pytest.approx(f.cost(ref_poses) + odo.cost(ref_poses), rel=1e-9)
    np.testing.assert_allclose(r.poses, ref_poses, atol=1e-6)


# ------------------------------------------ weak, degenerate and huge information ---


def tiny_with(scale: float, edges, eigen: np.ndarray | None = None) -> PoseGraph:
    """tinyGrid3D as read from a file, with the information of ``edges`` (indices) set to ``scale * I``
    (or, with ``eigen``, to R diag(eigen) R^T for a random rotation R)."""
    from posegraph.io import datasets, format_g2o, parse_g2o

    graph = datasets.load("tinyGrid3D")
    info = graph.information.copy()
    if eigen is None:
        info[edges] = scale * np.eye(6)
    else:
        q, _ = np.linalg.qr(np.random.default_rng(7).normal(size=(6, 6)))
        info[edges] = q @ np.diag(eigen) @ q.T
        info[edges] = 0.5 * (info[edges] + np.swapaxes(info[edges], -1, -2))
    text = format_g2o(replace(graph, information=info))  # through the file, as the command line reads it
    return parse_g2o(text, name="tiny.g2o")


def translation_gradient(graph: PoseGraph, poses: np.ndarray) -> np.ndarray:
    """Gradient (n, 3) of the chordal translation step's cost sum |L_k (R_i^T (t_j - t_i) - t_k)|^2
    over the translations, the rotations held at those of ``poses``."""
    i, j = graph.edge_i, graph.edge_j
    lower = np.linalg.cholesky(graph.information[:, :3, :3])
    lr = np.swapaxes(lower, 1, 2) @ np.swapaxes(poses[i, :3, :3], 1, 2)
    r = np.einsum("kab,kb->ka", lr, poses[j, :3, 3] - poses[i, :3, 3]) - np.einsum(
        "kab,kb->ka", np.swapaxes(lower, 1, 2), graph.measured[:, :3, 3]
    )
    g = np.einsum("kba,kb->ka", lr, r)
    out = np.zeros((graph.num_vertices, 3))
    np.add.at(out, j, 2 * g)
    np.add.at(out, i, -2 * g)
    return out


@pytest.mark.parametrize("scale", [1e-6, 1e-12, 1e-20])
@pytest.mark.parametrize("backend", ["posegraph", "gtsam"])
def test_one_weak_edge_never_throws(scale, backend):
    """The edge 0 -> 1 is vertex 0's only edge: with 1e-6 I GTSAM's Cholesky calls the chordal
    system indeterminate; with 1e-20 I it is numerically open. The optimum is still the graph's."""
    graph = tiny_with(scale, [0])
    best = solve(tiny_with(0.0, []), params=TIGHT).final_cost
    r = solve(graph, backend=backend)
    assert r.init == "chordal" and np.isfinite(r.poses).all()
    assert r.final_cost < r.initial_cost and r.final_cost == pytest.approx(best, rel=1e-6)
    assert r.termination.startswith("converged")
    assert any("solved by QR elimination" in note for note in r.notes)
    assert r.file_cost == pytest.approx(143.3178736, rel=1e-8)


def test_the_qr_fallback_solves_the_same_least_squares_problem():
    from posegraph.optimizer.initialise import chordal

    graph = tiny_with(1e-6, [0])
    notes: list[str] = []
    guess = chordal(graph, graph.gauge_vertices(), notes)
    assert len(notes) == 1 and "translation" in notes[0]
    grad = translation_gradient(graph, guess)[1:]  # vertex 0 is the anchor
    scale = np.abs(translation_gradient(graph, graph.poses)[1:]).max()
    assert np.abs(grad).max() < 1e-8 * scale  # the pull moves the solution by ~1e-12 only


def test_all_weak_and_nearly_singular_information():
    all_weak = tiny_with(1e-6, slice(None))
    r = solve(all_weak)
    assert r.termination.startswith("converged") and r.final_cost < 1e-6
    # one eigenvalue numerically zero (1e-300: the matrix is positive definite, its Cholesky factor exists)
    near_zero = tiny_with(0.0, [3], eigen=np.array([100, 100, 100, 25, 25, 1e-300]))
    for backend in ("posegraph", "gtsam"):
        r = solve(near_zero, backend=backend)
        assert np.isfinite(r.poses).all() and r.final_cost <= r.initial_cost


def test_singular_and_huge_information_are_input_errors():
    from posegraph.errors import InputError
    from posegraph.io import datasets

    graph = datasets.load("tinyGrid3D")
    for value, reason in [
        (0.0, "not symmetric positive definite"),
        (-1.0, "not symmetric positive definite"),
        (1e308, r"information entry 1e\+308 is above the limit 1e\+30"),
        (np.nan, "non-finite entry"),
    ]:
        info = graph.information.copy()
        info[4, 5, 5] = value
        with pytest.raises(InputError, match=rf"^tinyGrid3D:14: edge 4 -> 5: .*{reason}"):
            solve(replace(graph, information=info))
    info = graph.information.copy()
    info[2, 0, 1] = 1.0  # not symmetric; an in-memory graph without lines: named by its edge
    with pytest.raises(InputError, match=r"^graph: edge 2 -> 3: information matrix is not symmetric$"):
        solve(replace(graph, information=info, edge_lines=None, source=""))


@pytest.mark.parametrize("init", INITS)
def test_an_overflowing_cost_names_the_edge(init):
    from posegraph.errors import InputError
    from posegraph.io import datasets

    graph = datasets.load("tinyGrid3D")
    poses = graph.poses.copy()
    poses[5, :3, 3] = 1e160  # finite, but its cost is not
    moved = graph.with_poses(poses)
    for backend in ("posegraph", "gtsam"):
        # the first edge at vertex 5 is 4 -> 5, line 14 of the file
        with pytest.raises(InputError, match=r"^tinyGrid3D:14: the cost of edge 4 -> 5 at the file's poses is not"):
            solve(moved, backend=backend, init=init)


def test_the_auto_note_and_the_result_report_one_file_cost():
    from posegraph.io import datasets

    graph = datasets.load("tinyGrid3D")
    r = solve(graph)
    assert r.init == "chordal" and f"over the file's (cost {r.file_cost:.6g})" in r.notes[-1]
    at_optimum = graph.with_poses(r.poses)
    r = solve(at_optimum)
    assert r.init == "file" and f"auto: the file's start (cost {r.file_cost:.6g})" in r.notes[-1]
    assert r.file_cost == graph_cost(at_optimum)  # the very number of the note, evaluated once


def test_se2_log_is_accurate_at_every_angle():
    """The SE(2) log against 40-digit arithmetic, tiny angles included (where GTSAM's Pose2::Logmap cancels)."""
    import mpmath as mp

    from posegraph.lie.rotations import se2_log

    mp.mp.dps = 40
    rng = np.random.default_rng(0)
    angles = np.array([0.0, 1e-12, -1e-9, 1e-7, 3e-5, 9.99e-5, 1.001e-4, 1e-3, 0.1, 1.0, 3.0, -2.5, np.pi - 1e-9])
    t = np.zeros((angles.size, 3, 3))
    t[:, 0, 0] = t[:, 1, 1] = np.cos(angles)
    t[:, 1, 0], t[:, 0, 1] = np.sin(angles), -np.sin(angles)
    t[:, :2, 2], t[:, 2, 2] = rng.normal(0, 3, (angles.size, 2)), 1.0
    got = se2_log(t)
    for k in range(angles.size):
        w = mp.atan2(mp.mpf(t[k, 1, 0]), mp.mpf(t[k, 0, 0]))
        a = (w / 2) * mp.cot(w / 2) if w != 0 else mp.mpf(1)
        x, y = mp.mpf(t[k, 0, 2]), mp.mpf(t[k, 1, 2])
        want = [a * x + w / 2 * y, -w / 2 * x + a * y, w]
        for c in range(3):
            assert abs(float(got[k, c] - want[c])) <= 4e-16 * max(1.0, abs(float(want[c]))), (angles[k], c)


@pytest.mark.parametrize("loss", [None, "huber", "cauchy"])
def test_2d_costs_are_gtsams(loss):
    """graph_cost and edge_costs of a 2D graph (numpy) equal GTSAM's Pose2 between factors' errors: to 1e-12
    where the edge's angle is not small, and to GTSAM's own rounding where it is (its Logmap's ``R^T t - t``
    cancels near a zero angle: intel has edges at 1e-8 rad)."""
    from factors.loss import Cauchy, Huber
    from posegraph.bridge import to_gtsam
    from posegraph.io import datasets
    from posegraph.optimizer.problem import edge_costs

    graph = datasets.load("intel")
    rng = np.random.default_rng(3)
    moved = graph.poses.copy()
    moved[:, :2, 2] += rng.normal(0, 0.3, (graph.num_vertices, 2))
    graph = graph.with_poses(moved)
    robust = {None: None, "huber": Huber(1.0), "cauchy": Cauchy(1.0)}[loss]
    edges, values = to_gtsam(graph, loss=robust)
    want = np.array([edges.at(k).error(values) for k in range(edges.size())])
    got = edge_costs(graph, loss=robust)
    rel = np.linalg.inv(graph.poses[graph.edge_i] @ graph.measured) @ graph.poses[graph.edge_j]
    large = np.abs(np.arctan2(rel[:, 1, 0], rel[:, 0, 0])) > 1e-2
    assert large.sum() > 100
    np.testing.assert_allclose(got[large], want[large], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(got, want, rtol=1e-6)
    assert graph_cost(graph, loss=robust) == pytest.approx(float(edges.error(values)), rel=1e-8)
