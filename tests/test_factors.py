"""The sheet's SE(3) factors: Jacobians judged by central differences (left chart, and
GTSAM's right chart through the adapter), residuals and costs against GTSAM's own
Pose3 factors, and robust losses against GTSAM's mEstimators."""

from __future__ import annotations

import dataclasses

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

from helpers import (
    JAC_TOL,
    adapter_jacobians,
    check_adapter,
    gtsam_values,
    numerical_factor_jacobians,
    numerical_gtsam_jacobian,
    random_poses,
    twists,
)

RELATIVE_ANGLES = [0.0, 1e-9, 1e-4, 0.5, 2.0, 3.0, np.pi - 1e-4]


def sqrt_info(rng, m):
    """Random full (correlated) square-root information matrices, upper triangular."""
    a = rng.normal(size=(m, 6, 6))
    omega = a @ np.swapaxes(a, 1, 2) + 6 * np.eye(6)
    return np.swapaxes(np.linalg.cholesky(omega), 1, 2)


def between_case(rng, m, relative_angle, residual_angle):
    ti = random_poses(rng, m)
    rel = se3.exp(twists(rng, m, relative_angle))
    tj = ti @ rel
    z = rel @ se3.exp(twists(rng, m, residual_angle, rho_scale=0.5))
    poses = np.concatenate([ti, tj])
    f = BetweenFactors(i=np.arange(m), j=np.arange(m, 2 * m), measured=z, sqrt_information=sqrt_info(rng, m))
    return f, poses


def assert_left_jacobians_match_differences(f, poses):
    """The set's left-chart Jacobians against the numerical ones, to JAC_TOL; returns e."""
    e, h = f.jacobians(poses)
    np.testing.assert_allclose(h, numerical_factor_jacobians(f, poses[f.keys]), atol=JAC_TOL, rtol=0)
    return e


# ------------------------------------------------------- left-chart Jacobians ---


@pytest.mark.parametrize("relative_angle", RELATIVE_ANGLES)
@pytest.mark.parametrize("residual_angle", [0.0, 1e-3, 0.5, 2.5])
def test_between_jacobians_match_differences(relative_angle, residual_angle):
    rng = np.random.default_rng(1)
    f, poses = between_case(rng, 8, relative_angle, residual_angle)
    e = assert_left_jacobians_match_differences(f, poses)
    np.testing.assert_allclose(np.linalg.norm(e[:, 3:], axis=1), residual_angle, atol=1e-9)


@pytest.mark.parametrize("loss", [None, Huber(0.5)])
def test_between_linearisation_whitens_one_slot_and_negates_it_to_the_bit(loss):
    """``opposite_slots``: pose i's whitened Jacobians are pose j's negated, the same bits as whitening
    both slots (the general path), and sqrt(w) R H."""
    rng = np.random.default_rng(7)
    f, poses = between_case(rng, 64, 1.0, 0.5)
    f = dataclasses.replace(f, loss=loss)
    _, h = f.jacobians(poses)
    np.testing.assert_array_equal(h[:, 0], -h[:, 1])
    both_slots = type("BothSlots", (BetweenFactors,), {"opposite_slots": False})
    general = both_slots(**{field.name: getattr(f, field.name) for field in dataclasses.fields(f)})
    lin = f.linearize(poses)
    np.testing.assert_array_equal(lin.jacobians, general.linearize(poses).jacobians)
    r = f.sqrt_information @ f.residuals(poses)[:, :, None]
    w = 1.0 if loss is None else np.sqrt(loss.weight(np.linalg.norm(r[:, :, 0], axis=1)))[:, None, None, None]
    np.testing.assert_allclose(lin.jacobians, w * (f.sqrt_information[:, None] @ h), rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("residual_angle", [0.0, 1e-6, 0.7, 2.5])
def test_prior_jacobians_match_differences(residual_angle):
    rng = np.random.default_rng(2)
    t = random_poses(rng, 8)
    z = t @ se3.exp(twists(rng, 8, residual_angle, rho_scale=0.5))
    f = PriorFactors(i=np.arange(8), measured=z, sqrt_information=sqrt_info(rng, 8))
    assert_left_jacobians_match_differences(f, t)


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
    assert_left_jacobians_match_differences(f, poses)


@pytest.mark.parametrize("span_angle", [0.0, 1e-6, 1.0, 3.0])
def test_interpolated_between_jacobians_match_differences(span_angle):
    rng = np.random.default_rng(4)
    m = 6
    states = random_poses(rng, m)
    s2 = se3.exp(twists(rng, m, span_angle)) @ states
    s3 = se3.exp(twists(rng, m, span_angle)) @ s2
    poses = np.concatenate([states, s2, s3])
    idx = np.arange(m)
    alpha_a, alpha_b = rng.uniform(0, 1, m), rng.uniform(0, 1, m)
    ta = se3.interpolate(states, s2, alpha_a)
    tb = se3.interpolate(s2, s3, alpha_b)
    z = se3.inverse(ta) @ tb @ se3.exp(twists(rng, m, 0.2, rho_scale=0.1))
    f = InterpolatedBetweenFactors(
        a1=idx,
        a2=idx + m,
        alpha_a=alpha_a,
        b1=idx + m,
        b2=idx + 2 * m,
        alpha_b=alpha_b,
        measured=z,
        sqrt_information=sqrt_info(rng, m),
    )
    assert_left_jacobians_match_differences(f, poses)


def test_the_judge_refuses_near_misses_and_the_other_chart():
    """The comparisons above can fail: the right-chart Jacobians, or the left ones off by 3 JAC_TOL
    in one entry, do not pass; the numerical Jacobians themselves are far closer than JAC_TOL."""
    rng = np.random.default_rng(15)
    f, poses = between_case(rng, 8, 1.0, 0.5)
    _, h = f.jacobians(poses)
    num = numerical_factor_jacobians(f, poses[f.keys])
    assert np.abs(h - num).max() < JAC_TOL / 100
    near = h.copy()
    near[3, 1, 2, 4] += 3 * JAC_TOL
    for wrong in (near, charts.left_to_right_jacobian(h, poses[f.keys])):
        with pytest.raises(AssertionError):
            np.testing.assert_allclose(wrong, num, atol=JAC_TOL, rtol=0)


def test_interpolation_at_ends_is_a_prior_and_between_is_consistent():
    rng = np.random.default_rng(5)
    f, poses = interpolation_case(rng, 10, 1.5, 0.0)
    prior = PriorFactors(i=f.i1, measured=f.measured, sqrt_information=f.sqrt_information)
    np.testing.assert_allclose(f.costs(poses), prior.costs(poses), rtol=1e-12)
    f1 = InterpolationFactors(i1=f.i1, i2=f.i2, alpha=1.0, measured=f.measured, sqrt_information=f.sqrt_information)
    prior2 = PriorFactors(i=f.i2, measured=f.measured, sqrt_information=f.sqrt_information)
    np.testing.assert_allclose(f1.costs(poses), prior2.costs(poses), rtol=1e-10)


# ----------------------------------------------- against GTSAM's own factors ---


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
            int(f.i[k]),
            int(f.j[k]),
            gtsam.Pose3(f.measured[k]),
            gtsam.noiseModel.Gaussian.Information(charts.swap_matrix(omega[k])),
        )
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
                int(f.keys[k, slot]),
                gtsam.Pose3(f.measured[k]),
                gtsam.noiseModel.Gaussian.Information(charts.swap_matrix(omega[k])),
            )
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


