"""The constant-velocity motion prior (factors.motion): its residual's meaning, its left-chart Jacobians
judged by central differences, its weight, the GTSAM adapter (cost and Jacobians in GTSAM's chart),
and its use by the document solver."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from factors import PriorFactors
from factors.motion import ConstantVelocityFactors, motion_sqrt_information
from posegraph.bridge import custom_factors
from posegraph.lie import se3
from posegraph.optimizer.lm import LevenbergMarquardt
from posegraph.optimizer.params import LMParams

from helpers import JAC_TOL, check_adapter, gtsam_poses, gtsam_values, numerical_factor_jacobians, twists, unit


def case(rng, m, angle, dt_range=(0.01, 1.0)):
    """Three keyframes per factor: T0 anywhere, T1 = T0 exp(xi_a), T2 = T1 exp(xi_b) (body-frame steps)."""
    t0 = se3.exp(twists(rng, m, rng.uniform(0, np.pi, m), rho_scale=20.0))
    t1 = t0 @ se3.exp(twists(rng, m, angle, rho_scale=1.0))
    t2 = t1 @ se3.exp(twists(rng, m, angle, rho_scale=1.0))
    poses = np.concatenate([t0, t1, t2])
    dt1, dt2 = rng.uniform(*dt_range, m), rng.uniform(*dt_range, m)
    f = ConstantVelocityFactors(
        i0=np.arange(m),
        i1=np.arange(m, 2 * m),
        i2=np.arange(2 * m, 3 * m),
        dt1=dt1,
        dt2=dt2,
        sqrt_information=motion_sqrt_information(rng.uniform(0.1, 2.0, 6), dt1, dt2),
    )
    return f, poses


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-4, 0.3, 1.5, 3.0])
def test_jacobians_match_central_differences(angle):
    rng = np.random.default_rng(1)
    f, poses = case(rng, 8, angle, dt_range=(0.5, 2.0))
    e, h = f.jacobians(poses)
    num = numerical_factor_jacobians(f, poses[f.keys])
    np.testing.assert_allclose(h, num, atol=JAC_TOL * np.abs(h).max(), rtol=0)
    assert h.shape == (8, 3, 6, 6) and e.shape == (8, 6)
    # e is left-invariant: one left perturbation of all three keyframes changes nothing, so the blocks sum to zero
    np.testing.assert_allclose(h.sum(axis=1), 0.0, atol=1e-9 * np.abs(h).max())


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    t1=st.floats(0.01, 5.0),
    t2=st.floats(0.01, 5.0),
    speed=st.floats(0.0, 30.0),
    turn=st.floats(0.0, 3.0),
)
def test_zero_exactly_on_a_constant_body_twist(seed, t1, t2, speed, turn):
    """Straight lines, circles and helices at any spacing: no velocity change, e = 0."""
    rng = np.random.default_rng(seed)
    w = np.concatenate([speed * unit(rng, 1)[0], turn * unit(rng, 1)[0]])
    start = se3.exp(twists(rng, 1, rng.uniform(0, np.pi), rho_scale=100.0))[0]
    poses = np.stack([start, start @ se3.exp(t1 * w), start @ se3.exp((t1 + t2) * w)])
    if np.linalg.norm((t1 + t2) * w[3:]) >= np.pi:  # the logarithm takes the shorter way round
        return
    f = ConstantVelocityFactors(i0=[0], i1=[1], i2=[2], dt1=[t1], dt2=[t2], sqrt_information=np.eye(6)[None])
    np.testing.assert_allclose(f.residuals(poses), 0.0, atol=1e-9 * max(1.0, speed, turn))


def test_residual_is_the_change_of_body_velocity():
    """Uniform acceleration along the body x axis: e = a (dt1 + dt2) / 2 on rho_x."""
    a, dt1, dt2 = 2.0, 0.3, 0.5
    x = lambda t: 0.5 * a * t * t  # noqa: E731
    poses = np.stack([np.eye(4)] * 3)
    for k, t in enumerate([0.0, dt1, dt1 + dt2]):
        poses[k, 0, 3] = x(t)
    f = ConstantVelocityFactors(i0=[0], i1=[1], i2=[2], dt1=[dt1], dt2=[dt2], sqrt_information=np.eye(6)[None])
    np.testing.assert_allclose(f.residuals(poses)[0], [a * (dt1 + dt2) / 2, 0, 0, 0, 0, 0], atol=1e-14)


def test_weight_is_the_wnoa_velocity_change_covariance():
    q = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    r = motion_sqrt_information(q, np.array([0.1, 1.0]), np.array([0.2, 2.0]))
    np.testing.assert_allclose(np.diagonal(r, axis1=1, axis2=2) ** -2, q[None] * np.array([[0.1], [1.0]]), rtol=1e-14)
    # by simulation: velocity a Brownian motion of PSD q, mean velocities over two adjacent intervals
    rng = np.random.default_rng(2)
    steps, dt1, dt2 = 400, 0.3, 0.9
    h = (dt1 + dt2) / steps
    v = np.cumsum(rng.normal(scale=np.sqrt(h), size=(20000, steps)), axis=1)
    k1 = round(dt1 / h)
    change = v[:, k1:].mean(axis=1) - v[:, :k1].mean(axis=1)
    assert np.var(change) == pytest.approx((dt1 + dt2) / 3, rel=0.05)


def test_validation_and_take():
    with pytest.raises(ValueError, match="dt1 must be positive"):
        ConstantVelocityFactors(i0=[0], i1=[1], i2=[2], dt1=[0.0], dt2=[1.0], sqrt_information=np.eye(6)[None])
    with pytest.raises(ValueError, match="integer"):
        ConstantVelocityFactors(i0=[0.0], i1=[1], i2=[2], dt1=[1.0], dt2=[1.0], sqrt_information=np.eye(6)[None])
    rng = np.random.default_rng(3)
    f, poses = case(rng, 5, 0.5)
    sub = f.take(np.array([1, 3]))
    np.testing.assert_allclose(sub.costs(poses), f.costs(poses)[[1, 3]])
    assert not f.absolute  # unchanged by a change of world frame
    g = se3.exp(np.array([1e5, -2e5, 30.0, 0.3, -0.2, 1.0]))
    np.testing.assert_allclose(f.residuals(g @ poses), f.residuals(poses), atol=1e-6)


# ------------------------------------------------------------------ adapter ---


@pytest.mark.parametrize("angle", [0.0, 1e-6, 1.0, 2.5])
def test_gtsam_adapter_cost_and_jacobians(angle):
    rng = np.random.default_rng(4)
    f, poses = case(rng, 3, angle, dt_range=(0.2, 1.5))
    poses[:, :3, 3] *= 0.05  # keep GTSAM's retract-based differences well conditioned
    check_adapter(f, poses, atol=JAC_TOL * 10, scaled=True)


def test_adapter_factor_inside_a_gtsam_graph_matches_posegraphs_solver():
    """A noisy line of poses with priors at both ends and the motion prior between: GTSAM's LM on the
    adapted factors and the document backend on the batched ones reach the same poses."""
    rng = np.random.default_rng(5)
    n = 8
    truth = se3.exp(np.outer(np.arange(n), [1.0, 0.2, 0.0, 0.0, 0.0, 0.1]))
    noisy = truth @ se3.exp(rng.normal(scale=0.05, size=(n, 6)))
    idx = np.arange(1, n - 1)
    motion = ConstantVelocityFactors(
        i0=idx - 1,
        i1=idx,
        i2=idx + 1,
        dt1=np.ones(n - 2),
        dt2=np.ones(n - 2),
        sqrt_information=motion_sqrt_information(np.full(6, 0.01), np.ones(n - 2), np.ones(n - 2)),
    )
    priors = PriorFactors(i=np.arange(n), measured=noisy, sqrt_information=np.broadcast_to(np.eye(6) * 20, (n, 6, 6)))
    tight = LMParams(relative_tol=1e-12, absolute_tol=1e-14)
    doc = LevenbergMarquardt([priors, motion], noisy, fixed=(), params=tight).run()
    graph = gtsam.NonlinearFactorGraph()
    for fac in custom_factors(priors) + custom_factors(motion):
        graph.add(fac)
    result = gtsam.LevenbergMarquardtOptimizer(graph, gtsam_values(noisy), tight.to_gtsam()).optimize()
    gt_poses = gtsam_poses(result, n)
    np.testing.assert_allclose(doc.poses, gt_poses, atol=1e-7)
    assert doc.final_cost == pytest.approx(graph.error(result), rel=1e-9)
    assert doc.final_cost < doc.initial_cost


def test_solver_pieces_reweighting_and_other_right_hand_sides():
    """LevenbergMarquardt's public pieces: step() is the Gauss-Newton step (the minimiser of
    |r + H d|^2), step(rhs) solves for another right-hand side and leaves the system as it was,
    retract moves the poses, set_factors reweights on the same poses."""
    rng = np.random.default_rng(6)
    f, poses = case(rng, 4, 0.4)
    n = poses.shape[0]
    priors = PriorFactors(
        i=np.arange(n),
        measured=poses @ se3.exp(rng.normal(scale=0.1, size=(n, 6))),
        sqrt_information=np.broadcast_to(np.eye(6), (n, 6, 6)),
    )
    lm = LevenbergMarquardt([priors, f], poses, fixed=())
    lins = lm.linearize(poses)
    gn = lm.step()

    def linear_cost(delta):
        return sum(float(np.sum((lin.residual + lm.jacobian_times(lin, delta)) ** 2)) for lin in lins)

    for _ in range(3):  # the step minimises the linearised cost: any other step is worse
        other = gn + 1e-3 * rng.normal(size=gn.shape)
        assert linear_cost(other) > linear_cost(gn)
    zero = lm.step([np.zeros_like(lin.residual) for lin in lins])
    np.testing.assert_allclose(zero, 0.0, atol=1e-15)
    np.testing.assert_allclose(lm.step(), gn, atol=1e-14)  # the system is the linearisation's again
    damped = lm.step(damping=1.0)
    assert np.linalg.norm(damped) < np.linalg.norm(gn)
    moved = lm.retract(poses, gn)
    assert lm.cost(moved) < lm.cost(poses)
    heavier = ConstantVelocityFactors(
        i0=f.i0, i1=f.i1, i2=f.i2, dt1=f.dt1, dt2=f.dt2, sqrt_information=10 * f.sqrt_information
    )
    before = lm.cost(poses)
    lm.set_factors(1, heavier)
    assert lm.cost(poses) == pytest.approx(priors.cost(poses) + 100 * f.cost(poses), rel=1e-10)
    assert lm.cost(poses) > before
    with pytest.raises(ValueError, match="same poses"):
        lm.set_factors(1, f.take(np.array([0, 1])))
