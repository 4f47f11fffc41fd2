"""Sheet section "SE(3) Identities and Approximations: Lie Group" (the second SE(3) block, 28 records).

``xi = [rho, phi]`` (translation first), ``T = exp(xi^)`` 4x4 and ``curlyT =
Ad(T) = exp(xi^curly)`` 6x6; ``C``, ``J`` are the SO(3) rotation and Jacobian
of ``phi``.  Checks run on the twist batches ``(n, 6)`` of ``_samples._twists``.
"""

from __future__ import annotations

import numpy as np

from posegraph.lie import se3, series, so3
from posegraph.lie.rotations import homogeneous

from ._coefficients import _AD1, _AD2, _AD3, _AD4, _ONE_MINUS_COS_OVER2, _T_MINUS_SIN_OVER3
from ._linalg import (
    JACOBIAN_TERMS,
    ArrayMap,
    _about_0,
    _blocks,
    _curly_exp,
    _eq,
    _exp,
    _eye,
    _mm,
    _mv,
    _pow,
    _s,
    _t,
    _trace,
)
from ._order import Errors
from ._registry import SE3_GROUP, SheetSection
from ._samples import _points, _twists

__all__: list[str] = []  # the checks register themselves with the sheet's registry

line = SheetSection(SE3_GROUP).line


@line(
    "se3.group.twist",
    kind="definition",
    printed=r"\boldsymbol{\xi} &= \begin{bmatrix} \boldsymbol{\rho} \\ \phi \end{bmatrix}",
    claim="xi = [rho, phi], translation first",
)
def _se3_twist(rng: np.random.Generator) -> float:
    """xi = [rho, phi]: se3.hat puts rho in the translation column and phi^ in the rotation block."""
    s = _twists(rng)
    xh = se3.hat(s.xi)
    return max(_eq(xh[:, :3, 3], s.rho), _eq(so3.vee(xh[:, :3, :3]), s.phi), _eq(se3.vee(xh), s.xi))


