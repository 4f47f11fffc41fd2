"""Sheet section "SO(3) Identities and Approximations: Lie Group" (the second block, 16 records).

``C = exp(phi^)`` with the rotation vector ``phi = phi a`` (angle ``phi =
|phi|``, unit axis ``a``; the OCR lost the bold that tells the two apart).
Checks run on the twist batches of ``_samples._twists`` (their rotation part,
``(n, 3)``); rotations are ``(n, 3, 3)``.
"""

from __future__ import annotations

import numpy as np

from posegraph.lie import so3

from ._coefficients import _ONE_MINUS_COS
from ._linalg import _about_0, _eq, _exp, _eye, _mv, _outer, _s, _t, _trace
from ._order import Errors
from ._registry import SO3_GROUP, SheetSection
from ._samples import _directions, _pairs3, _Twists, _twists

__all__: list[str] = []  # the checks register themselves with the sheet's registry

line = SheetSection(SO3_GROUP).line


@line(
    "so3.group.exp_series",
    kind="definition",
    printed=r"\mathbf{C} &= \exp(\phi^\wedge) \equiv \sum_{n=0}^{\infty} \frac{1}{n!} (\phi^\wedge)^n",
    claim="C = exp(phi^) = sum (phi^)^n / n!  (so3.exp against the series)",
)
def _so3_exp_series(rng: np.random.Generator) -> float:
    s = _twists(rng)
    return _eq(so3.exp(s.phi), _exp(so3.hat(s.phi)))


