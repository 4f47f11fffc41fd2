"""Sheet section "SE(3) Identities and Approximations: interpolation" (the last block, 2 records).

``curlyA(alpha, xi) = alpha curlyJ(alpha xi) curlyJ(xi)^-1`` (6x6) is the
interpolation Jacobian; ``T^alpha = exp(alpha log(T)^)`` with the logarithm
on the branch continuous from ``xi``.  ``F_n`` are Faulhaber's polynomials.
Checks run on the twist batches ``(n, 6)`` of ``_samples._twists`` and the
fractions ``alpha`` ``(n,)`` of ``_samples._alphas``.
"""

from __future__ import annotations

import numpy as np

from posegraph.lie import se3, series

from ._linalg import BERNOULLI_TERMS, _eq, _hat6, _interp_perturbation, _s, _se3_log_near
from ._order import Errors
from ._registry import SE3_INTERPOLATION, SheetSection
from ._samples import _alphas, _twists, _unit

__all__: list[str] = []  # the checks register themselves with the sheet's registry

line = SheetSection(SE3_INTERPOLATION).line


@line(
    "se3.interp.perturbation",
    kind="approximation",
    order=1,
    printed=(
        r"(\exp(\delta\boldsymbol{\xi}^\wedge) \mathbf{T})^\alpha &\approx (1 + (\mathcal{A}(\alpha, \boldsymbol{\xi}) "
        r"\delta\boldsymbol{\xi})^\wedge) \mathbf{T}^\alpha"
    ),
    claim="(exp(dxi^) T)^alpha ~ (1 + (curlyA(alpha, xi) dxi)^) T^alpha",
    reading="the plain 1 is the 4x4 identity; T^alpha = exp(alpha log T) on the branch continuous in T",
)
def _se3_interp_perturbation(rng: np.random.Generator) -> Errors:
    """(exp(dxi^) T)^alpha with T^alpha = exp(alpha log(T)) on the branch continuous from xi."""
    xi = _twists(rng).xi
    alpha, d = _alphas(rng, len(xi)), _unit(rng, len(xi), 6)
    return _interp_perturbation(se3, _se3_log_near, xi, alpha, d)


def _se3_interp_definition(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """xi (n, 6), alpha (n,) and the definition alpha curlyJ(alpha xi) curlyJ(xi)^-1 (n, 6, 6)."""
    xi = _twists(rng).xi
    alpha = _alphas(rng, len(xi))
    definition = _s(alpha) * se3.left_jacobian(alpha[:, None] * xi) @ np.linalg.inv(se3.left_jacobian(xi))
    return xi, alpha, definition


def _se3_interp_jacobian_printed(rng: np.random.Generator) -> float:
    """As printed: the series in the 4x4 wedge."""
    xi, alpha, definition = _se3_interp_definition(rng)
    return _eq(definition, series.interp_jacobian_series(alpha, _hat6(xi), BERNOULLI_TERMS))


@line(
    "se3.interp.jacobian",
    kind="definition",
    printed=(
        r"\mathcal{A}(\alpha, \boldsymbol{\xi}) &= \alpha \mathcal{J}(\alpha\boldsymbol{\xi}) "
        r"\mathcal{J}(\boldsymbol{\xi})^{-1} = \sum_{n=0}^{\infty} \frac{F_n(\alpha)}{n!} (\boldsymbol{\xi}^\wedge)^n"
    ),
    claim="curlyA(alpha, xi) = alpha curlyJ(alpha xi) curlyJ(xi)^-1 = sum F_n(alpha)/n! (xi^curly)^n",
    correction=(
        "curlyA(alpha, xi) = alpha curlyJ(alpha xi) curlyJ(xi)^-1 = sum F_n(alpha)/n! (xi^curly)^n  (the curly wedge)"
    ),
    why="the printed sum in the 4x4 wedge is a 4x4 matrix, curlyA is 6x6: ill-typed",
    printed_check=_se3_interp_jacobian_printed,
)
def _se3_interp_jacobian(rng: np.random.Generator) -> float:
    """Corrected: A = alpha J(alpha xi) J(xi)^-1 = sum F_n(alpha)/n! (xi^curly)^n; se3.interp_jacobian agrees."""
    xi, alpha, definition = _se3_interp_definition(rng)
    return max(
        _eq(series.interp_jacobian_series(alpha, se3.curlyhat(xi), BERNOULLI_TERMS), definition),
        _eq(se3.interp_jacobian(alpha, xi), definition),
    )
