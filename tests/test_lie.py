"""Properties of posegraph.lie: shapes and broadcasting, inverses, series forms, and
every Jacobian judged by central numerical derivatives."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from posegraph.lie import se3, series, so3
from posegraph.lie.numerical import numerical_jacobian

ANGLES = [0.0, 1e-12, 1e-8, 1e-5, 1e-2, 0.5, 1.5, 3.0, np.pi - 1e-6]


def random_twists(rng: np.random.Generator, angles, rho_max: float = 10.0) -> np.ndarray:
    angles = np.asarray(angles, dtype=float)
    axis = rng.normal(size=angles.shape + (3,))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    rho = rng.uniform(-rho_max, rho_max, size=angles.shape + (3,)) / np.sqrt(3)
    return np.concatenate([rho, angles[..., None] * axis], axis=-1)


# ---------------------------------------------------------------- shapes ---


@pytest.mark.parametrize("batch", [(), (5,), (2, 3)])
def test_shapes_and_batching_match_one_at_a_time(batch) -> None:
    rng = np.random.default_rng(0)
    xi = random_twists(rng, rng.uniform(0, 3, size=batch))
    alpha = rng.uniform(0, 1, size=batch)
    p = rng.normal(size=batch + (4,))
    t = se3.exp(xi)
    expected_shapes = {
        "so3.hat": (so3.hat(xi[..., 3:]), (3, 3)),
        "so3.exp": (so3.exp(xi[..., 3:]), (3, 3)),
        "so3.log": (so3.log(so3.exp(xi[..., 3:])), (3,)),
        "so3.J": (so3.left_jacobian(xi[..., 3:]), (3, 3)),
        "so3.Jinv": (so3.left_jacobian_inv(xi[..., 3:]), (3, 3)),
        "so3.A": (so3.interp_jacobian(alpha, xi[..., 3:]), (3, 3)),
        "se3.hat": (se3.hat(xi), (4, 4)),
        "se3.curlyhat": (se3.curlyhat(xi), (6, 6)),
        "se3.odot": (se3.odot(p), (4, 6)),
        "se3.circledcirc": (se3.circledcirc(p), (6, 4)),
        "se3.exp": (t, (4, 4)),
        "se3.log": (se3.log(t), (6,)),
        "se3.inverse": (se3.inverse(t), (4, 4)),
        "se3.adjoint": (se3.adjoint(t), (6, 6)),
        "se3.J": (se3.left_jacobian(xi), (6, 6)),
        "se3.Jinv": (se3.left_jacobian_inv(xi), (6, 6)),
        "se3.Q": (se3.q_matrix(xi), (3, 3)),
        "se3.A": (se3.interp_jacobian(alpha, xi), (6, 6)),
        "se3.interpolate": (se3.interpolate(t, se3.exp(0.5 * xi), alpha), (4, 4)),
    }
    for name, (value, tail) in expected_shapes.items():
        assert value.shape == batch + tail, name
    if batch:  # batched results equal the unbatched ones
        flat = xi.reshape(-1, 6)
        fa = alpha.reshape(-1)
        for k in range(flat.shape[0]):
            idx = np.unravel_index(k, batch)
            np.testing.assert_array_equal(se3.left_jacobian_inv(xi)[idx], se3.left_jacobian_inv(flat[k]))
            np.testing.assert_array_equal(se3.interp_jacobian(alpha, xi)[idx], se3.interp_jacobian(fa[k], flat[k]))
            np.testing.assert_array_equal(se3.log(t)[idx], se3.log(t[idx]))


def test_arguments_broadcast() -> None:
    rng = np.random.default_rng(1)
    xi = random_twists(rng, rng.uniform(0, 3, size=4))  # (4, 6)
    alpha = np.linspace(0, 1, 3)[:, None]  # (3, 1)
    a = se3.interp_jacobian(alpha, xi)
    assert a.shape == (3, 4, 6, 6)
    np.testing.assert_array_equal(a[2, 1], se3.interp_jacobian(alpha[2, 0], xi[1]))
    t1, t2 = se3.exp(xi[:1]), se3.exp(xi)  # (1, 4, 4) against (4, 4, 4)
    assert se3.interpolate(t1, t2, 0.25).shape == (4, 4, 4)


def test_wrong_shapes_are_refused() -> None:
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        so3.exp(np.zeros(4))
    with pytest.raises(ValueError, match=r"\(\.\.\., 4, 4\)"):
        se3.log(np.eye(3))


# ----------------------------------------------------- inverses, algebra ---

finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


@settings(max_examples=200, deadline=None)
@given(arrays(float, 6, elements=finite), st.floats(0, np.pi - 1e-6))
def test_exp_log_roundtrip(v: np.ndarray, angle: float) -> None:
    phi = v[3:]
    n = np.linalg.norm(phi)
    phi = phi / n * angle if n > 1e-300 else np.zeros(3)
    xi = np.concatenate([v[:3], phi])
    np.testing.assert_allclose(se3.log(se3.exp(xi)), xi, rtol=0, atol=1e-12 * max(1.0, np.linalg.norm(xi)))
    t = se3.exp(xi)
    np.testing.assert_allclose(se3.exp(se3.log(t)), t, rtol=0, atol=1e-12 * max(1.0, np.linalg.norm(xi)))


@settings(max_examples=100, deadline=None)
@given(arrays(float, 6, elements=finite))
def test_hat_vee_are_inverse(xi: np.ndarray) -> None:
    np.testing.assert_array_equal(se3.vee(se3.hat(xi)), xi)
    np.testing.assert_array_equal(se3.curlyvee(se3.curlyhat(xi)), xi)
    np.testing.assert_array_equal(so3.vee(so3.hat(xi[:3])), xi[:3])
    u, v = xi[:3], xi[3:]
    np.testing.assert_allclose(so3.hat(u) @ v, np.cross(u, v), atol=1e-13)


def test_inverse_adjoint_and_jacobian_inverse() -> None:
    rng = np.random.default_rng(2)
    xi = random_twists(rng, np.repeat(ANGLES, 4))
    t = se3.exp(xi)
    eye4, eye6 = np.broadcast_to(np.eye(4), t.shape), np.broadcast_to(np.eye(6), xi.shape[:1] + (6, 6))
    np.testing.assert_allclose(se3.inverse(t) @ t, eye4, atol=1e-13)
    np.testing.assert_allclose(se3.inverse(t), se3.exp(-xi), atol=1e-12)
    np.testing.assert_allclose(se3.left_jacobian_inv(xi) @ se3.left_jacobian(xi), eye6, atol=1e-12)
    # Ad(T) x^ = (T x^ T^-1)^v for any x: the adjoint acts by conjugation
    x = rng.normal(size=xi.shape)
    lhs = np.einsum("...ij,...j->...i", se3.adjoint(t), x)
    rhs = se3.vee(t @ se3.hat(x) @ se3.inverse(t))
    np.testing.assert_allclose(lhs, rhs, atol=1e-11)


# ----------------------------------------------------------- series forms ---


@pytest.mark.parametrize("angle", ANGLES)
def test_closed_forms_agree_with_series(angle: float) -> None:
    rng = np.random.default_rng(int(angle * 1000))
    xi = random_twists(rng, np.full(3, angle), rho_max=3.0)
    alpha = np.array([0.0, 0.3, 1.0])
    phi_hat, xi_hat, xi_curly = so3.hat(xi[:, 3:]), se3.hat(xi), se3.curlyhat(xi)
    n = 80
    pairs = [
        (so3.exp(xi[:, 3:]), series.exp_series(phi_hat, n)),
        (se3.exp(xi), series.exp_series(xi_hat, n)),
        (se3.adjoint(se3.exp(xi)), series.exp_series(xi_curly, n)),
        (so3.left_jacobian(xi[:, 3:]), series.jacobian_series(phi_hat, n)),
        (se3.left_jacobian(xi), series.jacobian_series(xi_curly, n)),
        (se3.q_matrix(xi), series.q_series(xi, 40)),
    ]
    if angle < 2.0:  # the Bernoulli and Faulhaber series converge for |phi| < 2 pi, slowly near pi
        pairs += [
            (so3.left_jacobian_inv(xi[:, 3:]), series.jacobian_inv_series(phi_hat, n)),
            (se3.left_jacobian_inv(xi), series.jacobian_inv_series(xi_curly, n)),
            (so3.interp_jacobian(alpha, xi[:, 3:]), series.interp_jacobian_series(alpha, phi_hat, n)),
            (se3.interp_jacobian(alpha, xi), series.interp_jacobian_series(alpha, xi_curly, n)),
        ]
    for closed, summed in pairs:
        np.testing.assert_allclose(closed, summed, rtol=0, atol=1e-12 * max(1.0, np.abs(summed).max()))


def test_bernoulli_and_faulhaber_numbers() -> None:
    from fractions import Fraction

    assert [series.bernoulli(n) for n in range(7)] == [
        Fraction(1),
        Fraction(-1, 2),
        Fraction(1, 6),
        Fraction(0),
        Fraction(-1, 30),
        Fraction(0),
        Fraction(1, 42),
    ]
    # every one to B_79 exactly, against mpmath's (B_1 = -1/2 in both)
    import mpmath

    from posegraph.lie._scalar import bernoulli_numbers

    assert bernoulli_numbers(80) == [Fraction(*map(int, mpmath.bernfrac(k))) for k in range(80)]
    assert [bernoulli_numbers(k) for k in range(3)] == [[], [Fraction(1)], [Fraction(1), Fraction(-1, 2)]]
    # at whole alpha, F_n(alpha) = sum_{k < alpha} k^n
    for n in range(6):
        for a in range(1, 5):
            assert series.faulhaber(n, a) == pytest.approx(sum(k**n for k in range(a)), abs=1e-9)


# ------------------------------------------- Jacobians against differences ---

Z3, Z6 = np.zeros(3), np.zeros(6)


@pytest.mark.parametrize("angle", ANGLES)
def test_left_jacobians_are_derivatives_of_exp(angle: float) -> None:
    """exp((xi + d)^) exp(xi^)^-1 = exp((J d)^) to first order, and J_r for the right side."""
    rng = np.random.default_rng(11)
    xi = random_twists(rng, np.full(3, angle), rho_max=3.0)  # three at once: the differences are batched
    t_inv = se3.inverse(se3.exp(xi))
    left = numerical_jacobian(lambda d: se3.log(se3.exp(xi + d) @ t_inv), Z6)
    np.testing.assert_allclose(se3.left_jacobian(xi), left, atol=1e-8, rtol=0)
    right = numerical_jacobian(lambda d: se3.log(t_inv @ se3.exp(xi + d)), Z6)
    np.testing.assert_allclose(se3.right_jacobian(xi), right, atol=1e-8, rtol=0)
    c_inv = so3.exp(-xi[:, 3:])
    left3 = numerical_jacobian(lambda d: so3.log(so3.exp(xi[:, 3:] + d) @ c_inv), Z3)
    np.testing.assert_allclose(so3.left_jacobian(xi[:, 3:]), left3, atol=1e-8, rtol=0)


@pytest.mark.parametrize("angle", ANGLES)
def test_inverse_jacobians_are_derivatives_of_log(angle: float) -> None:
    """log(exp(d^) T) = log(T) + J^-1 d to first order (J_r^-1 on the right)."""
    rng = np.random.default_rng(12)
    xi = random_twists(rng, np.full(3, min(angle, np.pi - 1e-3)), rho_max=3.0)
    t = se3.exp(xi)
    left = numerical_jacobian(lambda d: se3.log(se3.exp(d) @ t), Z6)
    np.testing.assert_allclose(se3.left_jacobian_inv(xi), left, atol=1e-7, rtol=0)
    right = numerical_jacobian(lambda d: se3.log(t @ se3.exp(d)), Z6)
    np.testing.assert_allclose(se3.right_jacobian_inv(xi), right, atol=1e-7, rtol=0)
    c = so3.exp(xi[:, 3:])
    left3 = numerical_jacobian(lambda d: so3.log(so3.exp(d) @ c), Z3)
    np.testing.assert_allclose(so3.left_jacobian_inv(xi[:, 3:]), left3, atol=1e-7, rtol=0)


@pytest.mark.parametrize("alpha", [-0.2, 0.0, 0.3, 0.5, 1.0, 1.2])
@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-4, 0.5, 2.0, 3.0])
def test_interp_jacobian_is_derivative_of_power(alpha: float, angle: float) -> None:
    """(exp(d^) T)^alpha (T^alpha)^-1 = exp((A(alpha, xi) d)^) to first order."""
    rng = np.random.default_rng(13)
    xi = random_twists(rng, np.full(2, angle), rho_max=3.0)
    t, t_alpha_inv = se3.exp(xi), se3.exp(-alpha * xi)
    power = numerical_jacobian(lambda d: se3.log(se3.exp(alpha * se3.log(se3.exp(d) @ t)) @ t_alpha_inv), Z6)
    np.testing.assert_allclose(se3.interp_jacobian(alpha, xi), power, atol=1e-7, rtol=0)
    c, c_alpha_inv = so3.exp(xi[:, 3:]), so3.exp(-alpha * xi[:, 3:])
    power3 = numerical_jacobian(lambda d: so3.log(so3.exp(alpha * so3.log(so3.exp(d) @ c)) @ c_alpha_inv), Z3)
    np.testing.assert_allclose(so3.interp_jacobian(alpha, xi[:, 3:]), power3, atol=1e-7, rtol=0)


def test_the_judge_resolves_errors_down_to_its_tolerance() -> None:
    """The comparisons above can fail: J's series cut after n terms passes the 1e-8 comparison exactly
    when its true error is well below 1e-8, and the right Jacobian does not pass as the left one."""
    rng = np.random.default_rng(15)
    xi = random_twists(rng, [0.8], rho_max=3.0)[0]
    t_inv = se3.inverse(se3.exp(xi))
    numeric = numerical_jacobian(lambda d: se3.log(se3.exp(xi + d) @ t_inv), Z6)
    exact = se3.left_jacobian(xi)
    assert np.abs(numeric - exact).max() < 1e-10
    verdicts = set()
    for n in range(1, 60):
        cut = series.jacobian_series(se3.curlyhat(xi), n)
        error = np.abs(cut - exact).max()
        passes = bool(np.all(np.abs(cut - numeric) <= 1e-8))
        if error > 2e-8 or error < 0.5e-8:
            assert passes == (error < 0.5e-8), (n, error)
            verdicts.add(passes)
    assert verdicts == {True, False}
    assert not np.all(np.abs(se3.right_jacobian(xi) - numeric) <= 1e-8)


def test_interpolate_endpoints_and_midpoint() -> None:
    rng = np.random.default_rng(14)
    t1 = se3.exp(random_twists(rng, rng.uniform(0, 3, 20)))
    t2 = se3.exp(random_twists(rng, rng.uniform(0, 3, 20)))
    np.testing.assert_allclose(se3.interpolate(t1, t2, 0.0), t1, atol=1e-12)
    np.testing.assert_allclose(se3.interpolate(t1, t2, 1.0), t2, atol=1e-11)
    mid = se3.interpolate(t1, t2, 0.5)
    # the midpoint is half way in the group: applying the same half step again lands on t2
    np.testing.assert_allclose(mid @ se3.inverse(t1) @ mid, t2, atol=1e-11)
