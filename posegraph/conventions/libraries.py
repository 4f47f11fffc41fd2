"""Each library's own pose operations, in its own coordinates, for checking the formulas table.

A ``Library`` gives, for 4x4 poses in and out: ``exp``/``log`` (its coordinates at the identity),
``retract``/``local`` (its perturbation and local coordinates), ``between_error`` and ``act`` (on a
point), and the analytic Jacobians it offers (``None`` where it has none).  Where the package is
importable (gtsam always; jaxlie, pyceres, g2opy when installed) the operations are the library's;
otherwise (and for Sophus and manif, whose Python packages are not usable here) they are its
documented definitions, written here from the documentation with ``posegraph.lie``'s primitives
and quaternion products of their own, independently of ``posegraph.conventions.charts``.
"""

from __future__ import annotations

import importlib
import importlib.metadata
from dataclasses import dataclass
from functools import cache

import numpy as np

from ..lie import rotations, se3, so3

__all__ = [
    "Library",
    "LIBRARIES",
    "SOPHUSPY_CRASHES",
    "MANIFPY_ABSENT",
    "library",
    "quaternion_product",
    "ceres_plus_jacobian",
    "ceres_plus_step",
]


def quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of quaternions [x, y, z, w] (..., 4)."""
    av, aw, bv, bw = a[..., :3], a[..., 3:], b[..., :3], b[..., 3:]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv), aw * bw - np.sum(av * bv, -1, keepdims=True)], -1)


def _conjugate(q: np.ndarray) -> np.ndarray:
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


@cache
def _version(module: str) -> str | None:
    """The installed version of a package that imports cleanly, else None."""
    try:
        importlib.import_module(module)
    except Exception:  # an import that fails in any way (a crash included): not usable
        return None
    dist = {"g2opy": "g2opy", "pyceres": "pyceres", "jaxlie": "jaxlie", "gtsam": "gtsam"}.get(module, module)
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "installed"


@dataclass(frozen=True)
class Library:
    """A column of the table: its name, the chart that models it, the package that provides it (None:
    documentation only), and why the package is not used when it is not."""

    name: str
    chart: str
    module: str | None = None
    absent: str = "library not installed"

    @property
    def version(self) -> str | None:
        return None if self.module is None else _version(self.module)

    @property
    def against(self) -> str:
        """What the checks of this column ran against."""
        v = self.version
        return f"{self.module} {v}" if v else f"documented formula, {self.absent}"

    # -- the documented definitions (the sheet's conventions unless a subclass says otherwise) --
    def exp(self, d: np.ndarray) -> np.ndarray:
        return se3.exp(d)

    def log(self, t: np.ndarray) -> np.ndarray:
        return se3.log(t)

    def retract(self, t: np.ndarray, d: np.ndarray) -> np.ndarray:
        return self.exp(d) @ t

    def local(self, t: np.ndarray, t2: np.ndarray) -> np.ndarray:
        return self.log(t2 @ se3.inverse(t))

    def between_error(self, ti: np.ndarray, tj: np.ndarray, z: np.ndarray) -> np.ndarray:
        return self.log(se3.inverse(ti @ z) @ tj)

    def act(self, t: np.ndarray, p: np.ndarray) -> np.ndarray:
        return t[:3, :3] @ p + t[:3, 3]

    def exp_jacobian(self, xi: np.ndarray) -> np.ndarray | None:
        return None

    def log_jacobian(self, t: np.ndarray) -> np.ndarray | None:
        return None

    def between_jacobians(self, ti, tj, z) -> tuple[np.ndarray, np.ndarray] | None:
        return None

    def act_jacobians(self, t: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        return None


class _Sheet(Library):
    """posegraph.lie, the sheet's formulas: left, [rho, phi]."""

    def exp_jacobian(self, xi):
        return se3.left_jacobian(xi)

    def log_jacobian(self, t):
        return se3.left_jacobian_inv(se3.log(t))

    def between_jacobians(self, ti, tj, z):
        m = se3.inverse(ti @ z)
        h = se3.left_jacobian_inv(se3.log(m @ tj)) @ se3.adjoint(m)
        return -h, h

    def act_jacobians(self, t, p):
        q = self.act(t, p)
        return se3.odot(np.r_[q, 1.0])[:3], t[:3, :3]


