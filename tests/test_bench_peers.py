"""The peer benchmarks' conversions (scripts/peers): each peer, converted, agrees with posegraph.

Peers are optional (``pip install ".[bench]"``); a test whose peer is not
installed is skipped.  The child-process machinery is tested with posegraph
and GTSAM, which are always there.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"
sys.path.insert(0, str(SCRIPTS))

from peers import lie, report, solvers  # noqa: E402

from posegraph.bridge import gtsam_cost  # noqa: E402
from posegraph.io import datasets  # noqa: E402
from posegraph.lie import se3  # noqa: E402
from posegraph.lie.numerical import numerical_jacobian  # noqa: E402

# generic angles (0.2 to 2.4 rad): conventions, not accuracy, are under test here
XI = np.array([[1.5, -2.0, 0.7, 0.3, -0.4, 0.9], [-3.0, 0.5, 2.0, -1.2, 0.8, 1.9], [0.2, 0.1, -0.3, 0.1, 0.2, -0.1]])


def _library(name: str):
    module = {
        "jaxlie": "jaxlie",
        "Sophus": "sophuspy",
        "pytransform3d": "pytransform3d",
        "pytransform3d (batched)": "pytransform3d",
        "GTSAM Pose3": "gtsam",
    }
    if name in module:
        pytest.importorskip(module[name])
    works, why = lie.probe(name, sys.executable)
    if not works:  # sophuspy 1.2.0 under numpy 2
        pytest.skip(f"{name}: {why}")
    return lie.FACTORIES[name]()


@pytest.mark.parametrize("name", list(lie.FACTORIES))
def test_lie_adapters_match_posegraph(name: str) -> None:
    lib = _library(name)
    for xi in XI:
        t = se3.exp(xi)
        np.testing.assert_allclose(lib.exp(xi), t, atol=1e-12)
        np.testing.assert_allclose(lib.log(t), xi, atol=1e-10)
        for key, ours in (
            ("left_jacobian", se3.left_jacobian(xi)),
            ("left_jacobian_inv", se3.left_jacobian_inv(xi)),
            ("q_matrix", se3.q_matrix(xi)),
        ):
            fn = lib.function(key)
            if fn is not None:
                np.testing.assert_allclose(fn(xi), ours, atol=1e-10, err_msg=f"{name} {key}")


def _numeric_jacobian(cost, params, k, plus, dim):
    """Numerical Jacobian of the residual of ``cost`` along the tangent of parameter block k."""

    def residual(d):
        p = [x.copy() for x in params]
        p[k] = plus(params[k], d)
        r = np.zeros(cost.num_residuals())
        cost.Evaluate(p, r, None)
        return r

    return numerical_jacobian(residual, np.zeros(dim))


def test_ceres_cost_jacobians() -> None:
    pytest.importorskip("pyceres")
    cost3, cost2 = solvers._ceres_cost_classes()
    rng = np.random.default_rng(3)
    a, b, z = (se3.exp(np.r_[rng.normal(size=3), 0.5 * rng.normal(size=3)]) for _ in range(3))
    m = rng.normal(size=(6, 6))
    s = np.linalg.cholesky(m @ m.T + np.eye(6)).T
    cost = cost3(z, s)
    params = [a[:3, 3].copy(), solvers._quaternion(a[:3, :3]), b[:3, 3].copy(), solvers._quaternion(b[:3, :3])]

    def quat_plus(q, d):  # Ceres' (Eigen)QuaternionManifold: [cos|d|, sin|d| d/|d|] * q
        n = np.linalg.norm(d)
        dq = np.r_[np.sin(n) / n * d, np.cos(n)] if n > 0 else np.r_[0, 0, 0, 1.0]
        return solvers._qmul(dq, q)

    jac = [np.zeros(6 * k) for k in (3, 4, 3, 4)]
    cost.Evaluate(params, np.zeros(6), jac)
    for k, dim in ((0, 3), (1, 3), (2, 3), (3, 3)):
        quat = k in (1, 3)
        plus = quat_plus if quat else (lambda p, d: p + d)
        ambient = jac[k].reshape(6, 4 if quat else 3)
        tangent = ambient
        if quat:
            x, y, z, w = params[k]
            tangent = ambient @ np.array([[w, z, -y], [-z, w, x], [y, -x, w], [-x, -y, -z]])  # Ceres' PlusJacobian
        np.testing.assert_allclose(tangent, _numeric_jacobian(cost, params, k, plus, dim), atol=1e-6)
    # 2D
    cost = cost2(np.array([[np.cos(0.4), -np.sin(0.4), 1.0], [np.sin(0.4), np.cos(0.4), -2.0], [0, 0, 1]]), s[:3, :3])
    params = [np.array([0.3, -0.2, 0.9]), np.array([1.1, 0.4, -2.8])]
    jac = [np.zeros(9), np.zeros(9)]
    cost.Evaluate(params, np.zeros(3), jac)
    for k in (0, 1):
        np.testing.assert_allclose(
            jac[k].reshape(3, 3), _numeric_jacobian(cost, params, k, lambda p, d: p + d, 3), atol=1e-6
        )


def test_g2o_reads_the_problem_as_its_own_reader_would() -> None:
    pytest.importorskip("g2opy")
    graph = datasets.load("tinyGrid3D")
    data = solvers.problem_arrays(graph)
    out = solvers.run_g2o(data, max_iters=0)
    # g2o's chi2: sum e^T Omega e with e = [t, q.vec] of Z^-1 Ti^-1 Tj (q with w >= 0)
    total = 0.0
    for a, b, z, w in zip(data["edge_i"], data["edge_j"], data["measured"], data["information"]):
        e_t = np.linalg.inv(z) @ np.linalg.inv(data["poses"][a]) @ data["poses"][b]
        e = np.r_[e_t[:3, 3], solvers._quaternion(e_t[:3, :3])[:3]]
        total += e @ w @ e
    assert out["own_cost"] == pytest.approx(total, rel=1e-12)
    np.testing.assert_allclose(out["poses"], graph.poses, atol=1e-12)


def test_child_runs_posegraph_and_gtsam(tmp_path: Path) -> None:
    graph = datasets.load("tinyGrid3D")
    npz = tmp_path / "g.npz"
    np.savez(npz, **solvers.problem_arrays(graph))
    costs = {}
    for peer in ("posegraph", "gtsam"):
        out = tmp_path / f"{peer}.npy"
        job = {"peer": peer, "npz": str(npz), "out": str(out), "dataset": "tinyGrid3D"}
        proc = subprocess.run(
            [sys.executable, str(SCRIPTS / "peers" / "child.py"), json.dumps(job)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 0, proc.stderr
        stats = json.loads(proc.stdout.strip().splitlines()[-1])
        assert stats["peak_mib"] >= stats["base_mib"] > 0
        costs[peer] = gtsam_cost(graph.with_poses(np.load(out)))
        assert costs[peer] == pytest.approx(stats["own_cost"], rel=1e-9)
    assert costs["posegraph"] == pytest.approx(9.31390953, rel=1e-7)
    assert costs["gtsam"] == pytest.approx(9.31390953, rel=1e-7)


def test_write_section_replaces_only_its_own(tmp_path: Path) -> None:
    doc = tmp_path / "b.md"
    report.write_section("one", "first", doc)
    report.write_section("two", "second", doc)
    report.write_section("one", "first again", doc)
    text = doc.read_text()
    assert text.startswith("# Benchmarks")
    assert "first again" in text and "second" in text and "first\n" not in text
    assert text.index("first again") < text.index("second")
