"""Sheet section "SO(3) Identities and Approximations: (left) Jacobian" and its legend (12 records).

``J(phi) = int_0^1 C^alpha d alpha`` is the left Jacobian, ``A(alpha, phi)``
the interpolation Jacobian, ``C^alpha = exp(alpha phi^)``; perturbations are
on the left.  ``B_n`` are the Bernoulli numbers with ``B_1 = -1/2``.  Checks
run on the rotation vectors ``(n, 3)`` of ``_samples._twists``; J and A are
``(n, 3, 3)``.
"""

from __future__ import annotations

import numpy as np

from posegraph.lie import series, so3

from ._coefficients import _ONE_MINUS_COS_OVER, _SIN_OVER, _half_cot_half
from ._linalg import (
    BERNOULLI_TERMS,
    JACOBIAN_TERMS,
    IllTyped,
    _about_0,
    _eq,
    _errors_eq,
    _eye,
    _integral01,
    _interp_perturbation,
    _mv,
    _outer,
    _s,
    _so3_log_near,
    _t,
)
from ._order import Errors
from ._registry import SO3_JACOBIAN, SheetSection
from ._samples import _alphas, _directions, _twists, _unit

__all__: list[str] = []  # the checks register themselves with the sheet's registry

line = SheetSection(SO3_JACOBIAN).line


@line(
    "so3.jacobian.definition",
    kind="definition",
    printed=(
        r"\mathbf{J} &= \int_0^1 \mathbf{C}^\alpha d\alpha \equiv \sum_{n=0}^{\infty} \frac{1}{(n+1)!} (\phi^\wedge)^n"
    ),
    claim="J = int_0^1 C^alpha d alpha = sum (phi^)^n / (n+1)!, C^alpha = exp(alpha phi^)",
)
def _so3_jacobian_definition(rng: np.random.Generator) -> float:
    """J = int_0^1 C^alpha d alpha (C^alpha = exp(alpha phi^)) = sum (phi^)^n/(n+1)!; so3.left_jacobian agrees."""
    phi = _twists(rng).phi
    integral = _integral01(lambda a: so3.exp(a * phi))
    ref = series.jacobian_series(so3.hat(phi), JACOBIAN_TERMS)
    return max(_eq(integral, ref), _eq(so3.left_jacobian(phi), ref))


