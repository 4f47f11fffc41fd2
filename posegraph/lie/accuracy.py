"""Accuracy of the float64 closed forms against the 50-digit series references (needs mpmath).

The angle grid and sampling of the accuracy table: for each rotation angle in
``ANGLES``, random unit axes, ``|rho|`` uniform in [0, 10] and ``alpha``
uniform in [0, 1] (the endpoints included).  The error of a value ``f``
against its reference is ``||f - f_ref||_F / max(1, ||f_ref||_F)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import reference as ref
from . import se3, so3

__all__ = [
    "ANGLES",
    "ANGLE_LABELS",
    "RHO_MAX",
    "Samples",
    "samples",
    "FUNCTIONS",
    "max_error",
    "log_roundtrip_error",
]

ANGLES: tuple[float, ...] = (
    0.0,
    1e-15,
    1e-12,
    1e-9,
    1e-8,
    1e-7,
    1e-6,
    1e-5,
    1e-4,
    1e-3,
    1e-2,
    0.1,
    0.5,
    1.0,
    2.0,
    3.0,
    np.pi - 1e-3,
    np.pi - 1e-6,
)
ANGLE_LABELS: tuple[str, ...] = (
    "0",
    "1e-15",
    "1e-12",
    "1e-9",
    "1e-8",
    "1e-7",
    "1e-6",
    "1e-5",
    "1e-4",
    "1e-3",
    "1e-2",
    "0.1",
    "0.5",
    "1",
    "2",
    "3",
    "pi-1e-3",
    "pi-1e-6",
)
RHO_MAX = 10.0


@dataclass(frozen=True)
class Samples:
    """Twists ``xi`` (m, 6) at rotation angle ``angle`` and interpolation fractions ``alpha`` (m,)."""

    angle: float
    xi: np.ndarray
    alpha: np.ndarray


def samples(angle: float, count: int, rng: np.random.Generator) -> Samples:
    """``count`` twists with rotation angle ``angle``, random axes and ``|rho| <= RHO_MAX``."""
    axis = rng.normal(size=(count, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    rho_dir = rng.normal(size=(count, 3))
    rho_dir /= np.linalg.norm(rho_dir, axis=1, keepdims=True)
    rho = rho_dir * rng.uniform(0.0, RHO_MAX, size=(count, 1))
    rho[0] = rho_dir[0] * RHO_MAX  # the largest translation is always in
    alpha = rng.uniform(0.0, 1.0, size=count)
    alpha[: min(count, 2)] = [0.0, 1.0][: min(count, 2)]
    return Samples(angle, np.concatenate([rho, angle * axis], axis=1), alpha)


# name -> (batched float64 function of (xi, alpha), reference of one (xi, alpha))
FUNCTIONS: dict[str, tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], Callable]] = {
    "so3.exp": (lambda xi, a: so3.exp(xi[:, 3:]), lambda xi, a: ref.so3_exp(xi[3:])),
    "so3.left_jacobian": (lambda xi, a: so3.left_jacobian(xi[:, 3:]), lambda xi, a: ref.so3_left_jacobian(xi[3:])),
    "so3.left_jacobian_inv": (
        lambda xi, a: so3.left_jacobian_inv(xi[:, 3:]),
        lambda xi, a: ref.so3_left_jacobian_inv(xi[3:]),
    ),
    "so3.interp_jacobian": (
        lambda xi, a: so3.interp_jacobian(a, xi[:, 3:]),
        lambda xi, a: ref.so3_interp_jacobian(a, xi[3:]),
    ),
    "se3.exp": (lambda xi, a: se3.exp(xi), lambda xi, a: ref.se3_exp(xi)),
    "se3.adjoint": (lambda xi, a: se3.adjoint(se3.exp(xi)), lambda xi, a: ref.se3_adjoint(xi)),
    "se3.left_jacobian": (lambda xi, a: se3.left_jacobian(xi), lambda xi, a: ref.se3_left_jacobian(xi)),
    "se3.left_jacobian_inv": (lambda xi, a: se3.left_jacobian_inv(xi), lambda xi, a: ref.se3_left_jacobian_inv(xi)),
    "se3.q_matrix": (lambda xi, a: se3.q_matrix(xi), lambda xi, a: ref.se3_q_matrix(xi)),
    "se3.interp_jacobian": (lambda xi, a: se3.interp_jacobian(a, xi), lambda xi, a: ref.se3_interp_jacobian(a, xi)),
}


def max_error(name: str, s: Samples) -> float:
    """Largest relative error of function ``name`` over the samples ``s``."""
    ours, reference = FUNCTIONS[name]
    values = ours(s.xi, s.alpha)
    return max(ref.relative_error(values[k], reference(s.xi[k], s.alpha[k])) for k in range(len(s.alpha)))


def log_roundtrip_error(s: Samples) -> tuple[float, float]:
    """Largest relative error of so3.log(so3.exp(phi)) and se3.log(se3.exp(xi)) against phi and xi."""
    phi = s.xi[:, 3:]
    e_so3 = np.linalg.norm(so3.log(so3.exp(phi)) - phi, axis=1) / np.maximum(1.0, np.linalg.norm(phi, axis=1))
    e_se3 = np.linalg.norm(se3.log(se3.exp(s.xi)) - s.xi, axis=1) / np.maximum(1.0, np.linalg.norm(s.xi, axis=1))
    return float(e_so3.max()), float(e_se3.max())
