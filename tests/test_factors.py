"""The sheet's SE(3) factors: Jacobians judged by central differences (left chart, and
GTSAM's right chart through the adapter), residuals and costs against GTSAM's own
Pose3 factors, and robust losses against GTSAM's mEstimators."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest

from factors import (
    BetweenFactors,
    Cauchy,
    Huber,
    InterpolatedBetweenFactors,
    InterpolationFactors,
    PriorFactors,
    parse_loss,
)
from posegraph.bridge import custom_factors, robust_estimator
from posegraph.lie import charts, se3

H = 1e-6  # central-difference step
JAC_TOL = 2e-7  # central differences with h = 1e-6 are good to ~1e-9 times the curvature


def unit(rng, m):
    v = rng.normal(size=(m, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def twists(rng, m, angles, rho_scale=2.0):
    angles = np.broadcast_to(np.asarray(angles, dtype=float), (m,))
    return np.concatenate([rng.normal(scale=rho_scale, size=(m, 3)), angles[:, None] * unit(rng, m)], axis=1)


def random_poses(rng, m):
    return se3.exp(twists(rng, m, rng.uniform(0, np.pi, m), rho_scale=5.0))


RELATIVE_ANGLES = [0.0, 1e-9, 1e-4, 0.5, 2.0, 3.0, np.pi - 1e-4]


def sqrt_info(rng, m):
    """Random full (correlated) square-root information matrices, upper triangular."""
    a = rng.normal(size=(m, 6, 6))
    omega = a @ np.swapaxes(a, 1, 2) + 6 * np.eye(6)
    return np.swapaxes(np.linalg.cholesky(omega), 1, 2)


def numerical_local_jacobians(factors, touched, side="left"):
    """Central differences of e with respect to exp(d^) T (left) or T exp(d^) (right) of each
    touched slot: (m, k, 6, 6)."""
    m, k = touched.shape[:2]
    out = np.zeros((m, k, 6, 6))
    for s in range(k):
        for d in range(6):
            step = np.zeros(6)
            step[d] = H
            plus, minus = touched.copy(), touched.copy()
            if side == "left":
                plus[:, s] = se3.exp(step) @ touched[:, s]
                minus[:, s] = se3.exp(-step) @ touched[:, s]
            else:
                plus[:, s] = touched[:, s] @ se3.exp(step)
                minus[:, s] = touched[:, s] @ se3.exp(-step)
            e_plus = factors._local(plus, jacobians=False)[0]
            e_minus = factors._local(minus, jacobians=False)[0]
            out[:, s, :, d] = (e_plus - e_minus) / (2 * H)
    return out


def between_case(rng, m, relative_angle, residual_angle):
    ti = random_poses(rng, m)
    rel = se3.exp(twists(rng, m, relative_angle))
    tj = ti @ rel
    z = rel @ se3.exp(twists(rng, m, residual_angle, rho_scale=0.5))
    poses = np.concatenate([ti, tj])
    f = BetweenFactors(i=np.arange(m), j=np.arange(m, 2 * m), measured=z, sqrt_information=sqrt_info(rng, m))
    return f, poses


# ------------------------------------------------------- left-chart Jacobians ---

@pytest.mark.parametrize("relative_angle", RELATIVE_ANGLES)
@pytest.mark.parametrize("residual_angle", [0.0, 1e-3, 0.5, 2.5])
def test_between_jacobians_match_differences(relative_angle, residual_angle):
    rng = np.random.default_rng(1)
    f, poses = between_case(rng, 8, relative_angle, residual_angle)
    e, h = f.jacobians(poses)
    np.testing.assert_allclose(h, numerical_local_jacobians(f, poses[f.keys]), atol=JAC_TOL, rtol=0)
    np.testing.assert_allclose(np.linalg.norm(e[:, 3:], axis=1), residual_angle, atol=1e-9)


@pytest.mark.parametrize("residual_angle", [0.0, 1e-6, 0.7, 2.5])
def test_prior_jacobians_match_differences(residual_angle):
    rng = np.random.default_rng(2)
    t = random_poses(rng, 8)
    z = t @ se3.exp(twists(rng, 8, residual_angle, rho_scale=0.5))
    f = PriorFactors(i=np.arange(8), measured=z, sqrt_information=sqrt_info(rng, 8))
    _, h = f.jacobians(t)
    np.testing.assert_allclose(h, numerical_local_jacobians(f, t[f.keys]), atol=JAC_TOL, rtol=0)


def interpolation_case(rng, m, span_angle, alpha):
    t1 = random_poses(rng, m)
    t2 = se3.exp(twists(rng, m, span_angle, rho_scale=3.0)) @ t1  # |xi_21| rotation = span_angle
    pred = se3.interpolate(t1, t2, alpha)
    z = pred @ se3.exp(twists(rng, m, 0.3, rho_scale=0.2))
    f = InterpolationFactors(
        i1=np.arange(m), i2=np.arange(m, 2 * m), alpha=alpha, measured=z, sqrt_information=sqrt_info(rng, m)
    )
    return f, np.concatenate([t1, t2])


@pytest.mark.parametrize("alpha", [0.0, 0.3, 0.5, 1.0, -0.2, 1.25])
@pytest.mark.parametrize("span_angle", [0.0, 1e-8, 1e-3, 1.0, 2.0, 3.0])
def test_interpolation_jacobians_match_differences(alpha, span_angle):
    rng = np.random.default_rng(3)
    f, poses = interpolation_case(rng, 6, span_angle, alpha)
    _, h = f.jacobians(poses)
    np.testing.assert_allclose(h, numerical_local_jacobians(f, poses[f.keys]), atol=JAC_TOL, rtol=0)


@pytest.mark.parametrize("span_angle", [0.0, 1e-6, 1.0, 3.0])
def test_interpolated_between_jacobians_match_differences(span_angle):
    rng = np.random.default_rng(4)
    m = 6
    states = np.concatenate([random_poses(rng, m)] * 1)
    s2 = se3.exp(twists(rng, m, span_angle)) @ states
    s3 = se3.exp(twists(rng, m, span_angle)) @ s2
    poses = np.concatenate([states, s2, s3])
    idx = np.arange(m)
    alpha_a, alpha_b = rng.uniform(0, 1, m), rng.uniform(0, 1, m)
    ta = se3.interpolate(states, s2, alpha_a)
    tb = se3.interpolate(s2, s3, alpha_b)
    z = se3.inverse(ta) @ tb @ se3.exp(twists(rng, m, 0.2, rho_scale=0.1))
    f = InterpolatedBetweenFactors(
        a1=idx, a2=idx + m, alpha_a=alpha_a, b1=idx + m, b2=idx + 2 * m, alpha_b=alpha_b,
        measured=z, sqrt_information=sqrt_info(rng, m),
    )  # fmt: skip
    _, h = f.jacobians(poses)
    np.testing.assert_allclose(h, numerical_local_jacobians(f, poses[f.keys]), atol=JAC_TOL, rtol=0)


def test_interpolation_at_ends_is_a_prior_and_between_is_consistent():
    rng = np.random.default_rng(5)
    f, poses = interpolation_case(rng, 10, 1.5, 0.0)
    prior = PriorFactors(i=f.i1, measured=f.measured, sqrt_information=f.sqrt_information)
    np.testing.assert_allclose(f.costs(poses), prior.costs(poses), rtol=1e-12)
    f1 = InterpolationFactors(
        i1=f.i1, i2=f.i2, alpha=1.0, measured=f.measured, sqrt_information=f.sqrt_information
    )
    prior2 = PriorFactors(i=f.i2, measured=f.measured, sqrt_information=f.sqrt_information)
    np.testing.assert_allclose(f1.costs(poses), prior2.costs(poses), rtol=1e-10)


# ----------------------------------------------- against GTSAM's own factors ---

def gtsam_values(poses):
    values = gtsam.Values()
    for k, t in enumerate(poses):
        values.insert(k, gtsam.Pose3(t))
    return values


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-8, 1e-4, 0.5, 2.0, 3.0, np.pi - 1e-6])
def test_exp_log_agree_with_gtsam_pose3(angle):
    rng = np.random.default_rng(6)
    for xi in twists(rng, 20, angle, rho_scale=5.0):
        t = se3.exp(xi)
        g = gtsam.Pose3.Expmap(charts.swap_tangent(xi))
        np.testing.assert_allclose(t, g.matrix(), atol=1e-12 * max(1, np.linalg.norm(xi)), rtol=0)
        np.testing.assert_allclose(
            se3.log(t), charts.swap_tangent(gtsam.Pose3.Logmap(gtsam.Pose3(t))), atol=1e-12 * max(1, np.linalg.norm(xi))
        )


@pytest.mark.parametrize("relative_angle", RELATIVE_ANGLES)
def test_between_cost_equals_gtsam_between_factor(relative_angle):
    rng = np.random.default_rng(7)
    f, poses = between_case(rng, 12, relative_angle, 0.8)
    values = gtsam_values(poses)
    omega = np.swapaxes(f.sqrt_information, 1, 2) @ f.sqrt_information
    e = f.residuals(poses)
    costs = f.costs(poses)
    for k in range(len(f)):
        factor = gtsam.BetweenFactorPose3(
            int(f.i[k]), int(f.j[k]), gtsam.Pose3(f.measured[k]),
            gtsam.noiseModel.Gaussian.Information(charts.swap_matrix(omega[k])),
        )  # fmt: skip
        np.testing.assert_allclose(charts.swap_tangent(e[k]), factor.unwhitenedError(values), atol=1e-12)
        assert costs[k] == pytest.approx(factor.error(values), rel=1e-12)


def test_interpolation_cost_at_ends_equals_gtsam_prior():
    rng = np.random.default_rng(8)
    for alpha, slot in [(0.0, 0), (1.0, 1)]:
        f, poses = interpolation_case(rng, 10, 2.0, alpha)
        values = gtsam_values(poses)
        omega = np.swapaxes(f.sqrt_information, 1, 2) @ f.sqrt_information
        costs = f.costs(poses)
        for k in range(len(f)):
            prior = gtsam.PriorFactorPose3(
                int(f.keys[k, slot]), gtsam.Pose3(f.measured[k]),
                gtsam.noiseModel.Gaussian.Information(charts.swap_matrix(omega[k])),
            )  # fmt: skip
            assert costs[k] == pytest.approx(prior.error(values), rel=1e-10)


@pytest.mark.parametrize("loss", [Huber(1.345), Cauchy(0.5)])
def test_robust_losses_match_gtsam(loss):
    s = np.concatenate([np.linspace(0, 10, 101), [1e-9, 1.345, 0.5]])
    estimator = robust_estimator(loss)
    np.testing.assert_allclose(loss.loss(s), [estimator.loss(x) for x in s], rtol=1e-14)
    np.testing.assert_allclose(loss.weight(s), [estimator.weight(x) for x in s], rtol=1e-14)
    rng = np.random.default_rng(9)
    f, poses = between_case(rng, 10, 1.0, 0.9)
    robust = BetweenFactors(i=f.i, j=f.j, measured=f.measured, sqrt_information=f.sqrt_information, loss=loss)
    values = gtsam_values(poses)
    omega = np.swapaxes(f.sqrt_information, 1, 2) @ f.sqrt_information
    costs = robust.costs(poses)
    assert np.all(costs < f.costs(poses))  # large residuals: the robust cost is below the quadratic one
    for k in range(len(f)):
        model = gtsam.noiseModel.Robust.Create(
            estimator, gtsam.noiseModel.Gaussian.Information(charts.swap_matrix(omega[k]))
        )
        factor = gtsam.BetweenFactorPose3(int(f.i[k]), int(f.j[k]), gtsam.Pose3(f.measured[k]), model)
        assert costs[k] == pytest.approx(factor.error(values), rel=1e-12)


def test_parse_loss():
    assert parse_loss("huber:1.5") == Huber(1.5)
    assert parse_loss("Cauchy:0.1") == Cauchy(0.1)
    assert parse_loss("none") is None
    for bad in ["tukey:1", "huber", "huber:-1", "huber:x", "cauchy:nan"]:
        with pytest.raises(ValueError):
            parse_loss(bad)


# ------------------------------------------------------------------ adapter ---

def adapter_jacobians(factor, values, keys):
    """Whitened A per key and b of one CustomFactor linearised by GTSAM."""
    jf = factor.linearize(values)
    a = np.array(jf.getA())  # a copy: getA is a view into jf
    order = list(jf.keys())
    return {k: a[:, 6 * order.index(k) : 6 * order.index(k) + 6] for k in keys}, np.array(jf.getb())


def numerical_gtsam_jacobian(factor, values, key):
    """Central differences of the whitened error under GTSAM's retract of one key."""
    base = values.atPose3(key)
    cols = []
    for d in range(6):
        step = np.zeros(6)
        step[d] = H
        v_plus, v_minus = gtsam.Values(values), gtsam.Values(values)
        v_plus.update(key, base.retract(step))
        v_minus.update(key, base.retract(-step))
        cols.append((factor.whitenedError(v_plus) - factor.whitenedError(v_minus)) / (2 * H))
    return np.stack(cols, axis=1)