@pytest.mark.parametrize("relative_angle", [0.0, 1e-6, 1.0, 3.0])
def test_between_and_prior_adapters(relative_angle):
    rng = np.random.default_rng(10)
    f, poses = between_case(rng, 4, relative_angle, 0.4)
    check_adapter(f, poses, atol=JAC_TOL * 10)
    z = poses[f.i] @ se3.exp(twists(rng, 4, 0.3))
    prior = PriorFactors(i=f.i, measured=z, sqrt_information=f.sqrt_information)
    check_adapter(prior, poses, atol=JAC_TOL * 10)


@pytest.mark.parametrize("alpha", [0.0, 0.3, 1.0])
def test_interpolation_adapter(alpha):
    rng = np.random.default_rng(11)
    f, poses = interpolation_case(rng, 4, 2.5, alpha)
    check_adapter(f, poses, atol=JAC_TOL * 10)


def test_interpolated_between_adapter_with_shared_states():
    rng = np.random.default_rng(12)
    poses = random_poses(rng, 3)
    # the two instants share state 1: keys (0, 1, 1, 2); and one factor inside a single pair: (0, 1, 0, 1)
    z = se3.exp(twists(rng, 2, 0.4))
    f = InterpolatedBetweenFactors(
        a1=np.array([0, 0]),
        a2=np.array([1, 1]),
        alpha_a=np.array([0.3, 0.2]),
        b1=np.array([1, 0]),
        b2=np.array([2, 1]),
        alpha_b=np.array([0.6, 0.9]),
        measured=z,
        sqrt_information=sqrt_info(rng, 2),
    )
    check_adapter(f, poses, atol=JAC_TOL * 10)


def test_the_gtsam_judge_refuses_the_sheets_order():
    """The adapter's blocks pass the numerical judge under GTSAM's retract; the same blocks with
    the tangent read in the sheet's order [rho, phi] (a convention slip) do not."""
    rng = np.random.default_rng(16)
    f, poses = between_case(rng, 4, 1.0, 0.4)
    values = gtsam_values(poses)
    for k, custom in enumerate(custom_factors(f)):
        keys = [int(f.i[k]), int(f.j[k])]
        blocks, _ = adapter_jacobians(custom, values, keys)
        for key in keys:
            num = numerical_gtsam_jacobian(custom, values, key)
            np.testing.assert_allclose(blocks[key], num, atol=JAC_TOL * 10, rtol=0)
            with pytest.raises(AssertionError):
                np.testing.assert_allclose(charts.swap_tangent(blocks[key]), num, atol=JAC_TOL * 10, rtol=0)


def test_take_and_validation():
    rng = np.random.default_rng(13)
    f, poses = between_case(rng, 6, 0.5, 0.2)
    sub = f.take(np.array([1, 4]))
    np.testing.assert_array_equal(sub.i, f.i[[1, 4]])
    np.testing.assert_allclose(sub.costs(poses), f.costs(poses)[[1, 4]])
    with pytest.raises(ValueError, match="measured"):
        BetweenFactors(
            i=np.arange(2), j=np.arange(2), measured=np.zeros((2, 3, 3)), sqrt_information=np.zeros((2, 6, 6))
        )
    with pytest.raises(ValueError, match="sqrt_information"):
        BetweenFactors(
            i=np.arange(2), j=np.arange(2), measured=np.zeros((2, 4, 4)), sqrt_information=np.zeros((3, 6, 6))
        )
    with pytest.raises(ValueError, match="integer"):
        BetweenFactors(
            i=np.zeros(2), j=np.arange(2), measured=np.zeros((2, 4, 4)), sqrt_information=np.zeros((2, 6, 6))
        )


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
    np.testing.assert_allclose(h_right, numerical_factor_jacobians(f, touched, side="right"), atol=JAC_TOL * 10, rtol=0)
