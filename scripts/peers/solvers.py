"""One pose-graph solve per peer, each in its usual Levenberg-Marquardt setup, on arrays from an .npz file.

The problem arrives as posegraph reads the g2o file (``problem_arrays``):
``dim``; ``poses`` (n, d+1, d+1) world-frame vertex poses (the file's initial
guess; for files without VERTEX lines, posegraph's poses composed from the
edges); ``edge_i``, ``edge_j`` (m,) vertex indices; ``measured`` (m, d+1, d+1)
``Z = Ti^-1 Tj``; ``information`` (m, k, k) exactly as the file holds it (3D:
``[translation, rotation]`` rows, the order g2o, Ceres' example and posegraph
read it; 2D: ``[x, y, theta]``); ``gauge`` the vertex indices to hold fixed.

Every runner returns the optimised poses in the same world-frame 4x4 (3x3)
form, so that the caller can evaluate every result with one cost function
(GTSAM's).  Only numpy is imported at module level: each runner imports its
own library, so that a child process with only that library (e.g. mrob in an
interpreter of its own) can run it.

What each peer minimises (its usual setup; the caller re-evaluates with GTSAM's cost):

- ``g2o`` (g2opy, the g2o authors' binding): ``VertexSE3``/``EdgeSE3`` (2D:
  ``VertexSE2``/``EdgeSE2``), ``OptimizationAlgorithmLevenberg`` over
  ``BlockSolverSE3(LinearSolverEigenSE3)`` (g2opy has no CHOLMOD/CSparse),
  the file's information as g2o's reader takes it (EdgeSE3's rotation error is
  the quaternion's vector part, about half the angle), stopped by
  ``SparseOptimizerTerminateAction`` (relative chi2 gain below 1e-6, g2o's
  default) or after ``max_iters`` iterations.
- ``ceres`` (pyceres): the residual of Ceres' ``pose_graph_3d`` example
  (``[Ra^T (pb - pa) - p_ab, 2 vec(q_ab q_est^*)]``; 2D: ``pose_graph_2d``'s
  ``[R(ya)^T (pb - pa) - p_ab, wrap(yb - ya - y_ab)]``), whitened with
  ``U`` (``U^T U = Omega``), positions plus ``EigenQuaternionManifold``
  quaternions, ``SPARSE_NORMAL_CHOLESKY`` LM with Ceres' default tolerances.
  pyceres has no pose-graph cost in C++, so the residual and its analytic
  Jacobian are a Python ``CostFunction``: Ceres calls back into Python once
  per edge per evaluation, which is what a pyceres user gets.
- ``mrob``: ``FGraph`` with ``add_node_pose_3d``/``add_factor_2poses_3d``
  (2D: ``..._2d``), the information permuted into mrob's ``[rot, trans]``
  order as mrob's own g2o example does, ``solve(mrob.LM, max_iters)``.
  mrob's 3D residual is ``Ln(Ti Z Tj^-1)``, a world-frame error, so the file's
  information weighs a differently oriented error than in GTSAM.
- ``gtsam``: ``BetweenFactorPose3``/``Pose2`` from the file with a tight prior
  on each gauge pose, ``LevenbergMarquardtOptimizer`` with GTSAM's default
  ``LevenbergMarquardtParams`` (what ``gtsam.readG2o`` + LM gives a user).
- ``posegraph``: ``posegraph.solve(graph)`` (auto initialisation, posegraph
  backend in 3D, gtsam backend in 2D), or with ``init="file"``.
"""

from __future__ import annotations

import math
import time

import numpy as np

MAX_ITERS = 100
RUNNERS = ("posegraph", "posegraph-file", "gtsam", "g2o", "ceres", "mrob")


