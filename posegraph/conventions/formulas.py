"""The formulas table: one column per library, one row per convention, each cell checked.

``CELLS`` holds ``Cell(row, library, formula, source, check)``: the formula (short text, in the
library's own tangent order), the library function or document it states, and ``check()``, which
computes the claim numerically and returns a ``Verdict`` (largest error, what it ran against).
Every check compares this project's model of the library (its chart in ``posegraph.conventions``)
with the library itself: its functions where its package imports (gtsam always; jaxlie, pyceres,
g2opy when installed), else its documented definitions (``libraries``); Jacobians against
five-point differences (``posegraph.lie.numerical``) of the library's operations, and against the
library's own analytic Jacobians where it offers them.  Errors: max |A - B| / max(1, max |B|).

Notation: P swaps the two 3-blocks; S the chart's order to [rho, phi]; J the sheet's left Jacobian
(J(-xi) the right one); Ad(T) = [[C, r^ C], [0, C]]; D = diag(1, 1, 1, 1/2, 1/2, 1/2);
E = Z^-1 T_i^-1 T_j, e its error.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..lie import se3
from ..lie.numerical import numerical_jacobian
from . import libraries, operations
from .charts import chart, tangent_map
from .quaternion_charts import G2O_SCALING

__all__ = ["ROWS", "LIBRARY_NAMES", "FORMULA_TOL", "Verdict", "Cell", "CELLS", "cell", "markdown_table", "text_table"]

ROWS = (
    "tangent order",
    "perturbation",
    "retraction",
    "between error",
    "exp Jacobian",
    "log Jacobian",
    "between Jacobians",
    "act Jacobians",
    "covariance, information",
)
LIBRARY_NAMES = tuple(libraries.LIBRARIES)
FORMULA_TOL = 1e-8
"""A cell passes below this: five-point differences (h = 1e-4) resolve ~1e-11 at these poses."""

_TWISTS = np.array(
    [[0.4, -1.2, 2.0, 0.2, -0.1, 0.25], [1.5, 0.3, -0.8, -0.9, 1.1, 0.6], [-0.7, 2.2, 0.9, 1.6, -1.0, 1.2]]
)
_STEPS = np.array(
    [[0.3, -0.5, 0.2, 0.4, 0.1, -0.3], [-0.2, 0.9, 0.4, -0.2, 0.5, 0.7], [1.1, -0.3, -0.6, 0.3, -0.4, 0.1]]
)
_POINT = np.array([0.7, -1.4, 2.3])
_D6 = np.zeros(6)


@dataclass(frozen=True)
class Verdict:
    """A cell's check: the largest error, and what it ran against."""

    error: float
    against: str

    @property
    def passed(self) -> bool:
        return self.error < FORMULA_TOL


@dataclass(frozen=True)
class Cell:
    """One formula: row, library (column), the formula, its source, and the callable that checks it."""

    row: str
    library: str
    formula: str
    source: str
    check: Callable[[], Verdict]


def _err(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))


def _poses():
    """(T_i, T_j, Z) triples at three generic poses (angles 0.3 to 2.2 rad; steps with |q_vec| < 1)."""
    for xi, step in zip(_TWISTS, _STEPS):
        ti = se3.exp(xi)
        tj = ti @ se3.exp(step)
        yield ti, tj, se3.exp(0.05 * step[::-1]) @ se3.inverse(ti) @ tj


def _run(name: str, errors: Callable[[libraries.Library, object], list[float]]) -> Verdict:
    lib = libraries.library(name)
    return Verdict(max(max(errors(lib, chart(lib.chart), *p)) for p in _poses()), lib.against)


def _order(lib, c, ti, tj, z):  # the chart's exp is the library's: same numbers, same order
    return [_err(c.exp(d), lib.exp(d)) for d in _STEPS]


def _perturbation(lib, c, ti, tj, z):  # the sheet's left perturbation read in the library's coordinates
    left = chart("barfoot")
    return [_err(c.from_left(ti), numerical_jacobian(lambda d: lib.local(ti, left.perturb(ti, d)), _D6))]