def check_adapter(factor_set, poses):
    values = gtsam_values(poses)
    customs = custom_factors(factor_set)
    costs = factor_set.costs(poses)
    for k, custom in enumerate(customs):
        assert custom.error(values) == pytest.approx(costs[k], rel=1e-12)
        keys = list(dict.fromkeys(int(x) for x in factor_set.keys[k]))
        blocks, b = adapter_jacobians(custom, values, keys)
        np.testing.assert_allclose(-b, custom.whitenedError(values), atol=1e-12)
        for key in keys:
            np.testing.assert_allclose(
                blocks[key], numerical_gtsam_jacobian(custom, values, key), atol=JAC_TOL * 10, rtol=0
            )


@pytest.mark.parametrize("relative_angle", [0.0, 1e-6, 1.0, 3.0])
def test_between_and_prior_adapters(relative_angle):
    rng = np.random.default_rng(10)
    f, poses = between_case(rng, 4, relative_angle, 0.4)
    check_adapter(f, poses)
    z = poses[f.i] @ se3.exp(twists(rng, 4, 0.3))
    prior = PriorFactors(i=f.i, measured=z, sqrt_information=f.sqrt_information)
    check_adapter(prior, poses)


@pytest.mark.parametrize("alpha", [0.0, 0.3, 1.0])
def test_interpolation_adapter(alpha):
    rng = np.random.default_rng(11)
    f, poses = interpolation_case(rng, 4, 2.5, alpha)
    check_adapter(f, poses)


