"""posegraph.lie.complex_step: the float64 values of the closed forms for real input, and complex-step
derivatives that agree with the sheet's 60-digit series (posegraph.lie.reference) to ~1e-15."""

from __future__ import annotations

import numpy as np
import pytest

from posegraph.lie import complex_step as cs
from posegraph.lie import rotations, se3
from posegraph.lie.numerical import complex_step_jacobian, numerical_jacobian

reference = pytest.importorskip("posegraph.lie.reference")
ANGLES = [0.0, 1e-7, 0.8, 2.0, np.pi - 1e-6]


def twist(angle: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    return np.r_[rng.normal(scale=2.0, size=3), angle * axis / np.linalg.norm(axis)]


@pytest.mark.parametrize("angle", ANGLES)
def test_real_values_are_the_closed_forms(angle):
    xi = twist(angle, 1)
    t = se3.exp(xi)
    np.testing.assert_allclose(cs.se3_exp(xi), t, atol=1e-15)
    np.testing.assert_allclose(cs.se3_log(t), se3.log(t), atol=1e-9 if angle > 3 else 1e-14)
    np.testing.assert_allclose(
        cs.quaternion_from_matrix(t[:3, :3]), rotations.matrix_to_quaternion(t[:3, :3]), atol=1e-15
    )
    np.testing.assert_allclose(
        cs.matrix_from_quaternion(rotations.matrix_to_quaternion(t[:3, :3])), t[:3, :3], atol=1e-15
    )
    np.testing.assert_allclose(cs.se3_inverse(t), se3.inverse(t), atol=1e-15)


@pytest.mark.parametrize("angle", [0.0, 0.8, 2.0])
def test_complex_step_derivatives_match_the_series(angle):
    xi = twist(angle, 2)
    t = se3.exp(xi)
    inv = cs.se3_inverse(t)
    exp_j = complex_step_jacobian(lambda d: cs.se3_log(cs.se3_exp(xi + d) @ inv), np.zeros(6), batched=True)
    log_j = complex_step_jacobian(lambda d: cs.se3_log(cs.se3_exp(d) @ t), np.zeros(6), batched=True)
    assert reference.relative_error(exp_j, reference.se3_left_jacobian(xi)) < 2e-15
    assert reference.relative_error(log_j, reference.se3_left_jacobian_inv(xi)) < 4e-15
    # five-point resolves three to four orders less
    five = numerical_jacobian(lambda d: se3.log(se3.exp(xi + d) @ se3.inverse(t)), np.zeros(6))
    assert reference.relative_error(five, reference.se3_left_jacobian(xi)) > 1e-14


@pytest.mark.filterwarnings("ignore::numpy.exceptions.ComplexWarning")
def test_complex_step_refuses_a_float_only_function():
    with pytest.raises(TypeError, match="complex step does not apply"):
        complex_step_jacobian(lambda d: se3.log(se3.exp(d)), np.zeros(6))
    one_at_a_time = complex_step_jacobian(lambda d: cs.se3_log(cs.se3_exp(d)), np.zeros(6))
    np.testing.assert_allclose(one_at_a_time, np.eye(6), atol=1e-15)