class _Right(Library):
    """Right perturbation, [v, omega] (Sophus, manif, jaxlie documented): T <- T exp(d^)."""

    def retract(self, t, d):
        return t @ self.exp(d)

    def local(self, t, t2):
        return self.log(se3.inverse(t) @ t2)


class _Sophus(_Right):
    """Sophus SE3 (se3.hpp): exp/log of [upsilon, omega]; leftJacobian(x) = J(x), so the right one is J(-x)."""

    def exp_jacobian(self, xi):
        return se3.left_jacobian(-xi)  # SE3::leftJacobian(-x)

    def log_jacobian(self, t):
        return se3.left_jacobian_inv(-se3.log(t))  # SE3::leftJacobianInverse(-log(T))

    def act_jacobians(self, t, p):  # d (T exp(d) p) = C (d_v + d_w x p)
        c = t[:3, :3]
        return np.hstack([c, -c @ so3.hat(p)]), c


class _Manif(_Sophus):
    """manif SE3 (Sola et al., A micro Lie theory): Exp with J_r, Log with J_r^-1, between with
    J_X = -Ad(Y^-1 X), J_Y = 1, act with [R, -R p^]."""

    def between_jacobians(self, ti, tj, z):
        e_pose = se3.inverse(ti @ z) @ tj
        jr_inv = se3.left_jacobian_inv(-se3.log(e_pose))
        return -jr_inv @ se3.adjoint(se3.inverse(tj) @ ti), jr_inv


class _Gtsam(Library):
    """gtsam.Pose3: right, [omega, v]; Expmap/Logmap with their derivatives, BetweenFactorPose3, transformFrom."""

    def exp(self, d):
        import gtsam

        return gtsam.Pose3.Expmap(np.asarray(d, dtype=float)).matrix()

    def log(self, t):
        import gtsam

        return gtsam.Pose3.Logmap(gtsam.Pose3(t))

    def retract(self, t, d):
        import gtsam

        return gtsam.Pose3(t).retract(np.asarray(d, dtype=float)).matrix()

    def local(self, t, t2):
        import gtsam

        return gtsam.Pose3(t).localCoordinates(gtsam.Pose3(t2))

    def between_error(self, ti, tj, z):
        import gtsam

        return gtsam.Pose3(z).localCoordinates(gtsam.Pose3(ti).between(gtsam.Pose3(tj)))

    def act(self, t, p):
        import gtsam

        return gtsam.Pose3(t).transformFrom(np.asarray(p, dtype=float))

    def exp_jacobian(self, xi):
        import gtsam

        h = np.zeros((6, 6), order="F")
        gtsam.Pose3.Expmap(np.asarray(xi, dtype=float), h)
        return h

    def log_jacobian(self, t):
        import gtsam

        h = np.zeros((6, 6), order="F")
        gtsam.Pose3.Logmap(gtsam.Pose3(t), h)
        return h

    def between_jacobians(self, ti, tj, z):
        import gtsam

        factor = gtsam.BetweenFactorPose3(1, 2, gtsam.Pose3(z), gtsam.noiseModel.Unit.Create(6))
        values = gtsam.Values()
        values.insert(1, gtsam.Pose3(ti))
        values.insert(2, gtsam.Pose3(tj))
        a, _ = factor.linearize(values).jacobian()
        return a[:, :6], a[:, 6:]

    def act_jacobians(self, t, p):
        import gtsam

        h_t, h_p = np.zeros((3, 6), order="F"), np.zeros((3, 3), order="F")
        gtsam.Pose3(t).transformFrom(np.asarray(p, dtype=float), h_t, h_p)
        return h_t, h_p


class _Jaxlie(_Right):
    """jaxlie.SE3 (float64): exp/log of [v, omega], manifold.rplus/rminus, jlog = J_r^-1, apply."""

    @staticmethod
    def _jl():
        import jax

        jax.config.update("jax_enable_x64", True)
        import jaxlie

        return jaxlie

    def exp(self, d):
        return np.asarray(self._jl().SE3.exp(np.asarray(d, dtype=float)).as_matrix())

    def log(self, t):
        return np.asarray(self._jl().SE3.from_matrix(t).log())

    def retract(self, t, d):
        jl = self._jl()
        return np.asarray(jl.manifold.rplus(jl.SE3.from_matrix(t), np.asarray(d, dtype=float)).as_matrix())

    def local(self, t, t2):
        jl = self._jl()
        return np.asarray(jl.manifold.rminus(jl.SE3.from_matrix(t), jl.SE3.from_matrix(t2)))

    def act(self, t, p):
        return np.asarray(self._jl().SE3.from_matrix(t).apply(np.asarray(p, dtype=float)))

    def log_jacobian(self, t):
        return np.asarray(self._jl().SE3.from_matrix(t).jlog())


