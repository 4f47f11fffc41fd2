"""Sheet section "SO(3) Identities and Approximations: Lie Algebra" (the first block, 13 records).

``u^`` is the 3x3 skew matrix of ``u`` (``u^ v = u x v``); ``u, v`` are
3-vectors, ``W`` any 3x3 matrix.  Checks run on batches ``(n, 3)`` and
``(n, 3, 3)`` from ``_samples._pairs3`` and ``_samples._matrices3``.
"""

from __future__ import annotations

import numpy as np

from posegraph.lie import so3

from ._linalg import _eq, _eye, _mv, _outer, _pow, _s, _t, _trace
from ._registry import SO3_ALGEBRA, SheetSection
from ._samples import _matrices3, _pairs3, _scalars

__all__: list[str] = []  # the checks register themselves with the sheet's registry

line = SheetSection(SO3_ALGEBRA).line


@line(
    "so3.algebra.hat",
    kind="definition",
    printed=(
        r"\mathbf{u}^\wedge &= \begin{bmatrix} u_1 \\ u_2 \\ u_3 \end{bmatrix}^\wedge = \begin{bmatrix} 0 & -u_3 & u_2 "
        r"\\ u_3 & 0 & -u_1 \\ -u_2 & u_1 & 0 \end{bmatrix}"
    ),
    claim="u^ = [[0, -u3, u2], [u3, 0, -u1], [-u2, u1, 0]] (so u^ v = u x v)",
)
def _so3_hat_definition(rng: np.random.Generator) -> float:
    """so3.hat builds the printed matrix; u^ v = u x v; vee inverts hat."""
    u, v = _pairs3(rng)
    x, y, z = u[:, 0], u[:, 1], u[:, 2]
    o = np.zeros_like(x)
    printed = np.stack([np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], -2)
    h = so3.hat(u)
    return max(_eq(h, printed), _eq(_mv(h, v), np.cross(u, v)), _eq(so3.vee(h), u))


@line(
    "so3.algebra.hat_linear",
    printed=r"(\alpha \mathbf{u} + \beta \mathbf{v})^\wedge &\equiv \alpha \mathbf{u}^\wedge + \beta \mathbf{v}^\wedge",
    claim="(a u + b v)^ = a u^ + b v^",
)
def _so3_hat_linear(rng: np.random.Generator) -> float:
    u, v = _pairs3(rng)
    a, b = _scalars(rng, len(u), (0.0, 1.0, -1.0, 1e-8), -10, 10), _scalars(rng, len(u), (0.0, 2.0, -3.0), -10, 10)
    return _eq(so3.hat(a[:, None] * u + b[:, None] * v), _s(a) * so3.hat(u) + _s(b) * so3.hat(v))


@line("so3.algebra.hat_transpose", printed=r"\mathbf{u}^{\wedge T} &\equiv -\mathbf{u}^\wedge", claim="u^T = -u^")
def _so3_hat_transpose(rng: np.random.Generator) -> float:
    u, _ = _pairs3(rng)
    return _eq(_t(so3.hat(u)), -so3.hat(u))


@line(
    "so3.algebra.anticommute",
    printed=r"\mathbf{u}^\wedge \mathbf{v} &\equiv -\mathbf{v}^\wedge \mathbf{u}",
    claim="u^ v = -v^ u",
)
def _so3_hat_anticommute(rng: np.random.Generator) -> float:
    u, v = _pairs3(rng)
    return _eq(_mv(so3.hat(u), v), -_mv(so3.hat(v), u))


@line("so3.algebra.self", printed=r"\mathbf{u}^\wedge \mathbf{u} &\equiv \mathbf{0}", claim="u^ u = 0")
def _so3_hat_self(rng: np.random.Generator) -> float:
    u, _ = _pairs3(rng)
    return _eq(_mv(so3.hat(u), u), np.zeros_like(u), so3.hat(u), u)