def _retraction(lib, c, ti, tj, z):
    return [_err(c.perturb(ti, d), lib.retract(ti, d)) for d in _STEPS] + [_err(c.local(ti, tj), lib.local(ti, tj))]


def _between(lib, c, ti, tj, z):
    return [_err(c.between_error(ti, tj, z), lib.between_error(ti, tj, z))]


def _exp_jacobian(lib, c, ti, tj, z):
    xi = lib.log(ti)
    base = lib.exp(xi)
    out = [_err(c.exp_jacobian(c.log(ti)), numerical_jacobian(lambda d: lib.local(base, lib.exp(xi + d)), _D6))]
    own = lib.exp_jacobian(xi)
    return out + ([] if own is None else [_err(c.exp_jacobian(c.log(ti)), own)])


def _log_jacobian(lib, c, ti, tj, z):
    out = [_err(c.log_jacobian(ti), numerical_jacobian(lambda d: lib.log(lib.retract(ti, d)), _D6))]
    own = lib.log_jacobian(ti)
    return out + ([] if own is None else [_err(c.log_jacobian(ti), own)])


def _between_jacobians(lib, c, ti, tj, z):
    _, hi, hj = c.between_jacobians(ti, tj, z)
    ni = numerical_jacobian(lambda d: lib.between_error(lib.retract(ti, d), tj, z), _D6)
    nj = numerical_jacobian(lambda d: lib.between_error(ti, lib.retract(tj, d), z), _D6)
    own = lib.between_jacobians(ti, tj, z)
    return [_err(hi, ni), _err(hj, nj)] + ([] if own is None else [_err(hi, own[0]), _err(hj, own[1])])


def _act_jacobians(lib, c, ti, tj, z):
    _, h_t, h_p = operations.act(c, ti, _POINT)
    nt = numerical_jacobian(lambda d: lib.act(lib.retract(ti, d), _POINT), _D6)
    n_p = numerical_jacobian(lambda d: lib.act(ti, _POINT + d), np.zeros(3))
    own = lib.act_jacobians(ti, _POINT)
    return [_err(h_t, nt), _err(h_p, n_p)] + ([] if own is None else [_err(h_t, own[0]), _err(h_p, own[1])])


def _covariance(lib, c, ti, tj, z):  # M: d_sheet = M d_lib; Sigma = M Sigma_lib M^T, Omega = M^-T Omega_lib M^-1
    left = chart("barfoot")
    m = numerical_jacobian(lambda d: left.local(ti, lib.retract(ti, d)), _D6)
    out = [_err(tangent_map(c, left, ti), m)]
    if lib.chart == "g2o":  # an edge's error: e_g2o = D e to first order, so Omega_phi = D Omega_g2o D
        out.append(
            _err(G2O_SCALING, numerical_jacobian(lambda e: lib.between_error(np.eye(4), se3.exp(e), np.eye(4)), _D6))
        )
    return out


def _ceres_manifold() -> Verdict:
    """Ceres' QuaternionManifold itself (pyceres): its PlusJacobian and one Plus step, against the
    chart's half-angle Plus; the documented formula when pyceres is not installed."""
    lib = libraries.library("Ceres")
    c = chart("ceres")
    from ..lie import rotations

    errors = []
    for ti, tj, _ in _poses():
        q = rotations.matrix_to_quaternion(ti[:3, :3])

        def moved(d, ti=ti):
            return rotations.matrix_to_quaternion(c.perturb(ti, np.r_[0.0, 0.0, 0.0, d])[:3, :3])

        jac = numerical_jacobian(moved, np.zeros(3))[[3, 0, 1, 2]]  # rows in Ceres' [w, x, y, z] order
        if lib.version is None:
            x, y, z, w = q
            own = np.array([[-x, -y, -z], [w, z, -y], [-z, w, x], [y, -x, w]])  # QuaternionPlusJacobianImpl
            errors.append(_err(jac, own))
            continue
        errors.append(_err(jac, libraries.ceres_plus_jacobian(q)))
        delta, ceres_q = libraries.ceres_plus_step(q, rotations.matrix_to_quaternion(tj[:3, :3]))
        errors.append(_err(moved(delta), ceres_q))
    return Verdict(max(errors), lib.against)


