"""Sheet section "SE(3) Identities and Approximations: (left) Jacobian" (the third SE(3) block, 14 records).

``curlyJ(xi) = int_0^1 curlyT^alpha d alpha`` (6x6) is the left Jacobian of
SE(3), ``curlyJ = [[J, Q], [0, J]]``; ``xi = [rho, phi]``, ``xi^curly`` the
curly wedge (printed ``^\\lambda``).  Six of the printed lines use the 4x4
wedge where the 6x6 curly one is meant; their records carry the correction.
Checks run on the twist batches ``(n, 6)`` of ``_samples._twists``.
"""

from __future__ import annotations

import numpy as np

from posegraph.lie import se3, series, so3

from ._coefficients import _JAC4, _JAC_COEFFS, _Q3, _T_MINUS_SIN_OVER3
from ._linalg import (
    BERNOULLI_TERMS,
    JACOBIAN_TERMS,
    Q_TERMS,
    ArrayMap,
    _about_0,
    _blocks,
    _curly_exp,
    _eq,
    _errors_eq,
    _exp,
    _eye,
    _hat6,
    _integral01,
    _mv,
    _pow,
    _s,
)
from ._order import Errors
from ._registry import SE3_JACOBIAN, SheetSection
from ._samples import _Twists, _twists, _unit

__all__: list[str] = []  # the checks register themselves with the sheet's registry

line = SheetSection(SE3_JACOBIAN).line


def _se3_jacobian_definition_printed(rng: np.random.Generator) -> float:
    """As printed: int curlyT^alpha (6x6) = sum (xi^)^n/(n+1)! with the 4x4 wedge."""
    xi = _twists(rng).xi
    integral = _integral01(lambda a: _exp(a * se3.curlyhat(xi)))
    return _eq(integral, series.jacobian_series(_hat6(xi), JACOBIAN_TERMS))


@line(
    "se3.jacobian.definition",
    kind="definition",
    printed=(
        r"\mathcal{J} &= \int_0^1 \mathcal{T}^\alpha d\alpha \equiv \sum_{n=0}^{\infty} \frac{1}{(n+1)!} "
        r"(\boldsymbol{\xi}^\wedge)^n"
    ),
    claim="curlyJ = int_0^1 curlyT^alpha d alpha = sum (xi^curly)^n / (n+1)!",
    correction="curlyJ = int_0^1 curlyT^alpha d alpha = sum (xi^curly)^n / (n+1)!  (the curly wedge)",
    why=(
        "the printed sum uses the 4x4 wedge and is a 4x4 matrix (it is int_0^1 T^alpha d alpha), "
        "not the 6x6 curlyJ: ill-typed"
    ),
    printed_check=_se3_jacobian_definition_printed,
)
def _se3_jacobian_definition(rng: np.random.Generator) -> float:
    """Corrected: curlyJ = int_0^1 curlyT^alpha d alpha = sum (xi^curly)^n/(n+1)!; se3.left_jacobian agrees."""
    xi = _twists(rng).xi
    xc = se3.curlyhat(xi)
    integral = _integral01(lambda a: _exp(a * xc))
    ref = series.jacobian_series(xc, JACOBIAN_TERMS)
    return max(_eq(integral, ref), _eq(se3.left_jacobian(xi), ref))