@line(
    "so3.algebra.hat_of_matrix_vector",
    printed=(
        r"(\mathbf{W}\mathbf{u})^\wedge &\equiv \mathbf{u}^\wedge (\text{tr}(\mathbf{W}) \mathbf{1} - \mathbf{W}) - "
        r"\mathbf{W}^T \mathbf{u}^\wedge"
    ),
    claim="(W u)^ = u^ (tr(W) 1 - W) - W^T u^, any 3x3 W",
)
def _so3_hat_of_matrix_vector(rng: np.random.Generator) -> float:
    u, _ = _pairs3(rng)
    w = _matrices3(rng, len(u))
    a = so3.hat(u) @ (_s(_trace(w)) * _eye(len(u), 3) - w)
    b = _t(w) @ so3.hat(u)
    return _eq(so3.hat(_mv(w, u)), a - b, a, b)


@line(
    "so3.algebra.product",
    printed=(
        r"\mathbf{u}^\wedge \mathbf{v}^\wedge &\equiv -(\mathbf{u}^T \mathbf{v}) \mathbf{1} + \mathbf{v}\mathbf{u}^T"
    ),
    claim="u^ v^ = -(u^T v) 1 + v u^T",
)
def _so3_hat_product(rng: np.random.Generator) -> float:
    u, v = _pairs3(rng)
    a = _s(np.einsum("ni,ni->n", u, v)) * _eye(len(u), 3)
    return _eq(so3.hat(u) @ so3.hat(v), -a + _outer(v, u), a, _outer(v, u))


@line(
    "so3.algebra.sandwich",
    printed=(
        r"\mathbf{u}^\wedge \mathbf{W} \mathbf{v}^\wedge &\equiv -(-\text{tr}(\mathbf{v}\mathbf{u}^T) \mathbf{1} + "
        r"\mathbf{v}\mathbf{u}^T)"
        "\n"
        r"&\quad \times (-\text{tr}(\mathbf{W}) \mathbf{1} + \mathbf{W}^T)"
        "\n"
        r"&\quad + \text{tr}(\mathbf{W}^T \mathbf{v}\mathbf{u}^T) \mathbf{1} - \mathbf{W}^T \mathbf{v}\mathbf{u}^T"
    ),
    claim="u^ W v^ = -(-tr(v u^T) 1 + v u^T)(-tr(W) 1 + W^T) + tr(W^T v u^T) 1 - W^T v u^T, any 3x3 W",
)
def _so3_hat_sandwich(rng: np.random.Generator) -> float:
    u, v = _pairs3(rng)
    w = _matrices3(rng, len(u))
    i = _eye(len(u), 3)
    vu = _outer(v, u)
    a = -(-_s(_trace(vu)) * i + vu) @ (-_s(_trace(w)) * i + _t(w))
    b = _s(_trace(_t(w) @ vu)) * i
    c = _t(w) @ vu
    return _eq(so3.hat(u) @ w @ so3.hat(v), a + b - c, a, b, c)


@line(
    "so3.algebra.uvu",
    printed=(
        r"\mathbf{u}^\wedge \mathbf{v}^\wedge \mathbf{u}^\wedge &\equiv \mathbf{u}^\wedge \mathbf{u}^\wedge "
        r"\mathbf{v}^\wedge + \mathbf{v}^\wedge \mathbf{u}^\wedge \mathbf{u}^\wedge + (\mathbf{u}^T \mathbf{u}) "
        r"\mathbf{v}^\wedge"
    ),
    claim="u^ v^ u^ = u^ u^ v^ + v^ u^ u^ + (u^T u) v^",
)
def _so3_hat_uvu(rng: np.random.Generator) -> float:
    u, v = _pairs3(rng)
    uh, vh = so3.hat(u), so3.hat(v)
    terms = (uh @ uh @ vh, vh @ uh @ uh, _s(np.einsum("ni,ni->n", u, u)) * vh)
    return _eq(uh @ vh @ uh, sum(terms), *terms)


@line(
    "so3.algebra.cubic",
    printed=r"(\mathbf{u}^\wedge)^3 &+ (\mathbf{u}^T \mathbf{u}) \mathbf{u}^\wedge \equiv \mathbf{0}",
    claim="(u^)^3 + (u^T u) u^ = 0",
)
def _so3_hat_cubic(rng: np.random.Generator) -> float:
    u, _ = _pairs3(rng)
    uh = so3.hat(u)
    a, b = _pow(uh, 3), _s(np.einsum("ni,ni->n", u, u)) * uh
    return _eq(a + b, np.zeros_like(a), a, b)


