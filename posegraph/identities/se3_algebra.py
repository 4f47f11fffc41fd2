"""Sheet section "SE(3) Identities and Approximations: Lie Algebra" (the first SE(3) block, 16 records).

``x = [u, v]`` (translation part first) is a 6-vector, ``x^`` its 4x4 wedge
and ``x^curly`` (printed ``^\\lambda``) its 6x6 curly wedge
``[[v^, u^], [0, v^]]``; ``p = [eps, eta]`` is a homogeneous point with
``p^odot`` 4x6 and ``p^circledcirc`` (printed ``^\\circ``) 6x4.  Checks run on
``(n, 6)`` pairs from ``_samples._pairs6`` and ``(n, 4)`` points.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from posegraph.lie import se3, so3

from ._linalg import ArrayMap, _blocks, _curly6, _eq, _eye, _hat6, _mm, _mv, _pow, _s
from ._registry import SE3_ALGEBRA, SheetSection
from ._samples import _pairs6, _points, _scalars

__all__: list[str] = []  # the checks register themselves with the sheet's registry

line = SheetSection(SE3_ALGEBRA).line


@line(
    "se3.algebra.hat",
    kind="definition",
    printed=(
        r"\mathbf{x}^\wedge &= \begin{bmatrix} \mathbf{u} \\ \mathbf{v} \end{bmatrix}^\wedge = \begin{bmatrix} "
        r"\mathbf{v}^\wedge & \mathbf{u} \\ \mathbf{0}^T & 0 \end{bmatrix}"
    ),
    claim="x^ = [[v^, u], [0^T, 0]] for x = [u, v]",
)
def _se3_hat_definition(rng: np.random.Generator) -> float:
    x, _ = _pairs6(rng)
    n = len(x)
    printed = _blocks(so3.hat(x[:, 3:]), x[:, :3, None], np.zeros((n, 1, 3)), np.zeros((n, 1, 1)))
    return max(_eq(se3.hat(x), printed), _eq(se3.vee(se3.hat(x)), x))


@line(
    "se3.algebra.curlyhat",
    kind="definition",
    printed=(
        r"\mathbf{x}^\lambda &= \begin{bmatrix} \mathbf{u} \\ \mathbf{v} \end{bmatrix}^\lambda = \begin{bmatrix} "
        r"\mathbf{v}^\lambda & \mathbf{u}^\lambda \\ \mathbf{0} & \mathbf{v}^\lambda \end{bmatrix}"
    ),
    claim="x^curly = [[v^, u^], [0, v^]]",
    reading="the lambda superscript is the curly wedge; on the 3-vectors inside the blocks it is the SO(3) wedge",
)
def _se3_curlyhat_definition(rng: np.random.Generator) -> float:
    x, _ = _pairs6(rng)
    vh = so3.hat(x[:, 3:])
    printed = _blocks(vh, so3.hat(x[:, :3]), np.zeros_like(vh), vh)
    return max(_eq(se3.curlyhat(x), printed), _eq(se3.curlyvee(se3.curlyhat(x)), x))


def _linear6(rng: np.random.Generator, op: ArrayMap) -> float:
    """op(a x + b y) = a op(x) + b op(y) for a wedge op of 6-vectors."""
    x, y = _pairs6(rng)
    a, b = _scalars(rng, len(x), (0.0, 1.0, -1.0), -10, 10), _scalars(rng, len(x), (0.0, 2.0, -3.0), -10, 10)
    return _eq(op(a[:, None] * x + b[:, None] * y), _s(a) * op(x) + _s(b) * op(y))


@line(
    "se3.algebra.hat_linear",
    printed=r"(\alpha\mathbf{x} + \beta\mathbf{y})^\wedge &\equiv \alpha\mathbf{x}^\wedge + \beta\mathbf{y}^\wedge",
    claim="(a x + b y)^ = a x^ + b y^",
)
def _se3_hat_linear(rng: np.random.Generator) -> float:
    return _linear6(rng, se3.hat)


@line(
    "se3.algebra.curlyhat_linear",
    printed=r"(\alpha\mathbf{x} + \beta\mathbf{y})^\lambda &\equiv \alpha\mathbf{x}^\lambda + \beta\mathbf{y}^\lambda",
    claim="(a x + b y)^curly = a x^curly + b y^curly",
)
def _se3_curlyhat_linear(rng: np.random.Generator) -> float:
    return _linear6(rng, se3.curlyhat)


@line(
    "se3.algebra.anticommute",
    printed=r"\mathbf{x}^\lambda \mathbf{y} &\equiv -\mathbf{y}^\lambda \mathbf{x}",
    claim="x^curly y = -y^curly x",
)
def _se3_curlyhat_anticommute(rng: np.random.Generator) -> float:
    x, y = _pairs6(rng)
    return _eq(_mv(se3.curlyhat(x), y), -_mv(se3.curlyhat(y), x))


@line("se3.algebra.self", printed=r"\mathbf{x}^\lambda \mathbf{x} &\equiv \mathbf{0}", claim="x^curly x = 0")
def _se3_curlyhat_self(rng: np.random.Generator) -> float:
    x, _ = _pairs6(rng)
    return _eq(_mv(se3.curlyhat(x), x), np.zeros_like(x), se3.curlyhat(x), x)


@line(
    "se3.algebra.quartic",
    printed=r"(\mathbf{x}^\wedge)^4 + (\mathbf{v}^T \mathbf{v}) (\mathbf{x}^\wedge)^2 &\equiv \mathbf{0}",
    claim="(x^)^4 + (v^T v)(x^)^2 = 0 (4x4 wedge)",
)
def _se3_quartic(rng: np.random.Generator) -> float:
    x, _ = _pairs6(rng)
    xh = se3.hat(x)
    a, b = _pow(xh, 4), _s(np.einsum("ni,ni->n", x[:, 3:], x[:, 3:])) * _pow(xh, 2)
    return _eq(a + b, np.zeros_like(a), a, b)


def _quintic(x: np.ndarray, op: ArrayMap) -> float:
    """The residual of op(x)^5 + 2 (v^T v) op(x)^3 + (v^T v)^2 op(x) = 0."""
    m = op(x)
    vv = np.einsum("ni,ni->n", x[:, 3:], x[:, 3:])
    terms = (_pow(m, 5), 2.0 * _s(vv) * _pow(m, 3), _s(vv * vv) * m)
    return _eq(sum(terms), np.zeros_like(m), *terms)


def _se3_quintic_printed(rng: np.random.Generator) -> float:
    """As printed, with the 4x4 wedge."""
    return _quintic(_pairs6(rng)[0], se3.hat)


@line(
    "se3.algebra.quintic",
    printed=(
        r"(\mathbf{x}^\wedge)^5 + 2(\mathbf{v}^T \mathbf{v}) (\mathbf{x}^\wedge)^3 + (\mathbf{v}^T \mathbf{v})^2 "
        r"(\mathbf{x}^\wedge) &\equiv \mathbf{0}"
    ),
    claim="(x^curly)^5 + 2 (v^T v)(x^curly)^3 + (v^T v)^2 x^curly = 0",
    correction="(x^curly)^5 + 2 (v^T v) (x^curly)^3 + (v^T v)^2 x^curly = 0  (the curly wedge, not the 4x4 one)",
    why=(
        "with the 4x4 wedge the sum is v^T v [[0, (v^T u) v], [0^T, 0]], nonzero unless u is orthogonal to v; "
        "it is the minimal polynomial x (x^2 + v^T v)^2 of the 6x6 curly wedge"
    ),
    printed_check=_se3_quintic_printed,
)
def _se3_quintic(rng: np.random.Generator) -> float:
    """Corrected: (x^curly)^5 + 2 (v^T v) (x^curly)^3 + (v^T v)^2 x^curly = 0."""
    return _quintic(_pairs6(rng)[0], se3.curlyhat)


def _bracket(rng: np.random.Generator, op: ArrayMap, rhs: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> float:
    """The residual of op(x) op(y) - op(y) op(x) = rhs(x, y)."""
    x, y = _pairs6(rng)
    xo, yo = op(x), op(y)
    return _eq(xo @ yo - yo @ xo, rhs(x, y), xo @ yo)


def _se3_commutator_hat_printed(rng: np.random.Generator) -> float:
    """As printed: ... = (x^curly y^curly)^, the wedge of a 6x6 matrix."""
    return _bracket(rng, se3.hat, lambda x, y: _hat6(se3.curlyhat(x) @ se3.curlyhat(y)))


@line(
    "se3.algebra.commutator_hat",
    printed=(
        r"[\mathbf{x}^\wedge, \mathbf{y}^\wedge] &\equiv \mathbf{x}^\wedge \mathbf{y}^\wedge - \mathbf{y}^\wedge "
        r"\mathbf{x}^\wedge \equiv (\mathbf{x}^\lambda \mathbf{y}^\lambda)^\wedge"
    ),
    claim="[x^, y^] = x^ y^ - y^ x^ = (x^curly y)^",
    correction="[x^, y^] = x^ y^ - y^ x^ = (x^curly y)^",
    why="x^curly y^curly is a 6x6 matrix and ^ takes a 6-vector: the printed right side is ill-typed",
    printed_check=_se3_commutator_hat_printed,
)
def _se3_commutator_hat(rng: np.random.Generator) -> float:
    """Corrected: [x^, y^] = x^ y^ - y^ x^ = (x^curly y)^."""
    return _bracket(rng, se3.hat, lambda x, y: _hat6(_mv(se3.curlyhat(x), y)))


def _se3_commutator_curlyhat_printed(rng: np.random.Generator) -> float:
    """As printed: ... = (x^ y^)^curly, the curly wedge of a 4x4 matrix."""
    return _bracket(rng, se3.curlyhat, lambda x, y: _curly6(se3.hat(x) @ se3.hat(y)))


@line(
    "se3.algebra.commutator_curlyhat",
    printed=(
        r"[\mathbf{x}^\lambda, \mathbf{y}^\lambda] &\equiv \mathbf{x}^\lambda \mathbf{y}^\lambda - \mathbf{y}^\lambda "
        r"\mathbf{x}^\lambda \equiv (\mathbf{x}^\wedge \mathbf{y}^\wedge)^\lambda"
    ),
    claim="[x^curly, y^curly] = x^curly y^curly - y^curly x^curly = (x^curly y)^curly",
    correction="[x^curly, y^curly] = x^curly y^curly - y^curly x^curly = (x^curly y)^curly",
    why="x^ y^ is a 4x4 matrix and the curly wedge takes a 6-vector: the printed right side is ill-typed",
    printed_check=_se3_commutator_curlyhat_printed,
)
def _se3_commutator_curlyhat(rng: np.random.Generator) -> float:
    """Corrected: [x^curly, y^curly] = (x^curly y)^curly."""
    return _bracket(rng, se3.curlyhat, lambda x, y: _curly6(_mv(se3.curlyhat(x), y)))


def _nested(rng: np.random.Generator, op: ArrayMap, printed: bool) -> float:
    """n = 1..6 nested brackets of op(x) around op(y) against op((x^curly)^n y) (or the printed right side)."""
    x, y = _pairs6(rng)
    m, xc = op(x), se3.curlyhat(x)
    c, w, worst = op(y), y, 0.0
    other = se3.hat if op is se3.curlyhat else se3.curlyhat
    for n in range(1, 7):
        c = m @ c - c @ m
        w = _mv(xc, w)
        if printed:  # ((x^curly)^n y^curly)^ resp. ((x^)^n y^)^curly: an operator applied to a matrix
            rhs = (_curly6 if op is se3.curlyhat else _hat6)(_mm(_pow(other(x), n), other(y)))
        else:
            rhs = (_curly6 if op is se3.curlyhat else _hat6)(w)
        worst = max(worst, _eq(c, rhs, m @ c))
    return worst


def _se3_nested_hat_printed(rng: np.random.Generator) -> float:
    """As printed: ... = ((x^curly)^n y^curly)^, the wedge of a 6x6 matrix."""
    return _nested(rng, se3.hat, printed=True)


@line(
    "se3.algebra.commutator_nested_hat",
    printed=(
        r"\underbrace{[\mathbf{x}^\wedge, [\mathbf{x}^\wedge, \dots [\mathbf{x}^\wedge, \mathbf{y}^\wedge] "
        r"\dots]]}_{n} &\equiv ((\mathbf{x}^\lambda)^n \mathbf{y}^\lambda)^\wedge"
    ),
    claim="n nested [x^, .] around y^ = ((x^curly)^n y)^, n = 1..6",
    correction="[x^, [x^, ... [x^, y^] ...]] (n brackets) = ((x^curly)^n y)^",
    why="(x^curly)^n y^curly is a 6x6 matrix and ^ takes a 6-vector: the printed right side is ill-typed",
    printed_check=_se3_nested_hat_printed,
)
def _se3_nested_hat(rng: np.random.Generator) -> float:
    """Corrected: n nested [x^, .] around y^ = ((x^curly)^n y)^."""
    return _nested(rng, se3.hat, printed=False)


def _se3_nested_curlyhat_printed(rng: np.random.Generator) -> float:
    """As printed: ... = ((x^)^n y^)^curly, the curly wedge of a 4x4 matrix."""
    return _nested(rng, se3.curlyhat, printed=True)


@line(
    "se3.algebra.commutator_nested_curlyhat",
    printed=(
        r"\underbrace{[\mathbf{x}^\lambda, [\mathbf{x}^\lambda, \dots [\mathbf{x}^\lambda, \mathbf{y}^\lambda] "
        r"\dots]]}_{n} &\equiv ((\mathbf{x}^\wedge)^n \mathbf{y}^\wedge)^\lambda"
    ),
    claim="n nested [x^curly, .] around y^curly = ((x^curly)^n y)^curly, n = 1..6",
    correction="[x^curly, [x^curly, ... [x^curly, y^curly] ...]] (n brackets) = ((x^curly)^n y)^curly",
    why="(x^)^n y^ is a 4x4 matrix and the curly wedge takes a 6-vector: the printed right side is ill-typed",
    printed_check=_se3_nested_curlyhat_printed,
)
def _se3_nested_curlyhat(rng: np.random.Generator) -> float:
    """Corrected: n nested [x^curly, .] around y^curly = ((x^curly)^n y)^curly."""
    return _nested(rng, se3.curlyhat, printed=False)


@line(
    "se3.algebra.odot",
    kind="definition",
    printed=(
        r"\mathbf{p}^\odot &= \begin{bmatrix} \boldsymbol{\varepsilon} \\ \eta \end{bmatrix}^\odot = \begin{bmatrix} "
        r"\eta \mathbf{1} & -\boldsymbol{\varepsilon}^\wedge \\ \mathbf{0}^T & \mathbf{0}^T \end{bmatrix}"
    ),
    claim="p^odot = [[eta 1, -eps^], [0^T, 0^T]] (4x6)",
)
def _se3_odot_definition(rng: np.random.Generator) -> float:
    p = _points(rng, 40)
    n = len(p)
    printed = _blocks(_s(p[:, 3]) * _eye(n, 3), -so3.hat(p[:, :3]), np.zeros((n, 1, 3)), np.zeros((n, 1, 3)))
    return _eq(se3.odot(p), printed)


@line(
    "se3.algebra.circledcirc",
    kind="definition",
    printed=(
        r"\mathbf{p}^\circ &= \begin{bmatrix} \boldsymbol{\varepsilon} \\ \eta \end{bmatrix}^\circ = \begin{bmatrix} "
        r"\mathbf{0} & \boldsymbol{\varepsilon} \\ -\boldsymbol{\varepsilon}^\wedge & \mathbf{0} \end{bmatrix}"
    ),
    claim="p^circledcirc = [[0, eps], [-eps^, 0]] (6x4)",
    reading="\\circ is the double circle (circledcirc), se3.circledcirc",
)
def _se3_circledcirc_definition(rng: np.random.Generator) -> float:
    p = _points(rng, 40)
    n = len(p)
    printed = _blocks(np.zeros((n, 3, 3)), p[:, :3, None], -so3.hat(p[:, :3]), np.zeros((n, 3, 1)))
    return _eq(se3.circledcirc(p), printed)


@line(
    "se3.algebra.odot_action",
    printed=r"\mathbf{x}^\wedge \mathbf{p} &\equiv \mathbf{p}^\odot \mathbf{x}",
    claim="x^ p = p^odot x",
)
def _se3_odot_action(rng: np.random.Generator) -> float:
    x, _ = _pairs6(rng)
    p = _points(rng, len(x))
    return _eq(_mv(se3.hat(x), p), _mv(se3.odot(p), x))


@line(
    "se3.algebra.circledcirc_action",
    printed=r"\mathbf{p}^T \mathbf{x}^\wedge &\equiv \mathbf{x}^T \mathbf{p}^\circ",
    claim="p^T x^ = x^T p^circledcirc",
    reading="\\circ is the double circle (circledcirc)",
)
def _se3_circledcirc_action(rng: np.random.Generator) -> float:
    x, _ = _pairs6(rng)
    p = _points(rng, len(x))
    return _eq(p[:, None, :] @ se3.hat(x), x[:, None, :] @ se3.circledcirc(p))