def test_interpolated_between_adapter_with_shared_states():
    rng = np.random.default_rng(12)
    poses = random_poses(rng, 3)
    # the two instants share state 1: keys (0, 1, 1, 2); and one factor inside a single pair: (0, 1, 0, 1)
    z = se3.exp(twists(rng, 2, 0.4))
    f = InterpolatedBetweenFactors(
        a1=np.array([0, 0]), a2=np.array([1, 1]), alpha_a=np.array([0.3, 0.2]),
        b1=np.array([1, 0]), b2=np.array([2, 1]), alpha_b=np.array([0.6, 0.9]),
        measured=z, sqrt_information=sqrt_info(rng, 2),
    )  # fmt: skip
    check_adapter(f, poses)


def test_take_and_validation():
    rng = np.random.default_rng(13)
    f, poses = between_case(rng, 6, 0.5, 0.2)
    sub = f.take(np.array([1, 4]))
    np.testing.assert_array_equal(sub.i, f.i[[1, 4]])
    np.testing.assert_allclose(sub.costs(poses), f.costs(poses)[[1, 4]])
    with pytest.raises(ValueError, match="measured"):
        BetweenFactors(i=np.arange(2), j=np.arange(2), measured=np.zeros((2, 3, 3)), sqrt_information=np.zeros((2, 6, 6)))
    with pytest.raises(ValueError, match="sqrt_information"):
        BetweenFactors(i=np.arange(2), j=np.arange(2), measured=np.zeros((2, 4, 4)), sqrt_information=np.zeros((3, 6, 6)))
    with pytest.raises(ValueError, match="integer"):
        BetweenFactors(i=np.zeros(2), j=np.arange(2), measured=np.zeros((2, 4, 4)), sqrt_information=np.zeros((2, 6, 6)))


@pytest.mark.parametrize("kind", ["between", "interpolation"])
@pytest.mark.parametrize("angle", [0.0, 1e-7, 1.0, 3.0])
def test_batched_jacobians_in_the_right_chart(kind, angle):
    """H_right = H_left Ad(T), judged by differences of right perturbations T exp(d^)."""
    rng = np.random.default_rng(14)
    if kind == "between":
        f, poses = between_case(rng, 6, angle, 0.6)
    else:
        f, poses = interpolation_case(rng, 6, angle, 0.4)
    touched = poses[f.keys]
    _, h_left = f.jacobians(poses)
    h_right = charts.left_to_right_jacobian(h_left, touched)
    np.testing.assert_allclose(h_right, numerical_local_jacobians(f, touched, side="right"), atol=JAC_TOL * 10, rtol=0)