def _so3_exp_closed(angle: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The printed closed form cos(phi) 1 + (1 - cos phi) a a^T + sin(phi) a^ (n, 3, 3)."""
    n = len(angle)
    identity = _s(np.cos(angle)) * _eye(n, 3)
    return identity + _s(_ONE_MINUS_COS(angle)) * _outer(axis, axis) + _s(np.sin(angle)) * so3.hat(axis)


@line(
    "so3.group.exp_closed_form",
    printed=r"&\equiv \cos \phi \mathbf{1} + (1 - \cos \phi) \mathbf{a}\mathbf{a}^T + \sin \phi \mathbf{a}^\wedge",
    claim="C = cos(phi) 1 + (1 - cos phi) a a^T + sin(phi) a^, phi = |phi|, a the unit axis",
    reading="phi is the angle |phi| (the OCR lost the bold on the vector phi)",
)
def _so3_exp_closed_form(rng: np.random.Generator) -> float:
    s = _twists(rng)
    ref = _exp(so3.hat(s.phi))
    return max(_eq(_so3_exp_closed(s.angle, s.axis), ref), _eq(so3.exp(s.phi), ref))


@line(
    "so3.group.exp_approx",
    kind="approximation",
    order=1,
    printed=r"&\approx \mathbf{1} + \phi^\wedge",
    claim="C ~ 1 + phi^ (error O(|phi|^2))",
)
def _so3_exp_approx(rng: np.random.Generator) -> Errors:
    return _about_0(_directions(rng), so3.exp, lambda p: _eye(len(p), 3) + so3.hat(p))


_INVERSE = (
    r"\mathbf{C}^{-1} &\equiv \mathbf{C}^T \equiv \sum_{n=0}^{\infty} \frac{1}{n!} (-\phi^\wedge)^n \approx \mathbf{1} "
    r"- \phi^\wedge"
)


@line("so3.group.inverse", printed=_INVERSE, claim="C^-1 = C^T = sum (-phi^)^n / n!")
def _so3_inverse(rng: np.random.Generator) -> float:
    phi = _twists(rng).phi
    c = so3.exp(phi)
    inv = np.linalg.inv(c)
    return max(_eq(inv, _t(c)), _eq(inv, _exp(-so3.hat(phi))))


@line("so3.group.inverse_approx", kind="approximation", order=1, printed=_INVERSE, claim="C^-1 ~ 1 - phi^")
def _so3_inverse_approx(rng: np.random.Generator) -> Errors:
    return _about_0(_directions(rng), lambda p: np.linalg.inv(so3.exp(p)), lambda p: _eye(len(p), 3) - so3.hat(p))


def _nonzero(s: _Twists) -> _Twists:
    """The samples with a nonzero angle (their axis is a / |phi|)."""
    keep = s.angle > 0.0
    return _Twists(s.angle[keep], s.axis[keep], s.rho[keep])


@line(
    "so3.group.axis_angle",
    kind="definition",
    printed=r"\phi &= \phi \mathbf{a}",
    claim="phi (vector) = phi (angle) a",
    reading="left: the rotation vector; right: its angle |phi| times the unit axis a",
)
def _so3_axis_angle(rng: np.random.Generator) -> float:
    """phi = phi a with phi = |phi| and a = phi / |phi|."""
    s = _nonzero(_twists(rng))
    phi = s.phi
    t = so3.angle(phi)
    a = phi / t[:, None]
    return max(_eq(t[:, None], s.angle[:, None]), _eq(phi, t[:, None] * a))


@line("so3.group.axis_unit", printed=r"\mathbf{a}^T \mathbf{a} &\equiv 1", claim="a^T a = 1")
def _so3_axis_unit(rng: np.random.Generator) -> float:
    s = _nonzero(_twists(rng))
    a = s.phi / so3.angle(s.phi)[:, None]
    return _eq(np.einsum("ni,ni->n", a, a)[:, None], np.ones((len(a), 1)))


@line(
    "so3.group.orthogonal",
    printed=r"\mathbf{C}^T \mathbf{C} &\equiv \mathbf{1} \equiv \mathbf{C} \mathbf{C}^T",
    claim="C^T C = 1 = C C^T",
)
def _so3_orthogonal(rng: np.random.Generator) -> float:
    c = so3.exp(_twists(rng).phi)
    i = _eye(len(c), 3)
    return max(_eq(_t(c) @ c, i), _eq(c @ _t(c), i))


@line("so3.group.trace", printed=r"\text{tr}(\mathbf{C}) &\equiv 2 \cos \phi + 1", claim="tr(C) = 2 cos(phi) + 1")
def _so3_trace(rng: np.random.Generator) -> float:
    s = _twists(rng)
    return _eq(_trace(so3.exp(s.phi))[:, None], (2.0 * np.cos(s.angle) + 1.0)[:, None])


@line("so3.group.det", printed=r"\det(\mathbf{C}) &\equiv 1", claim="det(C) = 1")
def _so3_det(rng: np.random.Generator) -> float:
    c = so3.exp(_twists(rng).phi)
    return _eq(np.linalg.det(c)[:, None], np.ones((len(c), 1)))


@line("so3.group.fixes_axis", printed=r"\mathbf{C} \mathbf{a} &\equiv \mathbf{a}", claim="C a = a")
def _so3_fixes_axis(rng: np.random.Generator) -> float:
    s = _twists(rng)
    return _eq(_mv(so3.exp(s.phi), s.axis), s.axis)


@line("so3.group.fixes_rotvec", printed=r"\mathbf{C} \phi &= \phi", claim="C phi = phi (the rotation vector)")
def _so3_fixes_rotvec(rng: np.random.Generator) -> float:
    s = _twists(rng)
    return _eq(_mv(so3.exp(s.phi), s.phi), s.phi)


@line(
    "so3.group.commutes_axis",
    printed=r"\mathbf{C} \mathbf{a}^\wedge &\equiv \mathbf{a}^\wedge \mathbf{C}",
    claim="C a^ = a^ C",
)
def _so3_commutes_axis(rng: np.random.Generator) -> float:
    s = _twists(rng)
    c, ah = so3.exp(s.phi), so3.hat(s.axis)
    return _eq(c @ ah, ah @ c)


@line(
    "so3.group.commutes_rotvec",
    printed=r"\mathbf{C} \phi^\wedge &\equiv \phi^\wedge \mathbf{C}",
    claim="C phi^ = phi^ C",
)
def _so3_commutes_rotvec(rng: np.random.Generator) -> float:
    s = _twists(rng)
    c, ph = so3.exp(s.phi), so3.hat(s.phi)
    return _eq(c @ ph, ph @ c)


def _rotation_and_vector(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """C = exp(phi^) (n, 3, 3) and u (n, 3) (|u| up to 10), paired sample by sample."""
    u, _ = _pairs3(rng)
    phi = _twists(rng).phi
    return so3.exp(phi[rng.integers(0, len(phi), len(u))]), u


@line(
    "so3.group.hat_conjugate",
    printed=r"(\mathbf{C}\mathbf{u})^\wedge &\equiv \mathbf{C}\mathbf{u}^\wedge \mathbf{C}^T",
    claim="(C u)^ = C u^ C^T",
)
def _so3_hat_conjugate(rng: np.random.Generator) -> float:
    c, u = _rotation_and_vector(rng)
    return _eq(so3.hat(_mv(c, u)), c @ so3.hat(u) @ _t(c))


@line(
    "so3.group.exp_conjugate",
    printed=r"\exp((\mathbf{C}\mathbf{u})^\wedge) &\equiv \mathbf{C} \exp(\mathbf{u}^\wedge) \mathbf{C}^T",
    claim="exp((C u)^) = C exp(u^) C^T",
)
def _so3_exp_conjugate(rng: np.random.Generator) -> float:
    c, u = _rotation_and_vector(rng)
    return _eq(so3.exp(_mv(c, u)), c @ so3.exp(u) @ _t(c))