def problem_arrays(graph) -> dict[str, np.ndarray]:
    """The arrays of a posegraph PoseGraph that the runners take."""
    return {
        "dim": np.array(graph.dim),
        "poses": np.asarray(graph.poses, dtype=float),
        "edge_i": np.asarray(graph.edge_i, dtype=np.int64),
        "edge_j": np.asarray(graph.edge_j, dtype=np.int64),
        "measured": np.asarray(graph.measured, dtype=float),
        "information": np.asarray(graph.information, dtype=float),
        "gauge": np.asarray(graph.gauge_vertices(), dtype=np.int64),
    }


def _sqrt_information(information: np.ndarray) -> np.ndarray:
    """Upper-triangular U with U^T U = Omega, (m, k, k)."""
    return np.swapaxes(np.linalg.cholesky(information), -1, -2)


def _quaternion(c: np.ndarray) -> np.ndarray:
    """Unit quaternion [x, y, z, w] (w >= 0) of one rotation matrix (Shepperd's method)."""
    t = np.trace(c)
    if t > 0:
        s = 2.0 * math.sqrt(t + 1.0)
        q = [(c[2, 1] - c[1, 2]) / s, (c[0, 2] - c[2, 0]) / s, (c[1, 0] - c[0, 1]) / s, 0.25 * s]
    else:
        k = int(np.argmax(np.diag(c)))
        i, j = (k + 1) % 3, (k + 2) % 3
        s = 2.0 * math.sqrt(1.0 + c[k, k] - c[i, i] - c[j, j])
        q = [0.0, 0.0, 0.0, (c[j, i] - c[i, j]) / s]
        q[k] = 0.25 * s
        q[i] = (c[i, k] + c[k, i]) / s
        q[j] = (c[j, k] + c[k, j]) / s
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def _rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion [x, y, z, w]."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _se2(t: np.ndarray) -> tuple[float, float, float]:
    return float(t[0, 2]), float(t[1, 2]), math.atan2(t[1, 0], t[0, 0])