def _retraction_ceres() -> Verdict:
    documented = _run("Ceres", _retraction)
    manifold = _ceres_manifold()
    return Verdict(max(documented.error, manifold.error), manifold.against)


_CHECKS = {
    "tangent order": _order,
    "perturbation": _perturbation,
    "retraction": _retraction,
    "between error": _between,
    "exp Jacobian": _exp_jacobian,
    "log Jacobian": _log_jacobian,
    "between Jacobians": _between_jacobians,
    "act Jacobians": _act_jacobians,
    "covariance, information": _covariance,
}

_R = "[v, omega]"
_TEXT: dict[str, dict[str, tuple[str, str]]] = {
    "tangent order": {
        "sheet": ("[rho, phi]: translation first", "the sheet: xi = [rho, phi]; posegraph.lie.se3"),
        "GTSAM": ("[omega, v]: rotation first", "gtsam.Pose3.Expmap / Logmap"),
        "Sophus": ("[upsilon, omega] = [v, omega]", "Sophus SE3::exp (se3.hpp)"),
        "manif": ("[rho, theta] = [v, omega]", "manif SE3Tangent (lin, ang)"),
        "jaxlie": (_R, "jaxlie.SE3.exp / log"),
        "Ceres": (
            "[dp, dq]: the translation block, then the quaternion's 3 tangent numbers",
            "EuclideanManifold<3>, QuaternionManifold (manifold.h); pose_graph_3d",
        ),
        "g2o": ("[x, y, z, qx, qy, qz]", "VertexSE3::oplusImpl; internal::fromVectorMQT"),
    },
    "perturbation": {
        "sheet": ("left: T <- exp(d^) T", "the sheet"),
        "GTSAM": ("right: T <- T exp(d^); d = P Ad(T)^-1 d_sheet", "Pose3::retract (Expmap)"),
        "Sophus": ("right: T <- T exp(d^); d = Ad(T)^-1 d_sheet", "Sophus: T * SE3::exp(d)"),
        "manif": ("right: X <- X Exp(tau); tau = Ad(X)^-1 d_sheet", "manif rplus (X + tau)"),
        "jaxlie": ("right: T <- T exp(d^); d = Ad(T)^-1 d_sheet", "jaxlie.manifold.rplus"),
        "Ceres": (
            "left on C, additive on p (SO(3) x R^3, not SE(3)); [dp, dq] = [[1, -p^], [0, 1/2]] d_sheet",
            "QuaternionManifold::Plus: q_delta * q; EuclideanManifold",
        ),
        "g2o": ("right: T <- T [[C(q), dt], [0, 1]]; d = D Ad(T)^-1 d_sheet", "VertexSE3::oplusImpl"),
    },
    "retraction": {
        "sheet": ("exp(d^) T; local log(T2 T^-1)", "the sheet"),
        "GTSAM": ("T Expmap(d); local Logmap(T^-1 T2)", "Pose3::retract / localCoordinates"),
        "Sophus": ("T exp(d); local (T^-1 T2).log()", "Sophus SE3::exp, log"),
        "manif": ("X Exp(tau); local Log(X^-1 Y)", "manif rplus / rminus"),
        "jaxlie": ("T @ SE3.exp(d); local (T^-1 T2).log()", "jaxlie.manifold.rplus / rminus"),
        "Ceres": (
            "q <- [cos|dq|, sin|dq| dq/|dq|] * q (turns by 2|dq|), p <- p + dp; Minus: atan2(|u|, w) u/|u| of q2 q^-1",
            "QuaternionManifold::Plus/Minus (Ceres <= 2.2.0: half angle); pyceres step",
        ),
        "g2o": ("T [[C([dq, sqrt(1 - |dq|^2)]), dt], [0, 1]]; local toVectorMQT(T^-1 T2)", "fromVectorMQT, oplus"),
    },
    "between error": {
        "sheet": ("log(Z^-1 T_i^-1 T_j) = [rho, phi]", "the sheet"),
        "GTSAM": ("Logmap(Z^-1 T_i^-1 T_j) = [omega, v]", "BetweenFactor<Pose3>: Z.localCoordinates(T_i.between(T_j))"),
        "Sophus": ("(Z^-1 T_i^-1 T_j).log() = [v, omega]", "Sophus SE3::log"),
        "manif": ("(X_i^-1 X_j) - Z = Log(Z^-1 X_i^-1 X_j)", "manif between, rminus"),
        "jaxlie": ("(Z^-1 @ T_i^-1 @ T_j).log()", "jaxlie.SE3.log"),
        "Ceres": (
            "[C_i^T (p_j - p_i) - p_hat, 2 vec(q_hat q_ij^-1)], q_ij = q_i^-1 q_j",
            "examples/slam/pose_graph_3d/pose_graph_3d_error_term.h",
        ),
        "g2o": ("[t, q_vec] of Z^-1 T_i^-1 T_j (w >= 0): q_vec ~ phi/2", "EdgeSE3::computeError, toVectorMQT"),
    },
    "exp Jacobian": {
        "sheet": ("J(xi)", "the sheet: exp((xi + d)^) ~ exp((J d)^) exp(xi^)"),
        "GTSAM": ("J_r = P J(-P xi) P", "Pose3::ExpmapDerivative, Expmap(xi, H)"),
        "Sophus": ("J(-xi) (right)", "SE3::leftJacobian(-x)"),
        "manif": ("J_r(tau) = J(-tau)", "manif Exp(tau, J): right Jacobian"),
        "jaxlie": ("J(-xi) (right; jaxlie offers none)", "jaxlie.SE3.exp, by differences"),
        "Ceres": (
            "diag(1, J(2 dq)); PlusJacobian(q) = d(q_delta q)/d dq at 0 (4x3)",
            "QuaternionManifold::PlusJacobian",
        ),
        "g2o": ("diag(C0^T, w0 1 - v0^ + v0 v0^T / w0), [v0, w0] = q(dq)", "fromVectorMQT, by differences"),
    },
    "log Jacobian": {
        "sheet": ("J(xi)^-1", "the sheet"),
        "GTSAM": ("J_r^-1 = P J(-xi)^-1 P", "Pose3::LogmapDerivative, Logmap(T, H)"),
        "Sophus": ("J(-xi)^-1", "SE3::leftJacobianInverse(-x)"),
        "manif": ("J_r(tau)^-1", "manif Log(J)"),
        "jaxlie": ("J(-xi)^-1", "jaxlie.SE3.jlog"),
        "Ceres": ("diag(1, J(phi)^-1), phi = log C (Minus from the identity)", "QuaternionManifold::Minus"),
        "g2o": ("diag(C, w 1 + v^), [v, w] = q(C)", "toVectorMQT(T oplus d), by differences"),
    },
    "between Jacobians": {
        "sheet": ("H_j = J(e)^-1 Ad(Z^-1 T_i^-1), H_i = -H_j", "the sheet"),
        "GTSAM": ("H_j = J_r(e)^-1, H_i = -J_r(e)^-1 Ad(T_j^-1 T_i)", "BetweenFactorPose3.linearize"),
        "Sophus": ("H_j = J(-e)^-1, H_i = -J(-e)^-1 Ad(T_j^-1 T_i)", "SE3::leftJacobianInverse, Adj"),
        "manif": ("J_Y = J_r^-1, J_X = -J_r^-1 Ad(Y^-1 X)", "manif between(J), rminus(J)"),
        "jaxlie": ("H_j = jlog(E), H_i = -jlog(E) Ad(T_j^-1 T_i)", "jaxlie.SE3.jlog, adjoint"),
        "Ceres": (
            "H_i = [[-C_i^T, 2 C_i^T (p_j - p_i)^], [0, K]], H_j = [[C_i^T, 0], [0, -K]], K = 2 (w 1 + v^) C_i^T",
            "pose_graph_3d residual, by differences under the manifolds",
        ),
        "g2o": ("H_j = diag(C_E, w 1 + v^), H_i = -H_j D Ad(T_j^-1 T_i) D^-1", "EdgeSE3 (isometry3d_gradients.h)"),
    },
    "act Jacobians": {
        "sheet": ("d(Tp) = (Tp)^odot = [1, -(Tp)^]; dp: C", "the sheet: (T p)^odot"),
        "GTSAM": ("H_T = [-C p^, C], H_p = C", "Pose3::transformFrom(p, H1, H2)"),
        "Sophus": ("[C, -C p^], C", "T * p; Dx_this_mul_exp_x_at_0"),
        "manif": ("J_vout_m = [R, -R p^], J_vout_v = R", "manif act(v, J, J)"),
        "jaxlie": ("[C, -C p^], C", "jaxlie.SE3.apply"),
        "Ceres": ("[1, -2 (C p)^], C", "R(q) p + t under the manifolds"),
        "g2o": ("[C, -2 C p^], C", "Isometry3 * p under oplus"),
    },
    "covariance, information": {
        "sheet": ("identity", "the sheet"),
        "GTSAM": ("Sigma = M Sigma_g M^T, M = Ad(T) P; Omega = M^-T Omega_g M^-1", "Marginals (right, [omega, v])"),
        "Sophus": ("M = Ad(T)", "right, [v, omega]"),
        "manif": ("M = Ad(X)", "right, [v, omega]"),
        "jaxlie": ("M = Ad(T)", "right, [v, omega]"),
        "Ceres": ("M = [[1, 2 p^], [0, 2]]", "Covariance of the (p, q) blocks, tangent"),
        "g2o": (
            "pose: M = Ad(T) D^-1; an edge's information: Omega = D Omega_g2o D",
            "oplus; EdgeSE3 error [t, q_vec] ~ D e",
        ),
    },
}