def _uvv_sides(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """u, v (n, 3) and the two terms u^ v^ v^, v^ v^ u^ (n, 3, 3) of the printed left side."""
    u, v = _pairs3(rng)
    uh, vh = so3.hat(u), so3.hat(v)
    return u, v, uh @ vh @ vh, vh @ vh @ uh


def _so3_hat_uvv_printed(rng: np.random.Generator) -> float:
    """As printed: u^ v^ v^ - v^ v^ u^ = (v^ u^ v)^."""
    u, v, a, b = _uvv_sides(rng)
    return _eq(a - b, so3.hat(_mv(so3.hat(v), _mv(so3.hat(u), v))), a, b)


@line(
    "so3.algebra.uvv",
    printed=(
        r"\mathbf{u}^\wedge \mathbf{v}^\wedge \mathbf{v}^\wedge - \mathbf{v}^\wedge \mathbf{v}^\wedge "
        r"\mathbf{u}^\wedge &\equiv (\mathbf{v}^\wedge \mathbf{u}^\wedge \mathbf{v})^\wedge"
    ),
    claim="u^ v^ v^ - v^ v^ u^ = (u^ v) v^T + v (u^ v)^T",
    correction=(
        "u^ v^ v^ - v^ v^ u^ = (u^ v) v^T + v (u^ v)^T  "
        "[equivalently, keeping the printed right side: u^ v^ v^ + v^ v^ u^ + 2 (v^T v) u^ = (v^ u^ v)^]"
    ),
    why=(
        "the left side is symmetric ((u^ V - V u^)^T = u^ V - V u^ for V = v^ v^ symmetric) "
        "and the printed right side is skew, so they agree only where both vanish"
    ),
    printed_check=_so3_hat_uvv_printed,
)
def _so3_hat_uvv(rng: np.random.Generator) -> float:
    """Corrected: u^ v^ v^ - v^ v^ u^ = (u^ v) v^T + v (u^ v)^T, and u^ v^ v^ + v^ v^ u^ + 2 (v^T v) u^ = (v^ u^ v)^."""
    u, v, a, b = _uvv_sides(rng)
    w = np.cross(u, v)
    vv = _s(np.einsum("ni,ni->n", v, v)) * so3.hat(u)
    rhs = so3.hat(_mv(so3.hat(v), w))  # (v^ u^ v)^
    return max(_eq(a - b, _outer(w, v) + _outer(v, w), a, b, _outer(w, v)), _eq(a + b + 2.0 * vv, rhs, a, b, vv))


@line(
    "so3.algebra.commutator",
    printed=(
        r"[\mathbf{u}^\wedge, \mathbf{v}^\wedge] &\equiv \mathbf{u}^\wedge \mathbf{v}^\wedge - \mathbf{v}^\wedge "
        r"\mathbf{u}^\wedge \equiv (\mathbf{u}^\wedge \mathbf{v})^\wedge"
    ),
    claim="[u^, v^] = u^ v^ - v^ u^ = (u^ v)^",
)
def _so3_commutator(rng: np.random.Generator) -> float:
    u, v = _pairs3(rng)
    uh, vh = so3.hat(u), so3.hat(v)
    bracket = uh @ vh - vh @ uh  # [u^, v^] by definition
    return _eq(bracket, so3.hat(_mv(uh, v)), uh @ vh)


@line(
    "so3.algebra.commutator_nested",
    printed=(
        r"\underbrace{[\mathbf{u}^\wedge, [\mathbf{u}^\wedge, \dots [\mathbf{u}^\wedge, \mathbf{v}^\wedge] \dots]]}_n "
        r"&\equiv ((\mathbf{u}^\wedge)^n \mathbf{v})^\wedge"
    ),
    claim="n nested brackets [u^, [u^, ... [u^, v^]]] = ((u^)^n v)^, n = 1..6",
)
def _so3_commutator_nested(rng: np.random.Generator) -> float:
    """n = 1..6 nested brackets [u^, [u^, ... [u^, v^]]] = ((u^)^n v)^."""
    u, v = _pairs3(rng)
    uh = so3.hat(u)
    c, w, worst = so3.hat(v), v, 0.0
    for _ in range(6):
        c = uh @ c - c @ uh
        w = _mv(uh, w)
        worst = max(worst, _eq(c, so3.hat(w), uh @ c))
    return worst