def _se2_matrix(x: float, y: float, theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


# ----------------------------------------------------------------------------- g2o ---


def run_g2o(data: dict, max_iters: int = MAX_ITERS) -> dict:
    import g2opy as g2o

    dim = int(data["dim"])
    t0 = time.perf_counter()
    opt = g2o.SparseOptimizer()
    if dim == 3:
        solver = g2o.BlockSolverSE3(g2o.LinearSolverEigenSE3())
    else:
        solver = g2o.BlockSolverSE2(g2o.LinearSolverEigenSE2())
    opt.set_algorithm(g2o.OptimizationAlgorithmLevenberg(solver))
    gauge = set(int(k) for k in data["gauge"])
    vertices = []
    for k, t in enumerate(data["poses"]):
        v = g2o.VertexSE3() if dim == 3 else g2o.VertexSE2()
        v.set_id(k)
        v.set_estimate(g2o.Isometry3d(t) if dim == 3 else g2o.SE2(*_se2(t)))
        v.set_fixed(k in gauge)
        opt.add_vertex(v)
        vertices.append(v)
    for a, b, z, w in zip(data["edge_i"], data["edge_j"], data["measured"], data["information"]):
        e = g2o.EdgeSE3() if dim == 3 else g2o.EdgeSE2()
        e.set_vertex(0, vertices[int(a)])
        e.set_vertex(1, vertices[int(b)])
        e.set_measurement(g2o.Isometry3d(z) if dim == 3 else g2o.SE2(*_se2(z)))
        e.set_information(w)
        opt.add_edge(e)
    stop = g2o.SparseOptimizerTerminateAction()
    stop.set_gain_threshold(1e-6)
    stop.set_max_iterations(max_iters)
    opt.add_post_iteration_action(stop)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    opt.initialize_optimization()
    iterations = opt.optimize(max_iters)
    solve = time.perf_counter() - t0
    if dim == 3:
        poses = np.stack([v.estimate().matrix() for v in vertices])
    else:
        poses = np.stack([_se2_matrix(*v.estimate().vector()) for v in vertices])
    why = "max iterations" if iterations >= max_iters else "chi2 gain below 1e-6, or no improving step"
    return {
        "poses": poses,
        "iterations": int(iterations),
        "time": solve,
        "build": build,
        "termination": why,
        "own_cost": float(opt.chi2()),
        "own_cost_note": "g2o chi2 = sum e^T Omega e",
    }


# --------------------------------------------------------------------------- Ceres ---


def _hat(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions [x, y, z, w]."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def _ceres_cost_classes():
    import pyceres

    eye3 = np.eye(3)

    class PoseGraph3dError(pyceres.CostFunction):
        """Ceres' pose_graph_3d residual on (p_a, q_a, p_b, q_b), quaternions [x, y, z, w]."""

        def __init__(self, z: np.ndarray, sqrt_information: np.ndarray) -> None:
            super().__init__()
            self.set_num_residuals(6)
            self.set_parameter_block_sizes([3, 4, 3, 4])
            self.p_m = z[:3, 3].copy()
            self.q_m = _quaternion(z[:3, :3])
            self.s = sqrt_information

        def Evaluate(self, parameters, residuals, jacobians):
            pa, qa, pb, qb = parameters
            ra_t = _rotation(qa).T
            d = pb - pa
            qb_conj = np.array([-qb[0], -qb[1], -qb[2], qb[3]])
            qd = _qmul(_qmul(self.q_m, qb_conj), qa)  # q_m * (qa^* qb)^*
            r = np.empty(6)
            r[:3] = ra_t @ d - self.p_m
            r[3:] = 2.0 * qd[:3]
            residuals[:] = self.s @ r
            if jacobians is None:
                return True
            m = qd[3] * eye3 + _hat(qd[:3])
            s_top, s_bot = self.s[:, :3], self.s[:, 3:]
            # Tangent Jacobians for R <- exp(theta^) R (Ceres' quaternion plus with theta = 2 delta).
            m_ra = m @ ra_t
            if jacobians[0] is not None:
                jacobians[0][:] = (-s_top @ ra_t).ravel()
            if jacobians[2] is not None:
                jacobians[2][:] = (s_top @ ra_t).ravel()
            for k, q, dtheta in ((1, qa, s_top @ (ra_t @ _hat(d)) + s_bot @ m_ra), (3, qb, -(s_bot @ m_ra))):
                if jacobians[k] is not None:
                    # d/d delta = 2 d/d theta; ambient = tangent @ PlusJacobian^T (PJ^T PJ = I).
                    x, y, z, w = q
                    pj = np.array([[w, z, -y], [-z, w, x], [y, -x, w], [-x, -y, -z]])
                    jacobians[k][:] = (2.0 * dtheta @ pj.T).ravel()
            return True

    class PoseGraph2dError(pyceres.CostFunction):
        """Ceres' pose_graph_2d residual on (x_a, x_b), each [x, y, yaw]."""

        def __init__(self, z: np.ndarray, sqrt_information: np.ndarray) -> None:
            super().__init__()
            self.set_num_residuals(3)
            self.set_parameter_block_sizes([3, 3])
            self.m = np.array(_se2(z))
            self.s = sqrt_information

        def Evaluate(self, parameters, residuals, jacobians):
            a, b = parameters
            c, s = math.cos(a[2]), math.sin(a[2])
            dx, dy = b[0] - a[0], b[1] - a[1]
            yaw = b[2] - a[2] - self.m[2]
            yaw = (yaw + math.pi) % (2.0 * math.pi) - math.pi
            r = np.array([c * dx + s * dy - self.m[0], -s * dx + c * dy - self.m[1], yaw])
            residuals[:] = self.s @ r
            if jacobians is None:
                return True
            if jacobians[0] is not None:
                ja = np.array([[-c, -s, -s * dx + c * dy], [s, -c, -c * dx - s * dy], [0.0, 0.0, -1.0]])
                jacobians[0][:] = (self.s @ ja).ravel()
            if jacobians[1] is not None:
                jb = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
                jacobians[1][:] = (self.s @ jb).ravel()
            return True

    return PoseGraph3dError, PoseGraph2dError


def run_ceres(data: dict, max_iters: int = MAX_ITERS, check_gradients: bool = False) -> dict:
    import pyceres

    cost3, cost2 = _ceres_cost_classes()
    dim = int(data["dim"])
    t0 = time.perf_counter()
    problem = pyceres.Problem()
    sqrt_info = _sqrt_information(data["information"])
    costs = []  # keep the Python cost objects alive
    if dim == 3:
        positions = [np.array(t[:3, 3]) for t in data["poses"]]
        quaternions = [_quaternion(t[:3, :3]) for t in data["poses"]]
        for a, b, z, s in zip(data["edge_i"], data["edge_j"], data["measured"], sqrt_info):
            cost = cost3(z, s)
            costs.append(cost)
            problem.add_residual_block(cost, None, [positions[a], quaternions[a], positions[b], quaternions[b]])
        for q in quaternions:
            problem.set_manifold(q, pyceres.EigenQuaternionManifold())
        for k in data["gauge"]:
            problem.set_parameter_block_constant(positions[k])
            problem.set_parameter_block_constant(quaternions[k])
    else:
        states = [np.array(_se2(t)) for t in data["poses"]]
        for a, b, z, s in zip(data["edge_i"], data["edge_j"], data["measured"], sqrt_info):
            cost = cost2(z, s)
            costs.append(cost)
            problem.add_residual_block(cost, None, [states[a], states[b]])
        for k in data["gauge"]:
            problem.set_parameter_block_constant(states[k])
    options = pyceres.SolverOptions()
    options.max_num_iterations = max_iters
    options.linear_solver_type = pyceres.LinearSolverType.SPARSE_NORMAL_CHOLESKY
    options.minimizer_progress_to_stdout = False
    options.check_gradients = check_gradients
    summary = pyceres.SolverSummary()
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    pyceres.solve(options, problem, summary)
    solve = time.perf_counter() - t0
    if dim == 3:
        poses = np.tile(np.eye(4), (len(positions), 1, 1))
        for k, (p, q) in enumerate(zip(positions, quaternions)):
            poses[k, :3, :3] = _rotation(q / np.linalg.norm(q))
            poses[k, :3, 3] = p
    else:
        poses = np.stack([_se2_matrix(*x) for x in states])
    return {
        "poses": poses,
        # Ceres counts its iteration 0 (the initial evaluation) among the successful steps.
        "iterations": int(summary.num_successful_steps + summary.num_unsuccessful_steps) - 1,
        "time": solve,
        "build": build,
        "own_cost": float(summary.final_cost),
        "own_cost_note": "Ceres 0.5 |r|^2 of its own residual",
        "termination": str(summary.termination_type).split(".")[-1] + ": " + summary.message,
    }


# ---------------------------------------------------------------------------- mrob ---

_SWAP6 = np.array([3, 4, 5, 0, 1, 2])


def run_mrob(data: dict, max_iters: int = MAX_ITERS) -> dict:
    import mrob

    dim = int(data["dim"])
    t0 = time.perf_counter()
    graph = mrob.FGraph()
    gauge = set(int(k) for k in data["gauge"])
    ids = []
    for k, t in enumerate(data["poses"]):
        mode = mrob.NODE_ANCHOR if k in gauge else mrob.NODE_STANDARD
        if dim == 3:
            ids.append(graph.add_node_pose_3d(mrob.SE3(np.ascontiguousarray(t)), mode))
        else:
            ids.append(graph.add_node_pose_2d(np.array(_se2(t)), mode))
    for a, b, z, w in zip(data["edge_i"], data["edge_j"], data["measured"], data["information"]):
        if dim == 3:
            w_mrob = np.ascontiguousarray(w[_SWAP6][:, _SWAP6])  # mrob's [rot, trans] order
            graph.add_factor_2poses_3d(mrob.SE3(np.ascontiguousarray(z)), ids[a], ids[b], w_mrob)
        else:
            graph.add_factor_2poses_2d(np.array(_se2(z)), ids[a], ids[b], np.ascontiguousarray(w))
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    iterations = graph.solve(mrob.LM, max_iters)
    solve = time.perf_counter() - t0
    state = graph.get_estimated_state()
    if dim == 3:
        poses = np.stack([np.asarray(x) for x in state])
    else:
        poses = np.stack([_se2_matrix(*np.ravel(x)) for x in state])
    return {
        "poses": poses,
        "iterations": int(iterations),
        "time": solve,
        "build": build,
        "own_cost": float(graph.chi2()),
        "own_cost_note": "mrob chi2 = 0.5 sum r^T W r, r = Ln(Ti Z Tj^-1)",
    }


# --------------------------------------------------------------------------- GTSAM ---


def _graph_from_arrays(data: dict):
    from posegraph.graph import PoseGraph

    n = data["poses"].shape[0]
    return PoseGraph(
        dim=int(data["dim"]),
        ids=np.arange(n),
        poses=data["poses"],
        edge_i=data["edge_i"],
        edge_j=data["edge_j"],
        measured=data["measured"],
        information=data["information"],
        fixed=tuple(int(k) for k in data["gauge"]),
    )


def run_gtsam(data: dict, max_iters: int = MAX_ITERS) -> dict:
    import gtsam

    from posegraph.bridge import from_values, to_gtsam

    graph = _graph_from_arrays(data)
    t0 = time.perf_counter()
    edges, values = to_gtsam(graph)
    factors = gtsam.NonlinearFactorGraph(edges)
    for k in data["gauge"]:
        key = int(k)
        if graph.dim == 3:
            factors.add(gtsam.PriorFactorPose3(key, values.atPose3(key), gtsam.noiseModel.Isotropic.Sigma(6, 1e-6)))
        else:
            factors.add(gtsam.PriorFactorPose2(key, values.atPose2(key), gtsam.noiseModel.Isotropic.Sigma(3, 1e-6)))
    params = gtsam.LevenbergMarquardtParams()
    params.setMaxIterations(max_iters)
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    opt = gtsam.LevenbergMarquardtOptimizer(factors, values, params)
    result = opt.optimize()
    solve = time.perf_counter() - t0
    return {
        "poses": from_values(graph, result),
        "iterations": int(opt.iterations()),
        "time": solve,
        "build": build,
        "own_cost": float(edges.error(result)),
        "own_cost_note": "GTSAM error",
    }


# ----------------------------------------------------------------------- posegraph ---


def run_posegraph(data: dict, init: str = "auto", dataset: str | None = None) -> dict:
    """posegraph.optimizer on the dataset as posegraph loads it (or on the arrays, without a name)."""
    from posegraph.io import datasets
    from posegraph.optimizer import solve

    graph = datasets.load(dataset) if dataset else _graph_from_arrays(data)
    r = solve(graph, backend="posegraph", init=init)
    return {
        "poses": r.poses,
        "iterations": int(r.iterations),
        "time": r.time_s,
        "build": 0.0,
        "own_cost": float(r.final_cost),
        "own_cost_note": "posegraph final_cost (GTSAM's convention)",
        "termination": r.termination,
        "init": r.init,
        "init_time": r.init_time_s,
    }


def run(name: str, data: dict, max_iters: int = MAX_ITERS, dataset: str | None = None) -> dict:
    """Run peer ``name`` (one of RUNNERS) on the problem arrays ``data`` (posegraph: on ``dataset``)."""
    if name == "posegraph":
        return run_posegraph(data, "auto", dataset)
    if name == "posegraph-file":
        return run_posegraph(data, "file", dataset)
    if name == "gtsam":
        return run_gtsam(data, max_iters)
    if name == "g2o":
        return run_g2o(data, max_iters)
    if name == "ceres":
        return run_ceres(data, max_iters)
    if name == "mrob":
        return run_mrob(data, max_iters)
    raise ValueError(f"unknown peer {name!r}: expected one of {', '.join(RUNNERS)}")