class _Ceres(Library):
    """Ceres: Euclidean p and QuaternionManifold q (documented Plus: [cos|d|, sin|d| d/|d|] * q, Minus:
    atan2(|u|, w) u/|u| of y * x^-1); the residual of examples/slam/pose_graph_3d."""

    @staticmethod
    def _pq(t):
        return t[:3, 3], rotations.matrix_to_quaternion(t[:3, :3])

    @staticmethod
    def _pose(p, q):
        return rotations.homogeneous(rotations.quaternion_to_matrix(q / np.linalg.norm(q)), p)

    def retract(self, t, d):
        p, q = self._pq(t)
        n = np.linalg.norm(d[3:])
        q_delta = np.r_[d[3:] * (np.sin(n) / n if n > 0 else 1.0), np.cos(n)]
        return self._pose(p + d[:3], quaternion_product(q_delta, q))

    def local(self, t, t2):
        (p, q), (p2, q2) = self._pq(t), self._pq(t2)
        u = quaternion_product(q2, _conjugate(q))
        n = np.linalg.norm(u[:3])
        return np.r_[p2 - p, u[:3] * (np.arctan2(n, u[3]) / n if n > 0 else 0.0)]

    def exp(self, d):
        return self.retract(np.eye(4), d)

    def log(self, t):
        return self.local(np.eye(4), t)

    def between_error(self, ti, tj, z):
        (pa, qa), (pb, qb), (pz, qz) = self._pq(ti), self._pq(tj), self._pq(z)
        q_ab = quaternion_product(_conjugate(qa), qb)
        p_ab = rotations.quaternion_to_matrix(qa).T @ (pb - pa)
        delta = quaternion_product(qz, _conjugate(q_ab))
        delta = -delta if delta[3] < 0 else delta  # the stored quaternions' hemisphere: w >= 0
        return np.r_[p_ab - pz, 2.0 * delta[:3]]


class _G2o(Library):
    """g2o VertexSE3 / EdgeSE3 (documented: fromVectorMQT, T <- T * fromVectorMQT(d), toVectorMQT)."""

    def exp(self, d):
        v = np.asarray(d[3:], dtype=float)
        q = np.r_[v, np.sqrt(1.0 - v @ v)]
        return rotations.homogeneous(rotations.quaternion_to_matrix(q), np.asarray(d[:3], dtype=float))

    def log(self, t):
        return np.r_[t[:3, 3], rotations.matrix_to_quaternion(t[:3, :3])[:3]]

    def retract(self, t, d):
        return t @ self.exp(d)

    def local(self, t, t2):
        return self.log(se3.inverse(t) @ t2)


class _G2opy(_G2o):
    """g2opy: VertexSE3.oplus, set/get_minimal_estimate_data (fromVectorMQT/toVectorMQT), EdgeSE3's
    computeError.  (EdgeSE3.linearize_oplus is not called: outside an optimiser's Jacobian workspace
    g2opy 2.3 crashes in it.)"""

    def _vertex(self, t):
        import g2opy as g2o

        v = g2o.VertexSE3()
        v.set_estimate(g2o.Isometry3d(np.ascontiguousarray(t, dtype=float)))
        return v

    def exp(self, d):
        import g2opy as g2o

        v = g2o.VertexSE3()
        v.set_minimal_estimate_data(np.asarray(d, dtype=float))
        return v.estimate().matrix()

    def log(self, t):
        return np.asarray(self._vertex(t).get_minimal_estimate_data())

    def retract(self, t, d):
        v = self._vertex(t)
        v.oplus(np.ascontiguousarray(d, dtype=float))
        return v.estimate().matrix()

    def _edge(self, ti, tj, z):
        import g2opy as g2o

        e = g2o.EdgeSE3()
        e.set_vertex(0, self._vertex(ti))
        e.set_vertex(1, self._vertex(tj))
        e.set_measurement(g2o.Isometry3d(np.ascontiguousarray(z, dtype=float)))
        e.set_information(np.eye(6))
        return e

    def between_error(self, ti, tj, z):
        e = self._edge(ti, tj, z)
        e.compute_error()
        return np.asarray(e.error)


