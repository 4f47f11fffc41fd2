"""posegraph.uncertainty: marginal covariances of the poses, against GTSAM's ``Marginals`` and a dense
``(J^T J)^-1``; the chart conversions of covariances (every ordered pair of charts, SE(3) and SE(2))
against numerical Jacobians and Monte Carlo; the gauge; the relative-pose covariance; the ellipses."""

from __future__ import annotations

import itertools
import warnings

import gtsam
import numpy as np
import pytest

import posegraph
from factors.loss import parse_loss
from posegraph import conventions as cv
from posegraph.bridge import to_gtsam
from posegraph.graph import PoseGraph
from posegraph.lie import se3
from posegraph.lie.numerical import numerical_jacobian
from posegraph.lie.rotations import matrix_to_se2, se2_to_matrix
from posegraph.optimizer import between_factors
from posegraph.uncertainty import (
    PoseMarginals,
    joint_marginal,
    marginals,
    position_covariances,
    relative_covariance,
)

CHARTS = list(cv.CHARTS.values())
PAIRS = list(itertools.product(CHARTS, CHARTS))
PAIR_IDS = [f"{a.name}->{b.name}" for a, b in PAIRS]
TOL = 1e-9


def rel_error(a: np.ndarray, b: np.ndarray) -> float:
    """Largest relative Frobenius error |a - b| / |b| over a batch of matrices."""
    return float((np.linalg.norm(a - b, axis=(-2, -1)) / np.linalg.norm(b, axis=(-2, -1))).max())


