"""Whole graphs: the sheet's factors through the GTSAM adapter reach the same optimum as
GTSAM's built-in Pose3 factors, on synthetic sphere, torus, grid and random-walk graphs;
and interpolation factors agree with an independent GTSAM-side implementation."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest
from gtsam.utils.numerical_derivative import numericalDerivative21, numericalDerivative22

from factors import BetweenFactors, InterpolationFactors
from posegraph.bridge import custom_factors
from posegraph.graph.synthetic import SHAPES, make_graph
from posegraph.lie import charts, se3

from helpers import gtsam_poses, gtsam_values


def lm(graph: gtsam.NonlinearFactorGraph, initial: gtsam.Values) -> gtsam.Values:
    params = gtsam.LevenbergMarquardtParams()
    params.setRelativeErrorTol(1e-15)
    params.setAbsoluteErrorTol(1e-15)
    params.setMaxIterations(200)
    return gtsam.LevenbergMarquardtOptimizer(graph, initial, params).optimize()


def gauge(graph: gtsam.NonlinearFactorGraph, pose: np.ndarray) -> None:
    graph.add(gtsam.PriorFactorPose3(0, gtsam.Pose3(pose), gtsam.noiseModel.Isotropic.Sigma(6, 1e-6)))


def assert_same_optimum(builtin, custom, initial, truth):
    n = truth.shape[0]
    a = lm(builtin, initial)
    b = lm(custom, initial)
    cost_a, cost_b = builtin.error(a), custom.error(b)
    assert cost_b == pytest.approx(cost_a, rel=1e-9)
    assert builtin.error(initial) == pytest.approx(custom.error(initial), rel=1e-12)
    assert cost_a < 0.5 * builtin.error(initial)  # it did optimise,
    assert cost_a <= builtin.error(gtsam_values(truth))  # to a minimum at least as low as the truth
    pa, pb = gtsam_poses(a, n), gtsam_poses(b, n)
    np.testing.assert_allclose(pb, pa, atol=1e-7, rtol=0)
    return cost_a


@pytest.mark.parametrize("shape", SHAPES)
def test_between_factors_reach_gtsam_optimum(shape):
    synth = make_graph(shape, n_poses=64, seed=3)
    g = synth.graph
    omega_g = charts.swap_matrix(g.information)
    builtin = gtsam.NonlinearFactorGraph()
    for k in range(g.num_edges):
        builtin.add(
            gtsam.BetweenFactorPose3(
                int(g.edge_i[k]),
                int(g.edge_j[k]),
                gtsam.Pose3(g.measured[k]),
                gtsam.noiseModel.Gaussian.Information(omega_g[k]),
            )
        )
    ours = BetweenFactors(i=g.edge_i, j=g.edge_j, measured=g.measured, sqrt_information=g.sqrt_information())
    custom = gtsam.NonlinearFactorGraph()
    for f in custom_factors(ours):
        custom.add(f)
    gauge(builtin, g.poses[0])
    gauge(custom, g.poses[0])
    initial = gtsam_values(g.poses)
    assert ours.cost(g.poses) == pytest.approx(builtin.error(initial), rel=1e-9)  # the gauge prior is 0 at the start
    assert_same_optimum(builtin, custom, initial, synth.truth)


def _interpolation_factor_gtsam_side(key1, key2, alpha, z, model):
    """An independent interpolation factor: GTSAM's own Pose3 ops (T1 exp(alpha log(T1^-1 T2))),
    error Logmap(Z^-1 T(alpha)) in GTSAM's order, Jacobians by GTSAM's numerical derivatives."""
    z = gtsam.Pose3(z)

    def predict(t1: gtsam.Pose3, t2: gtsam.Pose3) -> np.ndarray:
        t_alpha = t1.compose(gtsam.Pose3.Expmap(alpha * gtsam.Pose3.Logmap(t1.between(t2))))
        return gtsam.Pose3.Logmap(z.between(t_alpha))

    def error(this, values, jacobians):
        t1, t2 = values.atPose3(key1), values.atPose3(key2)
        if jacobians is not None:
            jacobians[0] = numericalDerivative21(predict, t1, t2, 1e-6)
            jacobians[1] = numericalDerivative22(predict, t1, t2, 1e-6)
        return predict(t1, t2)

    return gtsam.CustomFactor(model, [key1, key2], error)


def test_interpolation_factors_mixed_with_builtin_reach_the_same_optimum():
    """Keyframe states with built-in odometry between them, and poses measured at instants
    between keyframes (interpolation factors): ours through the adapter against the GTSAM-side one."""
    rng = np.random.default_rng(5)
    synth = make_graph("random_walk", n_poses=41, seed=5, sigma_trans=0.02, sigma_rot=0.01)
    truth = synth.truth
    keyframes = np.arange(0, 41, 4)  # states: every 4th pose
    n_states = len(keyframes)
    odo_sigma = np.array([0.3, 0.3, 0.3, 0.05, 0.05, 0.05])  # GTSAM order [rot, trans]
    builtin_part = gtsam.NonlinearFactorGraph()
    for s in range(n_states - 1):
        z = se3.inverse(truth[keyframes[s]]) @ truth[keyframes[s + 1]]
        z = z @ se3.exp(rng.normal(size=6) * charts.swap_tangent(odo_sigma))
        builtin_part.add(
            gtsam.BetweenFactorPose3(s, s + 1, gtsam.Pose3(z), gtsam.noiseModel.Diagonal.Sigmas(odo_sigma))
        )
    gauge(builtin_part, truth[0])
    # measurements of the intermediate poses, as interpolations between their keyframes
    instants = np.setdiff1d(np.arange(40), keyframes)
    left = instants // 4
    alpha = (instants - keyframes[left]) / 4.0
    sigma = np.array([0.02] * 3 + [0.01] * 3)  # ours: [trans, rot]
    z = truth[instants] @ se3.exp(rng.normal(size=(len(instants), 6)) * sigma)
    r = np.broadcast_to(np.diag(1 / sigma), (len(instants), 6, 6))
    ours = InterpolationFactors(i1=left, i2=left + 1, alpha=alpha, measured=z, sqrt_information=r)

    graph_ours = gtsam.NonlinearFactorGraph(builtin_part)
    for f in custom_factors(ours):
        graph_ours.add(f)
    graph_ref = gtsam.NonlinearFactorGraph(builtin_part)
    model_ref = gtsam.noiseModel.Diagonal.Sigmas(charts.swap_tangent(sigma))
    for k in range(len(instants)):
        graph_ref.add(
            _interpolation_factor_gtsam_side(int(left[k]), int(left[k]) + 1, float(alpha[k]), z[k], model_ref)
        )

    initial = gtsam_values(truth[keyframes] @ se3.exp(rng.normal(size=(n_states, 6)) * 0.05))
    assert_same_optimum(graph_ref, graph_ours, initial, truth[keyframes])
