"""The accuracy table of the Lie core: float64 closed forms against 50-digit series references."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mpmath")

from posegraph.lie import accuracy, se3, so3

TOLERANCE = 1e-12
SAMPLES_PER_ANGLE = 3


@pytest.fixture(scope="module", params=range(len(accuracy.ANGLES)), ids=accuracy.ANGLE_LABELS)
def grid_samples(request) -> accuracy.Samples:
    return accuracy.samples(accuracy.ANGLES[request.param], SAMPLES_PER_ANGLE, np.random.default_rng(request.param))


@pytest.mark.parametrize("name", list(accuracy.FUNCTIONS))
def test_closed_form_matches_reference(name: str, grid_samples: accuracy.Samples) -> None:
    error = accuracy.max_error(name, grid_samples)
    assert np.isfinite(error)
    assert error <= TOLERANCE, f"{name} at angle {grid_samples.angle!r}: {error:.2e}"


def test_log_inverts_exp_on_grid(grid_samples: accuracy.Samples) -> None:
    e_so3, e_se3 = accuracy.log_roundtrip_error(grid_samples)
    assert e_so3 <= TOLERANCE and e_se3 <= TOLERANCE, (e_so3, e_se3)


@pytest.mark.parametrize("gap", [1e-7, 1e-8, 1e-9])
def test_log_inverts_exp_closer_to_pi(gap: float) -> None:
    s = accuracy.samples(np.pi - gap, 50, np.random.default_rng(7))
    e_so3, e_se3 = accuracy.log_roundtrip_error(s)
    assert e_so3 <= 1e-9 and e_se3 <= 1e-9, (e_so3, e_se3)


def test_log_at_exactly_pi_is_a_valid_rotation_vector() -> None:
    rng = np.random.default_rng(3)
    axes = rng.normal(size=(200, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    axes[:3] = np.eye(3)  # axis-aligned half turns: exp gives exact 0 and -1 entries
    c = so3.exp(np.pi * axes)
    phi = so3.log(c)
    np.testing.assert_allclose(np.linalg.norm(phi, axis=1), np.pi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(so3.exp(phi), c, rtol=0, atol=1e-12)
    # the axis is +/- the one we started from
    assert np.all(np.abs(np.abs(np.einsum("ij,ij->i", phi / np.pi, axes)) - 1.0) < 1e-12)
    # and a pose with a half turn: log then exp gives the pose back
    xi = np.concatenate([rng.uniform(-10, 10, size=(200, 3)), np.pi * axes], axis=1)
    t = se3.exp(xi)
    np.testing.assert_allclose(se3.exp(se3.log(t)), t, rtol=0, atol=1e-12)


def test_no_nan_at_zero() -> None:
    z3, z6 = np.zeros(3), np.zeros(6)
    for value in [
        so3.exp(z3),
        so3.log(np.eye(3)),
        so3.left_jacobian(z3),
        so3.left_jacobian_inv(z3),
        so3.interp_jacobian(0.5, z3),
        se3.exp(z6),
        se3.log(np.eye(4)),
        se3.left_jacobian(z6),
        se3.left_jacobian_inv(z6),
        se3.q_matrix(z6),
        se3.interp_jacobian(0.5, z6),
    ]:
        assert np.all(np.isfinite(value))
    np.testing.assert_array_equal(se3.left_jacobian(z6), np.eye(6))
    np.testing.assert_array_equal(se3.log(np.eye(4)), z6)