@pytest.fixture(scope="module")
def grid():
    """smallGrid3D optimised: (graph, poses)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        graph = posegraph.load("smallGrid3D")
    return graph, posegraph.solve(graph).poses


@pytest.fixture(scope="module")
def grid_marginals(grid) -> PoseMarginals:
    """smallGrid3D linearised and eliminated once, at its optimum."""
    graph, poses = grid
    return PoseMarginals(graph, poses)


def gtsam_marginals(graph: PoseGraph, poses: np.ndarray, loss=None) -> gtsam.Marginals:
    """gtsam.Marginals of GTSAM's built-in between factors at poses, each gauge pose held by a prior of
    sigma 1e-8."""
    factors, values = to_gtsam(graph.with_poses(poses), loss=loss)
    for v in graph.gauge_vertices().tolist():
        key = int(graph.ids[v])
        if graph.dim == 3:
            factors.add(gtsam.PriorFactorPose3(key, values.atPose3(key), gtsam.noiseModel.Isotropic.Sigma(6, 1e-8)))
        else:
            factors.add(gtsam.PriorFactorPose2(key, values.atPose2(key), gtsam.noiseModel.Isotropic.Sigma(3, 1e-8)))
    return gtsam.Marginals(factors, values)


def free_vertices(graph: PoseGraph) -> np.ndarray:
    return np.setdiff1d(np.arange(graph.num_vertices), graph.gauge_vertices())


def graph_2d(seed: int = 0, n: int = 40) -> PoseGraph:
    """A 2D loop of n poses with odometry, a few loop closures and full information matrices (cross terms);
    the poses noisy, away from the optimum (residuals are not zero)."""
    rng = np.random.default_rng(seed)
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    truth = se2_to_matrix(np.stack([10 * np.cos(angle), 10 * np.sin(angle), angle + np.pi / 2], axis=1))
    pairs = [(k, k + 1) for k in range(n - 1)] + [(0, n - 1), (5, 25), (10, 30), (3, 17)]
    i, j = (np.array(x, dtype=np.intp) for x in zip(*pairs))
    noise = se2_to_matrix(rng.normal(scale=[0.05, 0.05, 0.02], size=(len(pairs), 3)))
    measured = np.linalg.inv(truth[i]) @ truth[j] @ noise
    g = rng.normal(size=(len(pairs), 3, 3))
    information = 50 * (g @ np.swapaxes(g, 1, 2) + 3 * np.eye(3))
    poses = truth @ se2_to_matrix(rng.normal(scale=[0.1, 0.1, 0.03], size=(n, 3)))
    return PoseGraph(2, np.arange(n) + 100, poses, i, j, measured, information)


# --------------------------------------------------------------- acceptance ---


def test_gtsam_chart_is_gtsam_marginals_on_small_grid(grid):
    """Every pose's marginal in the gtsam chart is gtsam.Marginals' of BetweenFactorPose3 (prior 1e-8 on
    the first pose), to 1e-9 relative (the acceptance asks 1e-6; measured about 1e-13)."""
    graph, poses = grid
    ours = marginals(graph, poses, chart="gtsam")  # the public function, once
    reference = gtsam_marginals(graph, poses)
    free = free_vertices(graph)
    ref = np.stack([reference.marginalCovariance(int(graph.ids[v])) for v in free])
    assert ours.shape == (graph.num_vertices, 6, 6)
    assert rel_error(ours[free], ref) < 1e-9


def test_barfoot_chart_is_the_dense_inverse_of_the_left_jacobians(grid, grid_marginals):
    """In the barfoot chart, each pose's block of the dense (J^T J)^-1 of the sheet's left Jacobians
    (gauge columns removed), to 1e-9 relative."""
    graph, poses = grid
    lin = between_factors(graph).linearize(poses)
    n, m = graph.num_vertices, graph.num_edges
    jac = np.zeros((m, 6, n, 6))
    for slot in (0, 1):
        jac[np.arange(m), :, lin.keys[:, slot], :] += lin.jacobians[:, slot]
    free = free_vertices(graph)
    jac = jac[:, :, free].reshape(6 * m, 6 * free.size)
    inverse = np.linalg.inv(jac.T @ jac).reshape(free.size, 6, free.size, 6)
    dense = np.einsum("iaib->iab", inverse)
    assert rel_error(grid_marginals.covariances()[free], dense) < 1e-9


def test_robust_weights_enter_as_in_gtsam(grid, grid_marginals):
    graph, poses = grid
    loss = parse_loss("huber:0.5")
    ours = marginals(graph, poses, chart="gtsam", loss=loss)
    reference = gtsam_marginals(graph, poses, loss=loss)
    free = free_vertices(graph)[::7]
    ref = np.stack([reference.marginalCovariance(int(graph.ids[v])) for v in free])
    assert rel_error(ours[free], ref) < 1e-9
    assert rel_error(grid_marginals.covariances(chart="gtsam")[free], ref) > 1e-3  # the weights matter here


def test_2d_marginals_are_gtsams_in_every_chart():
    """2D: the gtsam chart (right, [x, y, theta]) is gtsam.Marginals' of BetweenFactorPose2; the others
    are its conversions (see the conversion tests)."""
    graph = graph_2d()
    ours = marginals(graph, graph.poses, chart="gtsam")
    reference = gtsam_marginals(graph, graph.poses)
    free = free_vertices(graph)
    ref = np.stack([reference.marginalCovariance(int(graph.ids[v])) for v in free])
    assert ours.shape == (graph.num_vertices, 3, 3)
    assert rel_error(ours[free], ref) < 1e-9
    np.testing.assert_array_equal(marginals(graph, graph.poses, chart="sophus"), ours)  # one chart in 2D
    loss = parse_loss("cauchy:1")
    robust = gtsam_marginals(graph, graph.poses, loss=loss)
    ref = np.stack([robust.marginalCovariance(int(graph.ids[v])) for v in free])
    assert rel_error(marginals(graph, graph.poses, chart="gtsam", loss=loss)[free], ref) < 1e-9


# -------------------------------------------------- conversions of covariances ---


def random_covariances(rng: np.random.Generator, n: int, k: int, scale: float = 1.0) -> np.ndarray:
    g = rng.normal(size=(n, k, k))
    return scale**2 * (g @ np.swapaxes(g, 1, 2) + 0.5 * np.eye(k))


def embed(t2: np.ndarray) -> np.ndarray:
    """SE(2) poses (..., 3, 3) as SE(3) poses about z (..., 4, 4)."""
    out = np.zeros(t2.shape[:-2] + (4, 4))
    out[..., :2, :2], out[..., :2, 3] = t2[..., :2, :2], t2[..., :2, 2]
    out[..., 2, 2] = out[..., 3, 3] = 1.0
    return out


def project(t4: np.ndarray) -> np.ndarray:
    """SE(3) poses about z (..., 4, 4) as SE(2) poses (..., 3, 3)."""
    out = np.zeros(t4.shape[:-2] + (3, 3))
    out[..., :2, :2], out[..., :2, 2], out[..., 2, 2] = t4[..., :2, :2], t4[..., :2, 3], 1.0
    return out


def perturb_2d(c: cv.Chart, t2: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Chart c's SE(2) perturbation of t2 by d (in c's SE(2) order), through SE(3) about z."""
    x, y, theta = np.moveaxis(np.einsum("ij,...j->...i", c.s2, d), -1, 0)
    zero = np.zeros_like(x)
    step = se3.exp(np.stack([x, y, zero, zero, zero, theta], axis=-1))
    return project(step @ embed(t2) if c.side == "left" else embed(t2) @ step)