SOPHUSPY_CRASHES = "sophuspy 1.2.0 crashes (segfault in SE3.exp) under numpy 2: not used"
MANIFPY_ABSENT = "manifpy has no wheel on PyPI (conda only): not installed"

LIBRARIES: dict[str, Library] = {
    lib.name: lib
    for lib in (
        _Sheet("sheet", "barfoot", "posegraph"),
        _Gtsam("GTSAM", "gtsam", "gtsam"),
        _Sophus("Sophus", "sophus", None, SOPHUSPY_CRASHES),
        _Manif("manif", "sophus", None, MANIFPY_ABSENT),
        _Jaxlie("jaxlie", "sophus", "jaxlie"),
        _Ceres("Ceres", "ceres", "pyceres"),
        _G2opy("g2o", "g2o", "g2opy"),
    )
}
"""The table's columns, in order."""
_DOCUMENTED = {"jaxlie": _Right("jaxlie", "sophus", "jaxlie"), "g2o": _G2o("g2o", "g2o", "g2opy")}


def library(name: str) -> Library:
    """The column's Library: its package's operations when importable, else its documented definitions."""
    lib = LIBRARIES[name]
    if lib.module is not None and lib.version is None and name in _DOCUMENTED:
        return _DOCUMENTED[name]
    return lib


def _ceres_order(q_xyzw: np.ndarray) -> np.ndarray:
    """[x, y, z, w] -> Ceres' QuaternionManifold order [w, x, y, z]."""
    return np.r_[q_xyzw[3], q_xyzw[:3]]


def _ceres_problem(x: np.ndarray, target: np.ndarray):
    """A pyceres Problem with one quaternion block x ([w, x, y, z], QuaternionManifold) and the residual
    x - target (ambient Jacobian 1): its tangent Jacobian is the manifold's PlusJacobian."""
    import pyceres

    class _Difference(pyceres.CostFunction):
        def __init__(self) -> None:
            super().__init__()
            self.set_num_residuals(4)
            self.set_parameter_block_sizes([4])

        def Evaluate(self, parameters, residuals, jacobians):
            residuals[:] = parameters[0] - target
            if jacobians is not None and jacobians[0] is not None:
                jacobians[0][:] = np.eye(4).ravel()
            return True

    problem = pyceres.Problem()
    problem.add_residual_block(_Difference(), None, [x])
    problem.set_manifold(x, pyceres.QuaternionManifold())
    return problem


def _dense(m) -> np.ndarray:
    out = np.zeros((m.num_rows, m.num_cols))
    rows, cols, values = np.asarray(m.rows), np.asarray(m.cols), np.asarray(m.values)
    for r in range(m.num_rows):
        out[r, cols[rows[r] : rows[r + 1]]] = values[rows[r] : rows[r + 1]]
    return out


def ceres_plus_jacobian(q_xyzw: np.ndarray) -> np.ndarray:
    """pyceres: QuaternionManifold's PlusJacobian (4, 3) at q ([w, x, y, z] rows), read from
    ``Problem.evaluate_jacobian`` of the residual x - target."""
    x = _ceres_order(np.asarray(q_xyzw, dtype=float)).copy()
    return _dense(_ceres_problem(x, np.zeros(4)).evaluate_jacobian())


def ceres_plus_step(q_xyzw: np.ndarray, target_xyzw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """pyceres: one Gauss-Newton step (LM, trust region 1e16) of x - target from x = q: (the tangent
    step delta = P^+ (target - q), P the PlusJacobian; the quaternion Ceres moved to, [x, y, z, w])."""
    import pyceres

    x = _ceres_order(np.asarray(q_xyzw, dtype=float)).copy()
    target = _ceres_order(np.asarray(target_xyzw, dtype=float))
    problem = _ceres_problem(x, target)
    plus = _dense(problem.evaluate_jacobian())
    delta = np.linalg.lstsq(plus, target - x, rcond=None)[0]
    options = pyceres.SolverOptions()
    options.max_num_iterations = 1
    options.initial_trust_region_radius = 1e16
    options.max_trust_region_radius = 1e16
    options.min_lm_diagonal = 1e-32
    options.linear_solver_type = pyceres.LinearSolverType.DENSE_QR
    options.logging_type = pyceres.LoggingType.SILENT
    pyceres.solve(options, problem, pyceres.SolverSummary())
    return delta, np.r_[x[1:], x[0]]