def _jacobian_polynomial(s: _Twists, m: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """1 + sum_k c_k(phi) m^k with the printed coefficients c_1..c_4, and its terms; m (n, k, k)."""
    terms = tuple(_s(f(s.angle)) * _pow(m, k + 1) for k, f in enumerate(_JAC_COEFFS))
    return _eye(len(s), m.shape[-1]) + sum(terms), terms


def _jacobian_polynomial_residual(rng: np.random.Generator, wedge: ArrayMap) -> float:
    """The printed polynomial in wedge(xi) against sum wedge(xi)^n/(n+1)!."""
    s = _twists(rng)
    m = wedge(s.xi)
    value, terms = _jacobian_polynomial(s, m)
    return _eq(value, series.jacobian_series(m, JACOBIAN_TERMS), *terms)


def _se3_jacobian_closed_form_printed(rng: np.random.Generator) -> float:
    """As printed, read in 4x4 throughout: the printed polynomial in xi^ against sum (xi^)^n/(n+1)! (4x4).

    (Read literally, with curlyJ 6x6 on the left, the line is ill-typed.)
    """
    return _jacobian_polynomial_residual(rng, se3.hat)


@line(
    "se3.jacobian.closed_form",
    printed=(
        r"&= \mathbf{1} + \left(\frac{4-\phi\sin\phi-4\cos\phi}{2\phi^2}\right) \boldsymbol{\xi}^\wedge + "
        r"\left(\frac{4\phi-5\sin\phi+\phi\cos\phi}{2\phi^3}\right) (\boldsymbol{\xi}^\wedge)^2"
        "\n"
        r"&\quad + \left(\frac{2-\phi\sin\phi-2\cos\phi}{2\phi^4}\right) (\boldsymbol{\xi}^\wedge)^3 + "
        r"\left(\frac{2\phi-3\sin\phi+\phi\cos\phi}{2\phi^5}\right) (\boldsymbol{\xi}^\wedge)^4"
    ),
    claim="curlyJ = 1 + c1 xi^curly + c2 (xi^curly)^2 + c3 (xi^curly)^3 + c4 (xi^curly)^4 with the printed c1..c4",
    correction=(
        "curlyJ = 1 + (4 - phi sin phi - 4 cos phi)/(2 phi^2) xi^curly"
        " + (4 phi - 5 sin phi + phi cos phi)/(2 phi^3) (xi^curly)^2"
        " + (2 - phi sin phi - 2 cos phi)/(2 phi^4) (xi^curly)^3"
        " + (2 phi - 3 sin phi + phi cos phi)/(2 phi^5) (xi^curly)^4  (printed coefficients, curly wedge)"
    ),
    why=(
        "with the 4x4 wedge the right side is 4x4 (ill-typed against curlyJ), and even as a 4x4 statement "
        "about int T^alpha = sum (xi^)^n/(n+1)! it is false; that 4x4 sum is 1 + xi^/2 + "
        "(phi - sin phi)/phi^3 (xi^)^2 + (phi^2 + 2 cos phi - 2)/(2 phi^4) (xi^)^3"
    ),
    printed_check=_se3_jacobian_closed_form_printed,
)
def _se3_jacobian_closed_form(rng: np.random.Generator) -> float:
    """Corrected: the printed coefficients with the curly wedge xi^curly."""
    return _jacobian_polynomial_residual(rng, se3.curlyhat)


def _se3_jacobian_approx_printed(rng: np.random.Generator) -> float:
    """As printed: curlyJ (6x6) ~ 1 + xi^/2 (4x4)."""
    xi = _twists(rng).xi
    return _eq(se3.left_jacobian(1e-3 * xi), _eye(len(xi), 4) + 0.5 * _hat6(1e-3 * xi))


@line(
    "se3.jacobian.approx",
    kind="approximation",
    order=1,
    printed=r"&\approx \mathbf{1} + \frac{1}{2}\boldsymbol{\xi}^\wedge",
    claim="curlyJ ~ 1 + xi^curly / 2",
    correction="curlyJ ~ 1 + xi^curly / 2",
    why="1 + xi^/2 is 4x4 and curlyJ is 6x6: ill-typed",
    printed_check=_se3_jacobian_approx_printed,
)
def _se3_jacobian_approx(rng: np.random.Generator) -> Errors:
    """Corrected: curlyJ ~ 1 + xi^curly / 2."""
    return _about_0(_twists(rng).xi, se3.left_jacobian, lambda x: _eye(len(x), 6) + 0.5 * se3.curlyhat(x))


@line(
    "se3.jacobian.blocks",
    printed=r"\mathcal{J} &\equiv \begin{bmatrix} \mathbf{J} & \mathbf{Q} \\ \mathbf{0} & \mathbf{J} \end{bmatrix}",
    claim="curlyJ = [[J, Q], [0, J]]",
)
def _se3_jacobian_blocks(rng: np.random.Generator) -> float:
    """curlyJ = [[J, Q], [0, J]] with J, Q from their series; se3.left_jacobian agrees."""
    s = _twists(rng)
    j = series.jacobian_series(so3.hat(s.phi), JACOBIAN_TERMS)
    printed = _blocks(j, series.q_series(s.xi, Q_TERMS), np.zeros_like(j), j)
    return max(
        _eq(series.jacobian_series(se3.curlyhat(s.xi), JACOBIAN_TERMS), printed), _eq(se3.left_jacobian(s.xi), printed)
    )


_INVERSE = (
    r"\mathcal{J}^{-1} &\equiv \sum_{n=0}^{\infty} \frac{B_n}{n!} (\boldsymbol{\xi}^\wedge)^n \approx \mathbf{1} - "
    r"\frac{1}{2}\boldsymbol{\xi}^\wedge"
)


def _curly_jacobian_inv(xi: np.ndarray) -> np.ndarray:
    """curlyJ^-1 (n, 6, 6), the inverse of the series sum (xi^curly)^n/(n+1)!."""
    return np.linalg.inv(series.jacobian_series(se3.curlyhat(xi), JACOBIAN_TERMS))


def _se3_jacobian_inv_series_printed(rng: np.random.Generator) -> float:
    """As printed: curlyJ^-1 (6x6) = sum B_n/n! (xi^)^n (4x4)."""
    xi = _twists(rng).xi
    return _eq(_curly_jacobian_inv(xi), series.jacobian_inv_series(_hat6(xi), BERNOULLI_TERMS))


@line(
    "se3.jacobian.inverse_series",
    printed=_INVERSE,
    claim="curlyJ^-1 = sum B_n / n! (xi^curly)^n",
    correction="curlyJ^-1 = sum B_n / n! (xi^curly)^n  (the curly wedge; |phi| < 2 pi)",
    why="the printed sum in the 4x4 wedge is 4x4 (the inverse of int T^alpha), not the 6x6 curlyJ^-1: ill-typed",
    printed_check=_se3_jacobian_inv_series_printed,
)
def _se3_jacobian_inv_series(rng: np.random.Generator) -> float:
    """Corrected: curlyJ^-1 = sum B_n/n! (xi^curly)^n; se3.left_jacobian_inv agrees."""
    xi = _twists(rng).xi
    inv = _curly_jacobian_inv(xi)
    xc = se3.curlyhat(xi)
    return max(_eq(series.jacobian_inv_series(xc, BERNOULLI_TERMS), inv), _eq(se3.left_jacobian_inv(xi), inv))


def _se3_jacobian_inv_approx_printed(rng: np.random.Generator) -> float:
    """As printed: curlyJ^-1 (6x6) ~ 1 - xi^/2 (4x4)."""
    xi = _twists(rng).xi
    return _eq(se3.left_jacobian_inv(1e-3 * xi), _eye(len(xi), 4) - 0.5 * _hat6(1e-3 * xi))


@line(
    "se3.jacobian.inverse_approx",
    kind="approximation",
    order=1,
    printed=_INVERSE,
    claim="curlyJ^-1 ~ 1 - xi^curly / 2",
    correction="curlyJ^-1 ~ 1 - xi^curly / 2",
    why="1 - xi^/2 is 4x4 and curlyJ^-1 is 6x6: ill-typed",
    printed_check=_se3_jacobian_inv_approx_printed,
)
def _se3_jacobian_inv_approx(rng: np.random.Generator) -> Errors:
    """Corrected: curlyJ^-1 ~ 1 - xi^curly / 2."""
    return _about_0(_twists(rng).xi, se3.left_jacobian_inv, lambda x: _eye(len(x), 6) - 0.5 * se3.curlyhat(x))


@line(
    "se3.jacobian.inverse_blocks",
    printed=(
        r"\mathcal{J}^{-1} &\equiv \begin{bmatrix} \mathbf{J}^{-1} & -\mathbf{J}^{-1}\mathbf{Q}\mathbf{J}^{-1} \\ "
        r"\mathbf{0} & \mathbf{J}^{-1} \end{bmatrix}"
    ),
    claim="curlyJ^-1 = [[J^-1, -J^-1 Q J^-1], [0, J^-1]]",
)
def _se3_jacobian_inv_blocks(rng: np.random.Generator) -> float:
    s = _twists(rng)
    ji = np.linalg.inv(series.jacobian_series(so3.hat(s.phi), JACOBIAN_TERMS))
    q = series.q_series(s.xi, Q_TERMS)
    printed = _blocks(ji, -ji @ q @ ji, np.zeros_like(ji), ji)
    return _eq(_curly_jacobian_inv(s.xi), printed)


@line(
    "se3.jacobian.q_series",
    kind="definition",
    printed=(
        r"\mathbf{Q} &= \sum_{n=0}^{\infty} \sum_{m=0}^{\infty} \frac{1}{(n+m+2)!} (\phi^\wedge)^n "
        r"\boldsymbol{\rho}^\wedge (\phi^\wedge)^m"
    ),
    claim="Q = sum_n sum_m (phi^)^n rho^ (phi^)^m / (n+m+2)!, the upper-right block of curlyJ",
)
def _se3_q_series(rng: np.random.Generator) -> float:
    """Q, the double series, is the upper-right block of sum (xi^curly)^n/(n+1)!; se3.q_matrix agrees."""
    xi = _twists(rng).xi
    q = series.q_series(xi, Q_TERMS)
    block = series.jacobian_series(se3.curlyhat(xi), JACOBIAN_TERMS)[:, :3, 3:]
    return max(_eq(q, block), _eq(se3.q_matrix(xi), q))


@line(
    "se3.jacobian.q_closed_form",
    printed=(
        r"&= \frac{1}{2}\boldsymbol{\rho}^\wedge + \left(\frac{\phi-\sin\phi}{\phi^3}\right) (\phi^\wedge "
        r"\boldsymbol{\rho}^\wedge + \boldsymbol{\rho}^\wedge \phi^\wedge + \phi^\wedge \boldsymbol{\rho}^\wedge "
        r"\phi^\wedge)"
        "\n"
        r"&\quad + \left(\frac{\phi^2+2\cos\phi-2}{2\phi^4}\right) (\phi^\wedge \phi^\wedge \boldsymbol{\rho}^\wedge + "
        r"\boldsymbol{\rho}^\wedge \phi^\wedge \phi^\wedge - 3\phi^\wedge \boldsymbol{\rho}^\wedge \phi^\wedge)"
        "\n"
        r"&\quad + \left(\frac{2\phi-3\sin\phi+\phi\cos\phi}{2\phi^5}\right) (\phi^\wedge \boldsymbol{\rho}^\wedge "
        r"\phi^\wedge \phi^\wedge + \phi^\wedge \phi^\wedge \boldsymbol{\rho}^\wedge \phi^\wedge)"
    ),
    claim=(
        "Q = rho^/2 + (phi - sin phi)/phi^3 (P R + R P + P R P)"
        " + (phi^2 + 2 cos phi - 2)/(2 phi^4) (P P R + R P P - 3 P R P)"
        " + (2 phi - 3 sin phi + phi cos phi)/(2 phi^5) (P R P P + P P R P), P = phi^, R = rho^"
    ),
)
def _se3_q_closed_form(rng: np.random.Generator) -> float:
    s = _twists(rng)
    p, r = so3.hat(s.phi), so3.hat(s.rho)
    pr, rp = p @ r, r @ p
    prp = pr @ p
    terms = (
        0.5 * r,
        _s(_T_MINUS_SIN_OVER3(s.angle)) * (pr + rp + prp),
        _s(_Q3(s.angle)) * (p @ pr + rp @ p - 3.0 * prp),
        _s(_JAC4(s.angle)) * (prp @ p + p @ prp),
    )
    return _eq(sum(terms), series.q_series(s.xi, Q_TERMS), *terms)


def _perturbation(rng: np.random.Generator, exp: ArrayMap) -> Errors:
    """Residuals of exp(xi + h d) ~ exp(curlyJ h d) exp(xi) at size h, for exp = T or curlyT of a twist."""
    xi = _twists(rng).xi
    d = _unit(rng, len(xi), 6)
    e, j = exp(xi), se3.left_jacobian(xi)
    return lambda h: _errors_eq(exp(xi + h * d), exp(_mv(j, h * d)) @ e)


@line(
    "se3.jacobian.perturbation",
    kind="approximation",
    order=1,
    printed=(
        r"\exp((\boldsymbol{\xi} + \delta\boldsymbol{\xi})^\wedge) &\approx "
        r"\exp((\mathcal{J}\delta\boldsymbol{\xi})^\wedge) \exp(\boldsymbol{\xi}^\wedge)"
    ),
    claim="exp((xi + dxi)^) ~ exp((curlyJ dxi)^) exp(xi^)",
)
def _se3_perturbation(rng: np.random.Generator) -> Errors:
    return _perturbation(rng, se3.exp)


@line(
    "se3.jacobian.perturbation_adjoint",
    kind="approximation",
    order=1,
    printed=(
        r"\exp((\boldsymbol{\xi} + \delta\boldsymbol{\xi})^\lambda) &\approx "
        r"\exp((\mathcal{J}\delta\boldsymbol{\xi})^\lambda) \exp(\boldsymbol{\xi}^\lambda)"
    ),
    claim="exp((xi + dxi)^curly) ~ exp((curlyJ dxi)^curly) exp(xi^curly)",
)
def _se3_perturbation_adjoint(rng: np.random.Generator) -> Errors:
    return _perturbation(rng, _curly_exp)


@line(
    "se3.jacobian.exp_relation",
    printed=r"\mathcal{T} &\equiv \mathbf{1} + \boldsymbol{\xi}^\lambda \mathcal{J}",
    claim="curlyT = 1 + xi^curly curlyJ",
)
def _se3_exp_relation(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    term = se3.curlyhat(xi) @ se3.left_jacobian(xi)
    return _eq(_curly_exp(xi), _eye(len(xi), 6) + term, term)


@line(
    "se3.jacobian.commute",
    printed=r"\mathcal{J}\boldsymbol{\xi}^\lambda &\equiv \boldsymbol{\xi}^\lambda \mathcal{J}",
    claim="curlyJ xi^curly = xi^curly curlyJ",
)
def _se3_jacobian_commute(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    j, xc = se3.left_jacobian(xi), se3.curlyhat(xi)
    return _eq(j @ xc, xc @ j)


@line(
    "se3.jacobian.left_right",
    printed=r"\mathcal{J}(\boldsymbol{\xi}) &\equiv \mathcal{T}\mathcal{J}(-\boldsymbol{\xi})",
    claim="curlyJ(xi) = curlyT curlyJ(-xi)",
)
def _se3_left_right(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    return _eq(se3.left_jacobian(xi), _curly_exp(xi) @ se3.left_jacobian(-xi))