def _make(row: str, name: str) -> Cell:
    formula, source = _TEXT[row][name]
    if row == "retraction" and name == "Ceres":
        check = _retraction_ceres
    elif row == "exp Jacobian" and name == "Ceres":

        def check() -> Verdict:
            documented, manifold = _run(name, _exp_jacobian), _ceres_manifold()
            return Verdict(max(documented.error, manifold.error), manifold.against)

    else:

        def check(row=row, name=name) -> Verdict:
            return _run(name, _CHECKS[row])

    return Cell(row, name, formula, source, check)


CELLS: tuple[Cell, ...] = tuple(_make(row, name) for row in ROWS for name in LIBRARY_NAMES)
"""Every cell, row by row, libraries in ``LIBRARY_NAMES`` order."""


def cell(row: str, library: str) -> Cell:
    """The cell at a row and a library."""
    for c in CELLS:
        if c.row == row and c.library == library:
            return c
    raise KeyError(f"no cell ({row!r}, {library!r})")


def _md(text: str) -> str:
    """Markdown-safe: the table's bars, emphasis stars and angle brackets escaped."""
    return text.replace("|", "\\|").replace("*", "\\*").replace("<", "&lt;").replace(">", "&gt;")


def markdown_table() -> str:
    """The table in Markdown: a row per item, a column per library; each cell 'formula<br>*source*'."""
    lines = ["| | " + " | ".join(LIBRARY_NAMES) + " |", "|---" * (len(LIBRARY_NAMES) + 1) + "|"]
    for row in ROWS:
        cells = [f"{_md(cell(row, n).formula)}<br>*{_md(cell(row, n).source)}*" for n in LIBRARY_NAMES]
        lines.append(f"| **{row}** | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def text_table(verdicts: dict[tuple[str, str], Verdict] | None = None) -> str:
    """The table as text, row by row; with verdicts, each cell's check (error, against what)."""
    out = []
    for row in ROWS:
        out.append(f"{row}:")
        for name in LIBRARY_NAMES:
            c = cell(row, name)
            out.append(f"  {name:<7} {c.formula}")
            out.append(f"          source: {c.source}")
            v = None if verdicts is None else verdicts.get((row, name))
            if v is not None:
                out.append(f"          check: {v.error:.1e} ({'pass' if v.passed else 'FAIL'}; {v.against})")
    return "\n".join(out) + "\n"