def local_2d(c: cv.Chart, t2: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """The d (c's SE(2) order) with perturb_2d(c, t2, d) = moved."""
    rel = moved @ np.linalg.inv(t2) if c.side == "left" else np.linalg.inv(t2) @ moved
    xi = se3.log(embed(rel))
    return np.einsum("ji,...j->...i", c.s2, xi[..., [0, 1, 5]])


@pytest.mark.parametrize("a, b", PAIRS, ids=PAIR_IDS)
def test_marginals_in_chart_b_are_chart_a_moved_by_the_numerical_jacobian(grid, grid_marginals, a, b):
    """marginals(chart=b) = N marginals(chart=a) N^T with N the numerical Jacobian of chart a's
    perturbation read in chart b, at every pose of smallGrid3D (both directions: every ordered pair)."""
    graph, poses = grid
    pm = grid_marginals
    n_ab = numerical_jacobian(lambda d: b.local(poses, a.perturb(poses, d)), np.zeros(6))
    expected = n_ab @ pm.covariances(chart=a.name) @ np.swapaxes(n_ab, 1, 2)
    free = free_vertices(graph)
    assert rel_error(pm.covariances(chart=b.name)[free], expected[free]) < TOL


@pytest.mark.parametrize("a, b", PAIRS, ids=PAIR_IDS)
def test_se2_covariance_conversion_against_numerical_jacobian(a, b):
    rng = np.random.default_rng(7)
    t2 = se2_to_matrix(np.concatenate([rng.normal(scale=5, size=(8, 2)), rng.uniform(-3, 3, (8, 1))], axis=1))
    sigma = random_covariances(rng, 8, 3)
    n_ab = numerical_jacobian(lambda d: local_2d(b, t2, perturb_2d(a, t2, d)), np.zeros(3))
    expected = n_ab @ sigma @ np.swapaxes(n_ab, 1, 2)
    converted = cv.convert_covariance_se2(sigma, a, b, t2)
    assert rel_error(converted, expected) < TOL
    np.testing.assert_allclose(cv.convert_covariance_se2(converted, b, a, t2), sigma, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("a, b", PAIRS, ids=PAIR_IDS)
def test_covariance_conversion_against_monte_carlo(a, b):
    """Perturbations drawn in chart a (covariance of scale 1e-3), read in chart b: their sample covariance
    is the converted one, to the sampling error (SE(3) and SE(2))."""
    rng = np.random.default_rng(8)
    samples = 20000
    bound = 6 * np.sqrt(2 / samples)  # relative sampling error of a covariance, with room
    t = se3.exp(np.array([3.0, -2.0, 1.0, 0.4, -1.1, 2.0]))
    sigma = random_covariances(rng, 1, 6, 1e-3)[0]
    d = rng.multivariate_normal(np.zeros(6), sigma, size=samples)
    read = b.local(t[None], a.perturb(t[None], d))
    assert rel_error(np.cov(read.T)[None], cv.convert_covariance(sigma, a, b, t)[None]) < bound
    t2 = se2_to_matrix(np.array([4.0, -1.0, 2.5]))
    sigma2 = random_covariances(rng, 1, 3, 1e-3)[0]
    d2 = rng.multivariate_normal(np.zeros(3), sigma2, size=samples)
    read2 = local_2d(b, t2[None], perturb_2d(a, t2[None], d2))
    assert rel_error(np.cov(read2.T)[None], cv.convert_covariance_se2(sigma2, a, b, t2)[None]) < bound


@pytest.mark.parametrize("c", CHARTS, ids=[c.name for c in CHARTS])
def test_position_covariances_in_every_chart(grid, grid_marginals, c):
    """World-frame position covariance: N Sigma N^T with N the numerical Jacobian of the position."""
    graph, poses = grid
    cov = grid_marginals.covariances(chart=c.name)
    n_t = numerical_jacobian(lambda d: c.perturb(poses, d)[:, :3, 3], np.zeros(6))
    expected = n_t @ cov @ np.swapaxes(n_t, 1, 2)
    free = free_vertices(graph)
    assert rel_error(position_covariances(cov, poses, c.name)[free], expected[free]) < TOL


# ---------------------------------------------------------------- the gauge ---


def test_gauge_poses_have_zero_covariance_and_relative_covariances_do_not_depend_on_it(grid, grid_marginals):
    graph, poses = grid
    default = grid_marginals
    for c in CHARTS:
        assert not default.covariances(chart=c.name, ids=[graph.ids[0]]).any()
    other = PoseMarginals(graph, poses, gauge=[60])
    assert not other.covariances(ids=[graph.ids[60]]).any()
    assert other.covariances(ids=[graph.ids[0]]).any()
    for i, j in [(3, 90), (0, 60), (40, 41), (124, 7)]:
        a, b = default.joint(i, j, "gtsam").relative, other.joint(i, j, "gtsam").relative
        assert rel_error(a[None], b[None]) < 1e-10, (i, j)  # measured 5e-14
    # relative to the gauge pose itself: the other pose's marginal, moved to the relative pose's chart
    jm = default.joint(0, 60, "sophus")
    np.testing.assert_allclose(jm.relative, default.covariances(ids=[graph.ids[60]], chart="sophus")[0], rtol=1e-10)


def test_one_gauge_per_component_and_a_component_without_one_is_refused(grid):
    graph, poses = grid
    n = graph.num_vertices
    double = PoseGraph(
        3,
        np.concatenate([graph.ids, graph.ids + 1000]),
        np.concatenate([poses, se3.exp(np.array([50.0, 0, 0, 0, 0, 0.3])) @ poses]),
        np.concatenate([graph.edge_i, graph.edge_i + n]),
        np.concatenate([graph.edge_j, graph.edge_j + n]),
        np.concatenate([graph.measured, graph.measured]),
        np.concatenate([graph.information, graph.information]),
    )
    np.testing.assert_array_equal(double.gauge_vertices(), [0, n])
    ours = marginals(double, double.poses, chart="gtsam")
    reference = gtsam_marginals(double, double.poses)
    free = free_vertices(double)[::9]
    ref = np.stack([reference.marginalCovariance(int(double.ids[v])) for v in free])
    assert rel_error(ours[free], ref) < 1e-9
    assert not ours[[0, n]].any()
    with pytest.raises(ValueError, match="component"):
        marginals(double, double.poses, gauge=[0])


# ------------------------------------------------------ joints and relative poses ---


def test_joint_and_relative_covariance_against_gtsam(grid, grid_marginals):
    """The joint of two poses is GTSAM's jointMarginalCovariance; the relative pose's covariance is the
    joint moved by GTSAM's own Pose3.between Jacobians (gtsam chart), and the same in every chart."""
    graph, poses = grid
    reference = gtsam_marginals(graph, poses)
    for i, j in [(5, 100), (100, 5), (17, 18)]:
        jm = grid_marginals.joint(i, j, chart="gtsam")
        keys = gtsam.KeyVector([int(graph.ids[i]), int(graph.ids[j])])
        ref = reference.jointMarginalCovariance(keys)
        ki, kj = int(graph.ids[i]), int(graph.ids[j])
        ref_joint = np.block([[ref.at(ki, ki), ref.at(ki, kj)], [ref.at(kj, ki), ref.at(kj, kj)]])
        assert rel_error(jm.joint[None], ref_joint[None]) < 1e-9
        h1, h2 = np.zeros((6, 6), order="F"), np.zeros((6, 6), order="F")
        gtsam.Pose3(poses[i]).between(gtsam.Pose3(poses[j]), h1, h2)
        h = np.hstack([h1, h2])
        assert rel_error(jm.relative[None], (h @ ref_joint @ h.T)[None]) < 1e-9
        barfoot = grid_marginals.joint(i, j) if i != 5 else joint_marginal(graph, poses, i, j)  # the function once
        rel_pose = se3.inverse(poses[i]) @ poses[j]
        gtsam_chart = cv.convert_covariance(barfoot.relative, cv.chart("barfoot"), cv.chart("gtsam"), rel_pose)
        assert rel_error(gtsam_chart[None], jm.relative[None]) < 1e-9
        assert barfoot.chart == "barfoot" and jm.chart == "gtsam"


@pytest.mark.parametrize("c", CHARTS, ids=[c.name for c in CHARTS])
def test_relative_covariance_formula_against_numerical_jacobian(c):
    """relative_covariance = N Sigma N^T with N the numerical Jacobian of (d_i, d_j) -> the relative pose
    T_i^-1 T_j read in chart c; the barfoot form is Ad(T_i^-1) (S_ii - S_ij - S_ji + S_jj) Ad(T_i^-1)^T."""
    rng = np.random.default_rng(9)
    ti, tj = se3.exp(np.array([[2.0, 1.0, -1.0, 0.3, 0.2, -2.5], [-1.0, 4.0, 0.5, -1.0, 2.0, 0.4]]))
    joint = random_covariances(rng, 1, 12)[0]
    rel = se3.inverse(ti) @ tj

    def read(d: np.ndarray) -> np.ndarray:
        return c.local(rel, se3.inverse(c.perturb(ti, d[:6])) @ c.perturb(tj, d[6:]))

    n = numerical_jacobian(read, np.zeros(12))
    assert rel_error(relative_covariance(joint, ti, tj, c.name)[None], (n @ joint @ n.T)[None]) < TOL
    if c.name == "barfoot":
        a = se3.adjoint(se3.inverse(ti))
        s = joint[:6, :6] - joint[:6, 6:] - joint[6:, :6] + joint[6:, 6:]
        assert rel_error(relative_covariance(joint, ti, tj)[None], (a @ s @ a.T)[None]) < 1e-12


def test_relative_covariance_against_monte_carlo(grid, grid_marginals):
    """Poses drawn from the joint of two poses (barfoot chart), their relative pose read in the barfoot
    chart: the sample covariance is the relative covariance, to the sampling error."""
    poses = grid[1]
    i, j = 10, 110
    jm = grid_marginals.joint(i, j)
    rng = np.random.default_rng(10)
    samples = 20000
    d = rng.multivariate_normal(np.zeros(12), jm.joint, size=samples)
    left = cv.chart("barfoot")
    rel = se3.inverse(poses[i]) @ poses[j]
    read = left.local(rel[None], se3.inverse(left.perturb(poses[i][None], d[:, :6])) @ left.perturb(poses[j], d[:, 6:]))
    assert rel_error(np.cov(read.T)[None], jm.relative[None]) < 6 * np.sqrt(2 / samples) + 0.02  # + second order


def test_2d_joint_and_relative_against_gtsam():
    graph = graph_2d(seed=3)
    reference = gtsam_marginals(graph, graph.poses)
    i, j = 4, 31
    jm = joint_marginal(graph, graph.poses, i, j, chart="gtsam")
    ki, kj = int(graph.ids[i]), int(graph.ids[j])
    ref = reference.jointMarginalCovariance(gtsam.KeyVector([ki, kj]))
    ref_joint = np.block([[ref.at(ki, ki), ref.at(ki, kj)], [ref.at(kj, ki), ref.at(kj, kj)]])
    assert rel_error(jm.joint[None], ref_joint[None]) < 1e-9
    xy_theta = matrix_to_se2(graph.poses[[i, j]])
    h1, h2 = np.zeros((3, 3), order="F"), np.zeros((3, 3), order="F")
    gtsam.Pose2(*xy_theta[0]).between(gtsam.Pose2(*xy_theta[1]), h1, h2)
    h = np.hstack([h1, h2])
    assert rel_error(jm.relative[None], (h @ ref_joint @ h.T)[None]) < 1e-9


# --------------------------------------------------------- far from the origin ---


def test_marginals_do_not_depend_on_the_world_frame(grid, grid_marginals):
    """The same graph 100 km from the origin: the same covariances in the right charts (the elimination
    runs on right Jacobians, which do not see the origin)."""
    graph, poses = grid
    far = se3.exp(np.array([1e5, -7e4, 300.0, 0.3, -0.2, 1.0])) @ poses
    free = free_vertices(graph)
    near_cov = grid_marginals.covariances(chart="gtsam")[free]
    assert rel_error(marginals(graph, far, chart="gtsam")[free], near_cov) < 1e-9


# ------------------------------------------------------------- API and errors ---


def test_public_api_ids_and_errors(grid, grid_marginals):
    graph, poses = grid
    assert posegraph.marginals is marginals and posegraph.joint_marginal is joint_marginal
    everything = grid_marginals.covariances(chart="manif")
    picked = grid_marginals.covariances(chart="sophus", ids=[graph.ids[7], graph.ids[3]])
    np.testing.assert_array_equal(picked, everything[[7, 3]])
    at_file = marginals(graph, graph.poses, ids=[graph.ids[3]])
    np.testing.assert_array_equal(marginals(graph, None, ids=[graph.ids[3]]), at_file)  # None: the graph's poses
    with pytest.raises(ValueError, match="unknown chart"):
        marginals(graph, poses, chart="quaternion")
    with pytest.raises(ValueError, match="no vertex with id 999"):
        marginals(graph, poses, ids=[999])
    with pytest.raises(ValueError, match="poses must have shape"):
        marginals(graph, poses[:-1])
    with pytest.raises(ValueError, match="vertex indices"):
        joint_marginal(graph, poses, 0, graph.num_vertices)
    same = grid_marginals.joint(9, 9)  # a pose with itself: fully correlated, no relative uncertainty
    np.testing.assert_array_equal(same.joint[:6, :6], same.joint[6:, 6:])
    assert np.abs(same.relative).max() < 1e-12 * np.abs(same.joint).max()


# ----------------------------------------------------------------- ellipses ---


def test_translation_ellipses_are_drawn_for_a_thinned_subset(grid, grid_marginals):
    from posegraph.plots.ellipses import draw_translation_ellipses, ellipse_axes, thinned
    from posegraph.plots.figure import figure

    width, height, angle = ellipse_axes(np.array([[[4.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 9.0]]]))
    np.testing.assert_allclose(width, [8.0, 12.0])
    np.testing.assert_allclose(height, [4.0, 4.0])
    np.testing.assert_allclose(np.abs(angle), [0.0, 90.0])
    assert thinned(10, 20).tolist() == list(range(10)) and thinned(101, 5).tolist() == [0, 25, 50, 75, 100]
    poses = grid[1]
    cov = position_covariances(grid_marginals.covariances(chart="gtsam"), poses, "gtsam")
    ax = figure().add_subplot(1, 1, 1)
    drawn = draw_translation_ellipses(ax, poses, cov, count=30)
    assert len(drawn.get_offsets()) == 30  # the gauge pose (zero covariance) is never one of them
    assert not np.any(np.all(drawn.get_offsets() == poses[0, :2, 3], axis=1))
    assert draw_translation_ellipses(ax, poses[:1], cov[:1]) is None


def test_the_pass_holds_blas_to_one_thread_and_restores_it():
    from threadpoolctl import threadpool_info

    from posegraph.uncertainty import tree

    def threads() -> list[int]:
        return [info["num_threads"] for info in threadpool_info() if info["user_api"] == "blas"]

    before = threads()
    if not before:
        pytest.skip("no BLAS that threadpoolctl knows")
    with tree.one_blas_thread():
        assert set(threads()) == {1}
    assert threads() == before
    with pytest.raises(RuntimeError), tree.one_blas_thread():
        raise RuntimeError
    assert threads() == before