@line(
    "se3.group.exp_series",
    kind="definition",
    printed=(
        r"\mathbf{T} &= \exp(\boldsymbol{\xi}^\wedge) \equiv \sum_{n=0}^{\infty} \frac{1}{n!} "
        r"(\boldsymbol{\xi}^\wedge)^n"
    ),
    claim="T = exp(xi^) = sum (xi^)^n / n!  (se3.exp against the series)",
)
def _se3_exp_series(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    return _eq(se3.exp(xi), _exp(se3.hat(xi)))


@line(
    "se3.group.exp_closed_form",
    printed=(
        r"&\equiv \mathbf{1} + \boldsymbol{\xi}^\wedge + \left(\frac{1-\cos\phi}{\phi^2}\right) "
        r"(\boldsymbol{\xi}^\wedge)^2 + \left(\frac{\phi-\sin\phi}{\phi^3}\right) (\boldsymbol{\xi}^\wedge)^3"
    ),
    claim="T = 1 + xi^ + (1 - cos phi)/phi^2 (xi^)^2 + (phi - sin phi)/phi^3 (xi^)^3",
)
def _se3_exp_closed_form(rng: np.random.Generator) -> float:
    s = _twists(rng)
    xh = se3.hat(s.xi)
    terms = (xh, _s(_ONE_MINUS_COS_OVER2(s.angle)) * _pow(xh, 2), _s(_T_MINUS_SIN_OVER3(s.angle)) * _pow(xh, 3))
    return _eq(_eye(len(s), 4) + sum(terms), _exp(xh), *terms)


@line(
    "se3.group.exp_approx",
    kind="approximation",
    order=1,
    printed=r"&\approx \mathbf{1} + \boldsymbol{\xi}^\wedge",
    claim="T ~ 1 + xi^",
)
def _se3_exp_approx(rng: np.random.Generator) -> Errors:
    return _about_0(_twists(rng).xi, se3.exp, lambda x: _eye(len(x), 4) + se3.hat(x))


@line(
    "se3.group.exp_blocks",
    printed=(
        r"\mathbf{T} &\equiv \begin{bmatrix} \mathbf{C} & \mathbf{J}\boldsymbol{\rho} \\ \mathbf{0}^T & 1 \end{bmatrix}"
    ),
    claim="T = [[C, J rho], [0^T, 1]]",
)
def _se3_exp_blocks(rng: np.random.Generator) -> float:
    """T = [[C, J rho], [0^T, 1]] with C, J from their series; se3.exp agrees."""
    s = _twists(rng)
    ph = so3.hat(s.phi)
    printed = homogeneous(_exp(ph), _mv(series.jacobian_series(ph, JACOBIAN_TERMS), s.rho))
    return max(_eq(_exp(se3.hat(s.xi)), printed), _eq(se3.exp(s.xi), printed))


_SE3_BASIS = se3.hat(np.eye(6))  # (6, 4, 4), e_k^


@line(
    "se3.group.ad",
    kind="definition",
    printed=r"\boldsymbol{\xi}^\lambda &\equiv \text{ad}(\boldsymbol{\xi}^\wedge)",
    claim="xi^curly = ad(xi^), the matrix of y -> ([xi^, y^])^v",
)
def _se3_ad(rng: np.random.Generator) -> float:
    """ad(xi^) as a 6x6 matrix, column k = ([xi^, e_k^])^v, equals the curly wedge."""
    xi = _twists(rng).xi
    xh = se3.hat(xi)[:, None]
    cols = se3.vee(xh @ _SE3_BASIS - _SE3_BASIS @ xh)  # (n, 6 columns, 6)
    return _eq(_t(cols), se3.curlyhat(xi))


@line(
    "se3.group.adjoint_series",
    kind="definition",
    printed=(
        r"\mathcal{T} &= \exp(\boldsymbol{\xi}^\lambda) \equiv \sum_{n=0}^{\infty} \frac{1}{n!} "
        r"(\boldsymbol{\xi}^\lambda)^n"
    ),
    claim="curlyT = exp(xi^curly) = sum (xi^curly)^n / n!  (se3.adjoint(se3.exp) against the series)",
)
def _se3_adjoint_series(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    return _eq(_curly_exp(xi), _exp(se3.curlyhat(xi)))


@line(
    "se3.group.adjoint_closed_form",
    printed=(
        r"&\equiv \mathbf{1} + \left(\frac{3\sin\phi-\phi\cos\phi}{2\phi}\right) \boldsymbol{\xi}^\lambda + "
        r"\left(\frac{4-\phi\sin\phi-4\cos\phi}{2\phi^2}\right) (\boldsymbol{\xi}^\lambda)^2"
        "\n"
        r"&\quad + \left(\frac{\sin\phi-\phi\cos\phi}{2\phi^3}\right) (\boldsymbol{\xi}^\lambda)^3 + "
        r"\left(\frac{2-\phi\sin\phi-2\cos\phi}{2\phi^4}\right) (\boldsymbol{\xi}^\lambda)^4"
    ),
    claim=(
        "curlyT = 1 + (3 sin phi - phi cos phi)/(2 phi) xi^curly + (4 - phi sin phi - 4 cos phi)/(2 phi^2) (xi^curly)^2"
        " + (sin phi - phi cos phi)/(2 phi^3) (xi^curly)^3 + (2 - phi sin phi - 2 cos phi)/(2 phi^4) (xi^curly)^4"
    ),
)
def _se3_adjoint_closed_form(rng: np.random.Generator) -> float:
    s = _twists(rng)
    xc = se3.curlyhat(s.xi)
    coeffs = (_AD1, _AD2, _AD3, _AD4)
    terms = tuple(_s(f(s.angle)) * _pow(xc, k + 1) for k, f in enumerate(coeffs))
    return _eq(_eye(len(s), 6) + sum(terms), _exp(xc), *terms)


@line(
    "se3.group.adjoint_approx",
    kind="approximation",
    order=1,
    printed=r"&\approx \mathbf{1} + \boldsymbol{\xi}^\lambda",
    claim="curlyT ~ 1 + xi^curly",
)
def _se3_adjoint_approx(rng: np.random.Generator) -> Errors:
    return _about_0(_twists(rng).xi, _curly_exp, lambda x: _eye(len(x), 6) + se3.curlyhat(x))


@line(
    "se3.group.adjoint_blocks",
    printed=(
        r"\mathcal{T} &= \text{Ad}(\mathbf{T}) \equiv \begin{bmatrix} \mathbf{C} & "
        r"(\mathbf{J}\boldsymbol{\rho})^\wedge \mathbf{C} \\ \mathbf{0} & \mathbf{C} \end{bmatrix}"
    ),
    claim="curlyT = Ad(T) = [[C, (J rho)^ C], [0, C]]",
)
def _se3_adjoint_blocks(rng: np.random.Generator) -> float:
    """curlyT = Ad(T) = [[C, (J rho)^ C], [0, C]] with C, J from their series; se3.adjoint agrees."""
    s = _twists(rng)
    ph = so3.hat(s.phi)
    c, r = _exp(ph), _mv(series.jacobian_series(ph, JACOBIAN_TERMS), s.rho)
    printed = _blocks(c, so3.hat(r) @ c, np.zeros_like(c), c)
    return max(_eq(_exp(se3.curlyhat(s.xi)), printed), _eq(_curly_exp(s.xi), printed))


_TRACE_DET = r"\text{tr}(\mathbf{T}) &\equiv 2\cos\phi + 2, \quad \det(\mathbf{T}) \equiv 1"


@line("se3.group.trace", printed=_TRACE_DET, claim="tr(T) = 2 cos(phi) + 2")
def _se3_trace(rng: np.random.Generator) -> float:
    s = _twists(rng)
    return _eq(_trace(se3.exp(s.xi))[:, None], (2.0 * np.cos(s.angle) + 2.0)[:, None])


@line("se3.group.det", printed=_TRACE_DET, claim="det(T) = 1")
def _se3_det(rng: np.random.Generator) -> float:
    t = se3.exp(_twists(rng).xi)
    return _eq(np.linalg.det(t)[:, None], np.ones((len(t), 1)))


@line(
    "se3.group.adjoint_product",
    printed=r"\text{Ad}(\mathbf{T}_1 \mathbf{T}_2) &= \text{Ad}(\mathbf{T}_1) \text{Ad}(\mathbf{T}_2)",
    claim="Ad(T1 T2) = Ad(T1) Ad(T2)",
)
def _se3_adjoint_product(rng: np.random.Generator) -> float:
    t1 = se3.exp(_twists(rng).xi)
    t2 = se3.exp(_twists(rng).xi)[rng.permutation(len(t1))]
    return _eq(se3.adjoint(t1 @ t2), se3.adjoint(t1) @ se3.adjoint(t2))


_INVERSE = (
    r"\mathbf{T}^{-1} &\equiv \exp(-\boldsymbol{\xi}^\wedge) \equiv \sum_{n=0}^{\infty} \frac{1}{n!} "
    r"(-\boldsymbol{\xi}^\wedge)^n \approx \mathbf{1} - \boldsymbol{\xi}^\wedge"
)


@line("se3.group.inverse_series", printed=_INVERSE, claim="T^-1 = exp(-xi^) = sum (-xi^)^n / n!")
def _se3_inverse_series(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    inv = np.linalg.inv(se3.exp(xi))
    return max(_eq(inv, se3.exp(-xi)), _eq(inv, _exp(-se3.hat(xi))))


@line("se3.group.inverse_approx", kind="approximation", order=1, printed=_INVERSE, claim="T^-1 ~ 1 - xi^")
def _se3_inverse_approx(rng: np.random.Generator) -> Errors:
    return _about_0(_twists(rng).xi, lambda x: np.linalg.inv(se3.exp(x)), lambda x: _eye(len(x), 4) - se3.hat(x))


@line(
    "se3.group.inverse_blocks",
    printed=(
        r"\mathbf{T}^{-1} &\equiv \begin{bmatrix} \mathbf{C}^T & -\mathbf{C}^T \mathbf{r} \\ \mathbf{0}^T & 1 "
        r"\end{bmatrix}"
    ),
    claim="T^-1 = [[C^T, -C^T r], [0^T, 1]], r = J rho the translation of T",
    reading="r is the translation of T (r = J rho)",
)
def _se3_inverse_blocks(rng: np.random.Generator) -> float:
    """T^-1 = [[C^T, -C^T r], [0^T, 1]], r the translation of T; se3.inverse agrees."""
    t = se3.exp(_twists(rng).xi)
    ct = _t(t[:, :3, :3])
    printed = homogeneous(ct, -_mv(ct, t[:, :3, 3]))
    inv = np.linalg.inv(t)
    return max(_eq(inv, printed), _eq(se3.inverse(t), printed))


_ADJOINT_INVERSE = (
    r"\mathcal{T}^{-1} &\equiv \exp(-\boldsymbol{\xi}^\lambda) \equiv \sum_{n=0}^{\infty} \frac{1}{n!} "
    r"(-\boldsymbol{\xi}^\lambda)^n \approx \mathbf{1} - \boldsymbol{\xi}^\lambda"
)


@line(
    "se3.group.adjoint_inverse_series",
    printed=_ADJOINT_INVERSE,
    claim="curlyT^-1 = exp(-xi^curly) = sum (-xi^curly)^n / n!",
)
def _se3_adjoint_inverse_series(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    inv = np.linalg.inv(_curly_exp(xi))
    return max(_eq(inv, _exp(-se3.curlyhat(xi))), _eq(inv, _curly_exp(-xi)))


@line(
    "se3.group.adjoint_inverse_approx",
    kind="approximation",
    order=1,
    printed=_ADJOINT_INVERSE,
    claim="curlyT^-1 ~ 1 - xi^curly",
)
def _se3_adjoint_inverse_approx(rng: np.random.Generator) -> Errors:
    return _about_0(
        _twists(rng).xi, lambda x: np.linalg.inv(_curly_exp(x)), lambda x: _eye(len(x), 6) - se3.curlyhat(x)
    )


@line(
    "se3.group.adjoint_inverse_blocks",
    printed=(
        r"\mathcal{T}^{-1} &\equiv \begin{bmatrix} \mathbf{C}^T & -\mathbf{C}^T (\mathbf{J}\boldsymbol{\rho})^\wedge "
        r"\\ \mathbf{0} & \mathbf{C}^T \end{bmatrix}"
    ),
    claim="curlyT^-1 = [[C^T, -C^T (J rho)^], [0, C^T]]",
)
def _se3_adjoint_inverse_blocks(rng: np.random.Generator) -> float:
    s = _twists(rng)
    c = so3.exp(s.phi)
    ct = _t(c)
    jr = so3.hat(_mv(so3.left_jacobian(s.phi), s.rho))
    printed = _blocks(ct, -ct @ jr, np.zeros_like(c), ct)
    return _eq(np.linalg.inv(_curly_exp(s.xi)), printed)


@line(
    "se3.group.adjoint_fixes_twist",
    printed=r"\mathcal{T}\boldsymbol{\xi} &\equiv \boldsymbol{\xi}",
    claim="curlyT xi = xi",
)
def _se3_adjoint_fixed(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    return _eq(_mv(_curly_exp(xi), xi), xi)


_COMMUTE = (
    r"\mathbf{T}\boldsymbol{\xi}^\wedge &\equiv \boldsymbol{\xi}^\wedge \mathbf{T}, \quad "
    r"\mathcal{T}\boldsymbol{\xi}^\lambda \equiv \boldsymbol{\xi}^\lambda \mathcal{T}"
)


@line("se3.group.hat_commute", printed=_COMMUTE, claim="T xi^ = xi^ T")
def _se3_hat_commute(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    t, xh = se3.exp(xi), se3.hat(xi)
    return _eq(t @ xh, xh @ t)


@line("se3.group.curlyhat_commute", printed=_COMMUTE, claim="curlyT xi^curly = xi^curly curlyT")
def _se3_curlyhat_commute(rng: np.random.Generator) -> float:
    xi = _twists(rng).xi
    ad, xc = _curly_exp(xi), se3.curlyhat(xi)
    return _eq(ad @ xc, xc @ ad)


def _conjugated(rng: np.random.Generator, curly: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """((curlyT x)^, T, x^), or with ``curly`` ((curlyT x)^curly, curlyT, x^curly), sample by sample.

    T = exp(xi^) and an independent twist x (rotation part at most pi, as the exp series needs no more).
    """
    t = se3.exp(_twists(rng).xi)
    x = _twists(rng).xi[rng.permutation(len(t))]
    ad = se3.adjoint(t)
    m, wedge = (ad, se3.curlyhat) if curly else (t, se3.hat)
    return wedge(_mv(ad, x)), m, wedge(x)


_CONJUGATE = (
    r"(\mathcal{T}\mathbf{x})^\wedge &\equiv \mathbf{T}\mathbf{x}^\wedge \mathbf{T}^{-1}, \quad "
    r"(\mathcal{T}\mathbf{x})^\lambda \equiv \mathcal{T}\mathbf{x}^\lambda \mathcal{T}^{-1}"
)


@line("se3.group.hat_conjugate", printed=_CONJUGATE, claim="(curlyT x)^ = T x^ T^-1")
def _se3_hat_conjugate(rng: np.random.Generator) -> float:
    lhs, t, xh = _conjugated(rng, curly=False)
    return _eq(lhs, t @ xh @ np.linalg.inv(t))


@line("se3.group.curlyhat_conjugate", printed=_CONJUGATE, claim="(curlyT x)^curly = curlyT x^curly curlyT^-1")
def _se3_curlyhat_conjugate(rng: np.random.Generator) -> float:
    lhs, ad, xc = _conjugated(rng, curly=True)
    return _eq(lhs, ad @ xc @ np.linalg.inv(ad))


@line(
    "se3.group.exp_conjugate",
    printed=r"\exp((\mathcal{T}\mathbf{x})^\wedge) &\equiv \mathbf{T} \exp(\mathbf{x}^\wedge) \mathbf{T}^{-1}",
    claim="exp((curlyT x)^) = T exp(x^) T^-1",
)
def _se3_exp_conjugate(rng: np.random.Generator) -> float:
    lhs, t, xh = _conjugated(rng, curly=False)
    return _eq(_exp(lhs), t @ _exp(xh) @ np.linalg.inv(t))


@line(
    "se3.group.adjoint_exp_conjugate",
    printed=r"\exp((\mathcal{T}\mathbf{x})^\lambda) &\equiv \mathcal{T} \exp(\mathbf{x}^\lambda) \mathcal{T}^{-1}",
    claim="exp((curlyT x)^curly) = curlyT exp(x^curly) curlyT^-1",
)
def _se3_adjoint_conjugate(rng: np.random.Generator) -> float:
    lhs, ad, xc = _conjugated(rng, curly=True)
    return _eq(_exp(lhs), ad @ _exp(xc) @ np.linalg.inv(ad))


@line(
    "se3.group.odot_transform",
    printed=r"(\mathbf{T}\mathbf{p})^\odot &\equiv \mathbf{T}\mathbf{p}^\odot \mathcal{T}^{-1}",
    claim="(T p)^odot = T p^odot curlyT^-1",
)
def _se3_odot_transform(rng: np.random.Generator) -> float:
    t = se3.exp(_twists(rng).xi)
    p = _points(rng, len(t))
    return _eq(se3.odot(_mv(t, p)), t @ se3.odot(p) @ np.linalg.inv(se3.adjoint(t)))


def _gram_sides(rng: np.random.Generator, second: ArrayMap) -> float:
    """The residual of (Tp)^odotT second(Tp) = curlyT^-T p^odotT second(p) curlyT^-1 (shape-strict)."""
    t = se3.exp(_twists(rng).xi)
    p = _points(rng, len(t))
    adi = np.linalg.inv(se3.adjoint(t))
    tp = _mv(t, p)
    lhs = _mm(_t(se3.odot(tp)), second(tp))
    rhs = _mm(_mm(_mm(_t(adi), _t(se3.odot(p))), second(p)), adi)
    return _eq(lhs, rhs)


def _se3_odot_gram_printed(rng: np.random.Generator) -> float:
    """As printed, \\circ read as the double circle (as on the definition line): 6x4 times 6x4."""
    return _gram_sides(rng, se3.circledcirc)


@line(
    "se3.group.odot_gram",
    printed=(
        r"(\mathbf{T}\mathbf{p})^{\odot T} (\mathbf{T}\mathbf{p})^\circ &\equiv \mathcal{T}^{-T} \mathbf{p}^{\odot T} "
        r"\mathbf{p}^\circ \mathcal{T}^{-1}"
    ),
    claim="(T p)^odotT (T p)^odot = curlyT^-T p^odotT p^odot curlyT^-1",
    correction="(T p)^odotT (T p)^odot = curlyT^-T p^odotT p^odot curlyT^-1  (odot in both places)",
    why=(
        "with \\circ the double circle, as on the definition line, (Tp)^odotT is 6x4 and (Tp)^circledcirc "
        "is 6x4: the product is undefined; with odot it holds, since the zero bottom row of p^odot "
        "makes T^T T drop out"
    ),
    printed_check=_se3_odot_gram_printed,
    reading="the sheet's \\circ, the double circle elsewhere, must be odot here",
)
def _se3_odot_gram(rng: np.random.Generator) -> float:
    """Corrected: (Tp)^odotT (Tp)^odot = curlyT^-T p^odotT p^odot curlyT^-1."""
    return _gram_sides(rng, se3.odot)
