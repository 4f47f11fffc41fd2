"""The robust chordal start of GNC (posegraph.optimizer.robust_start): its residual against the closed form,
its threshold against the chi-square quantile, what it rejects, and GNC from it where the file's start fails."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from posegraph.graph import PoseGraph
from posegraph.graph.synthetic import add_false_loop_closures, loop_closure_edges, make_graph
from posegraph.lie import so3
from posegraph.optimizer import GncParams, solve
from posegraph.optimizer.gnc import CHI2_99, default_threshold, initial_mu, known_inlier_edges, tls_costs
from posegraph.optimizer.initialise import chordal
from posegraph.optimizer.problem import edge_r2
from posegraph.optimizer.robust_start import robust_chordal, rotation_r2, rotation_threshold

vectors = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3).map(np.array)


@settings(max_examples=60, deadline=None)
@given(phi_i=vectors, phi_j=vectors, phi_z=vectors, sigma=st.floats(1e-3, 1.0))
def test_rotation_r2_is_the_chordal_distance_over_sigma(phi_i, phi_j, phi_z, sigma):
    """kappa |R_j - R_i Z|_F^2 = 4 sin^2(theta / 2) / sigma^2 for isotropic rotation information 1/sigma^2,
    theta the angle of Z^-1 R_i^T R_j (so theta^2 / sigma^2 for small angles: the whitened rotation residual)."""
    r_i, r_j, z = so3.exp(phi_i), so3.exp(phi_j), so3.exp(phi_z)
    poses = np.tile(np.eye(4), (2, 1, 1))
    poses[0, :3, :3], poses[1, :3, :3] = r_i, r_j
    measured = np.eye(4)[None].copy()
    measured[0, :3, :3] = z
    info = np.diag([1.0, 1.0, 1.0, *([sigma**-2] * 3)])[None]
    graph = PoseGraph(
        dim=3,
        ids=np.arange(2),
        poses=poses,
        edge_i=np.array([0]),
        edge_j=np.array([1]),
        measured=measured,
        information=info,
    )
    theta = np.linalg.norm(so3.log(z.T @ r_i.T @ r_j))
    expected = 4.0 * np.sin(theta / 2.0) ** 2 / sigma**2
    assert rotation_r2(graph, poses[:, :3, :3])[0] == pytest.approx(expected, rel=1e-12, abs=1e-12 / sigma**2)


def test_rotation_threshold_is_the_chi2_quantile():
    """CHI2_99[k] is chi2_inv(0.99, k) (40-digit regularised incomplete gamma); the default GNC threshold
    maps onto the rotation's (3 dof in 3D, 1 in 2D), and a user's threshold scales it in proportion."""
    mpmath.mp.dps = 40
    for k, x in CHI2_99.items():
        assert float(mpmath.gammainc(k / 2, 0, x / 2, regularized=True)) == pytest.approx(0.99, abs=1e-15)
    assert rotation_threshold(default_threshold(3), 3) == pytest.approx(CHI2_99[3], rel=1e-15)
    assert rotation_threshold(default_threshold(2), 2) == pytest.approx(CHI2_99[1], rel=1e-15)
    assert rotation_threshold(2 * CHI2_99[6], 3) == pytest.approx(2 * CHI2_99[3], rel=1e-15)


@pytest.fixture(scope="module")
def torus():
    synth = make_graph("torus", n_poses=200, seed=1)
    graph, outliers = add_false_loop_closures(synth.graph, 0.3, seed=1)
    return synth, graph, outliers


def test_the_robust_start_drops_the_false_rotations_and_beats_the_chordal_guess(torus):
    synth, graph, outliers = torus
    known = known_inlier_edges(graph.ids, graph.edge_i, graph.edge_j, "odometry")
    c2 = default_threshold(3)
    start = robust_chordal(graph, np.array([0]), known)
    assert start.stages > 0
    np.testing.assert_array_equal(start.weights[known], 1.0)
    np.testing.assert_array_equal(start.poses[0], graph.poses[0])  # the anchor keeps its pose, bit for bit
    # every injected edge whose rotation is off by more than 0.3 rad (r2 > 8800 at sigma 0.01) is dropped
    truth = synth.truth
    true_rel = np.linalg.inv(truth[graph.edge_i]) @ truth[graph.edge_j]
    angle = np.linalg.norm(so3.log(np.swapaxes(graph.measured[:, :3, :3], 1, 2) @ true_rel[:, :3, :3]), axis=1)
    gross = outliers[angle[outliers] > 0.3]
    assert gross.size > 0.8 * outliers.size
    assert (start.weights[gross] < 0.5).all()
    # it keeps most true loop closures, and costs less than the chordal guess built from every edge
    true_loops = np.setdiff1d(loop_closure_edges(graph), outliers)
    assert np.mean(start.weights[true_loops] >= 0.5) > 0.9
    plain = chordal(graph, np.array([0]))

    def tls(poses):
        return tls_costs(edge_r2(graph, poses), c2, known).sum()

    assert tls(start.poses) < 0.5 * tls(plain)


@pytest.mark.parametrize(("n_poses", "seed"), [(20, 1), (30, 0), (30, 2)])
def test_the_robust_starts_rejections_stand_when_every_kept_residual_is_small(n_poses, seed):
    """Small grids (30% false closures) where every edge the robust start kept fits within c2 / 2 at it, so
    that mu0 has no residual to come from and GNC runs no stage: the start's rejections must stand (with
    every weight at 1 the polish would fit every false edge in)."""
    graph, outliers = add_false_loop_closures(make_graph("grid", n_poses=n_poses, seed=seed).graph, 0.3, seed=seed)
    result = solve(graph, gnc=GncParams())
    assert result.init == "robust-chordal"
    np.testing.assert_array_equal(np.sort(result.robust.rejected), outliers)


@pytest.mark.parametrize(("shape", "n_poses", "seed"), [("torus", 200, 1), ("grid", 125, 0)])
def test_gnc_auto_recovers_the_outliers_from_a_start_at_the_origin(shape, n_poses, seed):
    """Every pose in the file at the identity (as some datasets write them): GNC from there rejects true loop
    closures with the false ones on these graphs; ``auto`` starts from the robust chordal guess instead,
    skips the least-squares solve that would undo it, and recovers the false edges exactly."""
    graph, outliers = add_false_loop_closures(make_graph(shape, n_poses=n_poses, seed=seed).graph, 0.3, seed=seed)
    graph = graph.with_poses(np.broadcast_to(np.eye(4), graph.poses.shape).copy())
    result = solve(graph, gnc=GncParams())
    assert result.init == "robust-chordal"
    assert any(note.startswith("auto with GNC: robust chordal") for note in result.notes)
    np.testing.assert_array_equal(np.sort(result.robust.rejected), outliers)
    known = known_inlier_edges(graph.ids, graph.edge_i, graph.edge_j, "odometry")
    start = robust_chordal(graph, graph.gauge_vertices(), known)
    # mu0 over the edges the start kept and the known inliers, not over the ones it rejected
    considered = start.weights >= 0.5
    considered[known] = True
    r2 = edge_r2(graph, start.poses)
    mu0 = initial_mu(r2[considered], default_threshold(3))
    assert result.robust.mu[0] == pytest.approx(mu0, rel=1e-12)
    assert mu0 > initial_mu(r2, default_threshold(3))
    # the stages: the reweighted solves and the polish (and one for the readmission), no least-squares solve;
    # exact from the robust start, so no restart is kept
    assert result.robust.restarts == 0
    assert result.iterations == len(result.robust.mu) + 1 + bool(result.robust.readmitted)
    assert result.file_cost == pytest.approx(tls_costs(edge_r2(graph), default_threshold(3), known).sum(), rel=1e-12)
