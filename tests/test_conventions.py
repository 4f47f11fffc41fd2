"""posegraph.conventions: every conversion between every pair of charts, in both directions,
judged by five-point central differences (to 1e-9) at random poses (tiny and near-pi rotations included), and the
GTSAM chart against GTSAM's own Pose3 derivatives."""

from __future__ import annotations

import itertools

import gtsam
import numpy as np
import pytest

from posegraph import conventions as cv
from posegraph.lie import se3
from posegraph.lie.numerical import numerical_jacobian

CHARTS = list(cv.CHARTS.values())
ALL = list(cv.ALL_CHARTS.values())  # with Ceres' and g2o's
PAIRS = list(itertools.product(ALL, ALL))
ANGLES = [0.0, 1e-9, 1e-4, 0.7, 2.0, 3.0, np.pi - 1e-4]
TOL = 1e-9


def twists(seed: int, angles=ANGLES, rho: float = 3.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(len(angles), 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return np.concatenate([rng.normal(scale=rho, size=(len(angles), 3)), np.asarray(angles)[:, None] * axis], 1)


def poses(seed: int) -> np.ndarray:
    return se3.exp(twists(seed))


Z6 = np.zeros(6)
EYE6 = np.broadcast_to(np.eye(6), (len(ANGLES), 6, 6))


@pytest.mark.parametrize("a, b", PAIRS, ids=[f"{a.name}->{b.name}" for a, b in PAIRS])
def test_tangent_map_is_the_derivative_of_changing_chart(a, b):
    t = poses(1)  # all poses at once: the charts and the differences are batched
    numeric = numerical_jacobian(lambda d: b.local(t, a.perturb(t, d)), Z6)
    np.testing.assert_allclose(cv.tangent_map(a, b, t), numeric, atol=TOL, rtol=0)
    # and back: M_ba M_ab = 1
    np.testing.assert_allclose(cv.tangent_map(b, a, t) @ cv.tangent_map(a, b, t), EYE6[: len(t)], atol=1e-12)


@pytest.mark.parametrize("a, b", PAIRS, ids=[f"{a.name}->{b.name}" for a, b in PAIRS])
def test_covariance_information_and_jacobian_conversions(a, b):
    rng = np.random.default_rng(2)
    t = poses(2)
    draws = [(rng.normal(size=(6, 6)), rng.normal(size=6), rng.normal(size=6) * 0.3, rng.normal(size=6)) for _ in t]
    g, other, z, v = (np.stack(x) for x in zip(*draws))
    sigma = g @ np.swapaxes(g, 1, 2) + np.eye(6)
    sigma_b = cv.convert_covariance(sigma, a, b, t)
    np.testing.assert_allclose(cv.convert_covariance(sigma_b, b, a, t), sigma, rtol=1e-10, atol=1e-10)
    omega_b = cv.convert_information(np.linalg.inv(sigma), a, b, t)
    np.testing.assert_allclose(omega_b, np.linalg.inv(sigma_b), rtol=1e-8, atol=1e-8)
    # a Jacobian w.r.t. the pose: of the between error against a fixed other pose
    base = se3.inverse(se3.exp(other) @ se3.exp(z))

    def f(tt):
        return se3.log(base @ tt)

    h_a = numerical_jacobian(lambda d: f(a.perturb(t, d)), Z6)
    h_b = numerical_jacobian(lambda d: f(b.perturb(t, d)), Z6)
    scale = np.maximum(1, np.abs(h_b).max(axis=(1, 2)))[:, None, None]  # per pose
    np.testing.assert_allclose(cv.convert_jacobian(h_a, a, b, t) / scale, h_b / scale, atol=TOL, rtol=1e-7)
    np.testing.assert_allclose(cv.convert_vector(cv.convert_vector(v, a, b, t), b, a, t), v, atol=1e-10)


@pytest.mark.parametrize("c", CHARTS, ids=[c.name for c in CHARTS])
def test_exp_and_log_jacobians_of_each_chart(c):
    xi_sheet = twists(3)
    xi = c.from_sheet(xi_sheet)
    t = c.exp(xi)
    numeric_exp = numerical_jacobian(lambda d: c.local(t, c.exp(xi + d)), Z6)
    np.testing.assert_allclose(c.exp_jacobian(xi), numeric_exp, atol=TOL, rtol=0)
    inside = np.linalg.norm(xi_sheet[:, 3:], axis=1) < np.pi - 1e-3  # log is continuous there
    numeric_log = numerical_jacobian(lambda d: c.log(c.perturb(t[inside], d)), Z6)
    np.testing.assert_allclose(c.log_jacobian(t[inside]), numeric_log, atol=TOL, rtol=0)
    np.testing.assert_allclose(c.log_jacobian(t) @ c.exp_jacobian(xi), EYE6[: len(t)], atol=1e-10)


@pytest.mark.parametrize("c", ALL, ids=[c.name for c in ALL])
def test_between_jacobians_in_each_chart(c):
    rng = np.random.default_rng(4)
    t = poses(4)
    steps, noise = (np.stack(x) for x in zip(*[(rng.normal(size=6), rng.normal(size=6) * 0.2) for _ in t]))
    tj = t @ se3.exp(steps)
    z = se3.inverse(t) @ tj @ se3.exp(noise)
    e, hi, hj = cv.between_jacobians(c, t, tj, z)

    def f(ti, tjj):
        return c.between_error(ti, tjj, z)

    if isinstance(c, cv.Chart):  # the exponential charts' error is the sheet's, reordered
        np.testing.assert_allclose(e, c.from_sheet(se3.log(se3.inverse(t @ z) @ tj)), atol=1e-14)
    np.testing.assert_allclose(hi, numerical_jacobian(lambda d: f(c.perturb(t, d), tj), Z6), atol=TOL)
    np.testing.assert_allclose(hj, numerical_jacobian(lambda d: f(t, c.perturb(tj, d)), Z6), atol=TOL)


def test_gtsam_chart_is_gtsams_pose3():
    g = cv.chart("gtsam")
    for xi_sheet in twists(5):
        xi = g.from_sheet(xi_sheet)
        t = gtsam.Pose3.Expmap(xi)
        np.testing.assert_allclose(g.exp(xi), t.matrix(), atol=1e-12)
        np.testing.assert_allclose(g.exp_jacobian(xi), gtsam.Pose3.ExpmapDerivative(xi), atol=1e-11)
        np.testing.assert_allclose(g.log_jacobian(t.matrix()), gtsam.Pose3.LogmapDerivative(t), atol=1e-9)
        np.testing.assert_allclose(g.adjoint(t.matrix()), t.AdjointMap(), atol=1e-12)
        # GTSAM's retract is the right chart
        d = np.linspace(-1e-3, 1e-3, 6)
        np.testing.assert_allclose(g.perturb(t.matrix(), d), t.retract(d).matrix(), atol=1e-14)


def test_chart_names():
    assert cv.chart("manif") is cv.chart("jaxlie") is cv.chart("sophus")
    assert cv.chart("ceres-eigen") is cv.chart("ceres") and cv.chart("g2o").side == "right"
    with pytest.raises(ValueError, match="no SE\\(2\\) counterpart"):
        cv.tangent_map_se2(cv.chart("ceres"), cv.chart("barfoot"), np.eye(3))
    assert cv.chart("barfoot").side == "left" and cv.chart("gtsam").order == "phi-rho"
    with pytest.raises(ValueError, match="unknown chart"):
        cv.chart("quaternion")


def _g2o_error(e_pose: np.ndarray) -> np.ndarray:
    """g2o's EdgeSE3 error of an error pose: [translation, quaternion vector part (w >= 0)]."""
    c = e_pose[:3, :3]
    w = 0.5 * np.sqrt(max(0.0, 1.0 + np.trace(c)))
    qv = np.array([c[2, 1] - c[1, 2], c[0, 2] - c[2, 0], c[1, 0] - c[0, 1]]) / (4 * w)
    return np.concatenate([e_pose[:3, 3], qv])


@pytest.mark.parametrize("size", [1e-2, 1e-3, 1e-4])
def test_g2o_information_convention(size):
    """The same small error costs the same under g2o's error with Omega_g2o and under the
    rotation-vector error with D Omega_g2o D, to second order in the error."""
    rng = np.random.default_rng(6)
    g = rng.normal(size=(6, 6))
    omega_g2o = g @ g.T + 6 * np.eye(6)
    omega_phi = cv.information_g2o_to_phi(omega_g2o)
    np.testing.assert_allclose(cv.information_phi_to_g2o(omega_phi), omega_g2o, rtol=1e-14)
    np.testing.assert_allclose(omega_phi[3:, 3:], omega_g2o[3:, 3:] / 4, rtol=1e-14)
    for _ in range(5):
        e = rng.normal(size=6) * size
        eg = _g2o_error(se3.exp(e))
        cost_g2o, cost_phi = eg @ omega_g2o @ eg, e @ omega_phi @ e
        assert cost_phi == pytest.approx(cost_g2o, rel=30 * size)


QUATERNION = list(cv.QUATERNION_CHARTS.values())


@pytest.mark.parametrize("c", QUATERNION, ids=[c.name for c in QUATERNION])
def test_quaternion_charts_exp_log_adjoint_and_first_order_map(c):
    """Ceres' and g2o's charts: their analytic Jacobians against five-point differences of their own
    retraction (angles up to 2.5 rad: nearer pi, g2o's 1 / w outgrows five-point's resolution; the
    complex step judges there), and the half rotation."""
    xi_sheet = twists(7, angles=[0.0, 1e-4, 0.7, 2.0, 2.5])
    t = se3.exp(xi_sheet)
    eye = np.broadcast_to(np.eye(6), (len(t), 6, 6))
    xi = c.log(t)
    base = c.exp(xi)
    np.testing.assert_allclose(base, t, atol=1e-12)
    np.testing.assert_allclose(
        c.exp_jacobian(xi), numerical_jacobian(lambda d: c.local(base, c.exp(xi + d)), Z6), atol=1e-8
    )
    np.testing.assert_allclose(c.log_jacobian(t), numerical_jacobian(lambda d: c.log(c.perturb(t, d)), Z6), atol=1e-8)
    np.testing.assert_allclose(c.from_left(t) @ c.to_left(t), eye, atol=1e-12)
    left = cv.chart("barfoot")
    np.testing.assert_allclose(
        c.from_left(t), numerical_jacobian(lambda d: c.local(t, left.perturb(t, d)), Z6), atol=1e-8
    )
    near_pi = cv.example(twists(8, angles=[np.pi - 1e-3])[0])
    assert cv.check_jacobians([c], [near_pi]).passed
    # a small rotation about z by theta: the chart's rotation coordinate is theta / 2
    theta = 1e-3
    np.testing.assert_allclose(c.log(se3.exp(np.array([0, 0, 0, 0, 0, theta])))[5], theta / 2, rtol=1e-6)


@pytest.mark.parametrize("c", ALL, ids=[c.name for c in ALL])
def test_operations_jacobians_in_every_chart(c):
    """act, inverse, compose, plus, minus and interpolation: each Jacobian against five-point differences."""
    from posegraph.conventions import operations as ops

    rng = np.random.default_rng(9)
    ti, tj = se3.exp(rng.normal(size=6) * 0.5), se3.exp(rng.normal(size=6) * 0.5)  # relative angle ~1 rad
    p = rng.normal(size=3)
    _, h_t, h_p = ops.act(c, ti, p)
    np.testing.assert_allclose(h_t, numerical_jacobian(lambda d: ops.act_value(c.perturb(ti, d), p), Z6), atol=TOL)
    np.testing.assert_allclose(h_p, numerical_jacobian(lambda d: ops.act_value(ti, p + d), np.zeros(3)), atol=TOL)
    inv, h = ops.inverse(c, ti)
    np.testing.assert_allclose(
        h, numerical_jacobian(lambda d: c.local(inv, se3.inverse(c.perturb(ti, d))), Z6), atol=TOL
    )
    t12, h1, h2 = ops.compose(c, ti, tj)
    np.testing.assert_allclose(h1, numerical_jacobian(lambda d: c.local(t12, c.perturb(ti, d) @ tj), Z6), atol=TOL)
    np.testing.assert_allclose(h2, numerical_jacobian(lambda d: c.local(t12, ti @ c.perturb(tj, d)), Z6), atol=TOL)
    d0, m1, m2 = ops.minus(c, ti, tj)
    np.testing.assert_allclose(c.perturb(ti, d0), tj, atol=1e-12)
    np.testing.assert_allclose(m1, numerical_jacobian(lambda d: c.local(c.perturb(ti, d), tj), Z6), atol=TOL)
    np.testing.assert_allclose(m2, numerical_jacobian(lambda d: c.local(ti, c.perturb(tj, d)), Z6), atol=TOL)
    x, p_t, p_d = ops.plus(c, ti, d0)
    np.testing.assert_allclose(
        p_t, numerical_jacobian(lambda d: c.local(x, c.perturb(c.perturb(ti, d), d0)), Z6), atol=TOL
    )
    np.testing.assert_allclose(p_d, numerical_jacobian(lambda d: c.local(x, c.perturb(ti, d0 + d)), Z6), atol=TOL)
    ta, i1, i2 = ops.interpolate(c, ti, tj, 0.3)
    f1 = numerical_jacobian(lambda d: c.local(ta, ops.interpolate_value(c.perturb(ti, d), tj, 0.3)), Z6)
    f2 = numerical_jacobian(lambda d: c.local(ta, ops.interpolate_value(ti, c.perturb(tj, d), 0.3)), Z6)
    np.testing.assert_allclose(i1, f1, atol=TOL)
    np.testing.assert_allclose(i2, f2, atol=TOL)
    if c.name == "barfoot":  # the sheet's A(alpha, xi) itself
        np.testing.assert_allclose(i2, se3.interp_jacobian(0.3, se3.log(tj @ se3.inverse(ti))), atol=1e-14)


def test_the_parsers_names_are_the_charts():
    """names.py (what the CLI's parsers read without building the charts) lists the exponential charts in
    order, and every alias names a chart."""
    from posegraph.conventions import charts, names

    assert tuple(charts.CHARTS) == names.EXPONENTIAL_CHARTS
    assert set(names.ALIASES.values()) <= set(charts.ALL_CHARTS)