def _so3_jacobian_closed(angle: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The printed closed form sin(phi)/phi 1 + (1 - sin(phi)/phi) a a^T + (1 - cos phi)/phi a^ (n, 3, 3)."""
    sinc = _SIN_OVER(angle)
    identity = _s(sinc) * _eye(len(angle), 3)
    return identity + _s(1.0 - sinc) * _outer(axis, axis) + _s(_ONE_MINUS_COS_OVER(angle)) * so3.hat(axis)


@line(
    "so3.jacobian.closed_form",
    printed=(
        r"&\equiv \frac{\sin \phi}{\phi} \mathbf{1} + \left(1 - \frac{\sin \phi}{\phi}\right) \mathbf{a}\mathbf{a}^T + "
        r"\frac{1 - \cos \phi}{\phi} \mathbf{a}^\wedge"
    ),
    claim="J = sin(phi)/phi 1 + (1 - sin(phi)/phi) a a^T + (1 - cos phi)/phi a^",
)
def _so3_jacobian_closed_form(rng: np.random.Generator) -> float:
    s = _twists(rng)
    ref = series.jacobian_series(so3.hat(s.phi), JACOBIAN_TERMS)
    return _eq(_so3_jacobian_closed(s.angle, s.axis), ref)


@line(
    "so3.jacobian.approx",
    kind="approximation",
    order=1,
    printed=r"&\approx \mathbf{1} + \frac{1}{2} \phi^\wedge",
    claim="J ~ 1 + phi^/2",
)
def _so3_jacobian_approx(rng: np.random.Generator) -> Errors:
    return _about_0(_directions(rng), so3.left_jacobian, lambda p: _eye(len(p), 3) + 0.5 * so3.hat(p))


@line(
    "so3.jacobian.inverse_series",
    printed=r"\mathbf{J}^{-1} &\equiv \sum_{n=0}^{\infty} \frac{B_n}{n!} (\phi^\wedge)^n",
    claim="J^-1 = sum B_n / n! (phi^)^n, B_1 = -1/2 (|phi| < 2 pi)",
    reading="B_n the Bernoulli numbers with B_1 = -1/2",
)
def _so3_jacobian_inv_series(rng: np.random.Generator) -> float:
    phi = _twists(rng).phi
    inv = np.linalg.inv(series.jacobian_series(so3.hat(phi), JACOBIAN_TERMS))
    return max(
        _eq(series.jacobian_inv_series(so3.hat(phi), BERNOULLI_TERMS), inv), _eq(so3.left_jacobian_inv(phi), inv)
    )


@line(
    "so3.jacobian.inverse_closed_form",
    printed=(
        r"&\equiv \frac{\phi}{2} \cot \frac{\phi}{2} \mathbf{1} + \left(1 - \frac{\phi}{2} \cot \frac{\phi}{2}\right) "
        r"\mathbf{a}\mathbf{a}^T - \frac{\phi}{2} \mathbf{a}^\wedge"
    ),
    claim="J^-1 = (phi/2) cot(phi/2) 1 + (1 - (phi/2) cot(phi/2)) a a^T - (phi/2) a^",
    reading="phi is the angle; (phi/2) a^ = phi^/2 with the vector phi",
)
def _so3_jacobian_inv_closed_form(rng: np.random.Generator) -> float:
    s = _twists(rng)
    k = _half_cot_half(s.angle)
    printed = _s(k) * _eye(len(k), 3) + _s(1.0 - k) * _outer(s.axis, s.axis) - _s(0.5 * s.angle) * so3.hat(s.axis)
    return _eq(printed, np.linalg.inv(series.jacobian_series(so3.hat(s.phi), JACOBIAN_TERMS)))


@line(
    "so3.jacobian.inverse_approx",
    kind="approximation",
    order=1,
    printed=r"&\approx \mathbf{1} - \frac{1}{2} \phi^\wedge",
    claim="J^-1 ~ 1 - phi^/2",
)
def _so3_jacobian_inv_approx(rng: np.random.Generator) -> Errors:
    return _about_0(_directions(rng), so3.left_jacobian_inv, lambda p: _eye(len(p), 3) - 0.5 * so3.hat(p))


@line(
    "so3.jacobian.perturbation",
    kind="approximation",
    order=1,
    printed=r"\exp((\phi + \delta\phi)^\wedge) &\approx \exp((\mathbf{J} \delta\phi)^\wedge) \exp(\phi^\wedge)",
    claim="exp((phi + dphi)^) ~ exp((J dphi)^) exp(phi^) (error O(|dphi|^2))",
)
def _so3_perturbation(rng: np.random.Generator) -> Errors:
    phi = _twists(rng).phi
    d = _unit(rng, len(phi))
    c, j = so3.exp(phi), so3.left_jacobian(phi)
    return lambda h: _errors_eq(so3.exp(phi + h * d), so3.exp(_mv(j, h * d)) @ c)


@line(
    "so3.jacobian.exp_relation",
    printed=r"\mathbf{C} &\equiv \mathbf{1} + \phi^\wedge \mathbf{J}",
    claim="C = 1 + phi^ J",
)
def _so3_exp_relation(rng: np.random.Generator) -> float:
    phi = _twists(rng).phi
    term = so3.hat(phi) @ so3.left_jacobian(phi)
    return _eq(so3.exp(phi), _eye(len(phi), 3) + term, term)


@line(
    "so3.jacobian.left_right",
    printed=r"\mathbf{J}(\phi) &\equiv \mathbf{C} \mathbf{J}(-\phi)",
    claim="J(phi) = C J(-phi)",
)
def _so3_left_right(rng: np.random.Generator) -> float:
    phi = _twists(rng).phi
    return _eq(so3.left_jacobian(phi), so3.exp(phi) @ so3.left_jacobian(-phi))


@line(
    "so3.jacobian.interp_perturbation",
    kind="approximation",
    order=1,
    printed=(
        r"(\exp(\delta\phi)^\wedge \mathbf{C})^\alpha &\approx (\mathbf{1} + (\mathbf{A}(\alpha, \phi) "
        r"\delta\phi)^\wedge) \mathbf{C}^\alpha"
    ),
    claim="(exp(dphi^) C)^alpha ~ (1 + (A(alpha, phi) dphi)^) C^alpha",
    reading="exp(dphi)^ read as exp(dphi^); C^alpha = exp(alpha log C) on the branch continuous in C",
)
def _so3_interp_perturbation(rng: np.random.Generator) -> Errors:
    """(exp(dphi^) C)^alpha with C^alpha = exp(alpha log(C)) on the branch continuous from phi."""
    phi = _twists(rng).phi
    alpha, d = _alphas(rng, len(phi)), _unit(rng, len(phi))
    return _interp_perturbation(so3, _so3_log_near, phi, alpha, d)


@line(
    "so3.jacobian.interp",
    kind="definition",
    printed=(
        r"\mathbf{A}(\alpha, \phi) &= \alpha \mathbf{J}(\alpha\phi) \mathbf{J}(\phi)^{-1} = \sum_{n=0}^{\infty} "
        r"\frac{F_n(\alpha)}{n!} (\phi^\wedge)^n"
    ),
    claim="A(alpha, phi) = alpha J(alpha phi) J(phi)^-1 = sum F_n(alpha)/n! (phi^)^n",
    reading="F_n(alpha) = 1/(n+1) sum_m C(n+1, m) B_m alpha^(n+1-m), B_1 = -1/2 (Faulhaber)",
)
def _so3_interp_jacobian(rng: np.random.Generator) -> float:
    """A = alpha J(alpha phi) J(phi)^-1 = sum F_n(alpha)/n! (phi^)^n; so3.interp_jacobian agrees."""
    phi = _twists(rng).phi
    alpha = _alphas(rng, len(phi))
    definition = _s(alpha) * so3.left_jacobian(alpha[:, None] * phi) @ np.linalg.inv(so3.left_jacobian(phi))
    return max(
        _eq(series.interp_jacobian_series(alpha, so3.hat(phi), BERNOULLI_TERMS), definition),
        _eq(so3.interp_jacobian(alpha, phi), definition),
    )


@line(
    "so3.legend",
    kind="definition",
    printed=(
        r"\alpha, \beta \in \mathbb{R}, \mathbf{u}, \mathbf{v}, \phi, \delta\phi \in \mathbb{R}^3, \mathbf{W}, "
        r"\mathbf{A}, \mathbf{J} \in \mathbb{R}^{3 \times 3}, \mathbf{C} \in SO(3)"
    ),
    claim="the legend: C = exp(phi^) in SO(3), J and A are 3x3",
)
def _so3_legend(rng: np.random.Generator) -> float:
    """C in SO(3), J and A are 3x3 (the sheet's legend), for the sampled phi."""
    phi = _twists(rng).phi
    n = len(phi)
    c = so3.exp(phi)
    shapes = {so3.left_jacobian(phi).shape, so3.interp_jacobian(_alphas(rng, n), phi).shape, c.shape}
    if shapes != {(n, 3, 3)}:
        raise IllTyped(f"unexpected shapes {shapes}")
    return max(_eq(_t(c) @ c, _eye(n, 3)), _eq(np.linalg.det(c)[:, None], np.ones((n, 1))))
