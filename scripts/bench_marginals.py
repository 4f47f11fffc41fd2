"""Marginal covariances of every pose: posegraph against ``gtsam.Marginals``, side by side in one run.

For each graph (bundled: ``posegraph.load``), optimised once with ``posegraph.solve`` (defaults):

- posegraph: ``posegraph.marginals(graph, poses, chart="gtsam")``, every pose: the sheet's
  linearisation (batched numpy), GTSAM's COLAMD ordering and multifrontal elimination, one pass
  down the Bayes tree (``posegraph.uncertainty.tree``), the chart conversion (batched numpy);
  split into "linearise + eliminate" (``PoseMarginals(...)``) and "marginals" (``.covariances()``);
- GTSAM: its built-in ``BetweenFactorPose3`` graph at the same poses, the first pose held by a
  ``PriorFactorPose3`` of sigma 1e-8, ``gtsam.Marginals(graph, values)`` (linearise + eliminate)
  and ``marginalCovariance(key)`` for every key (GTSAM answers one key at a time: no call returns
  all marginals short of the dense joint of every variable);
- agreement: the largest relative Frobenius difference over the free poses, posegraph's gtsam chart
  against GTSAM's; on graphs of at most ``--dense-max`` poses also the barfoot chart against the
  dense ``(J^T J)^-1`` of the sheet's left Jacobians;
- ``--attribution``: GTSAM's own per-key ``marginalCovariance`` on posegraph's Bayes tree (one run),
  to show where the time goes (the one pass, not the linearisation).

Times are medians of ``--repeats`` runs (GTSAM: ``--gtsam-repeats``); wall clock, this machine.

    python scripts/bench_marginals.py [--graphs sphere2500 torus3D] [--repeats 5] [--gtsam-repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import gtsam
import numpy as np

import posegraph
from posegraph.bridge import to_gtsam
from posegraph.io.tables import markdown_table, table
from posegraph.optimizer import between_factors
from posegraph.uncertainty import PoseMarginals


def timed(fn, repeats: int) -> tuple[float, object]:
    """(median seconds, the last result) of ``repeats`` calls of fn()."""
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def ours(graph, poses) -> tuple[float, float, np.ndarray]:
    """(linearise + eliminate s, marginals s, covariances in the gtsam chart)."""
    start = time.perf_counter()
    pm = PoseMarginals(graph, poses)
    middle = time.perf_counter()
    cov = pm.covariances(chart="gtsam")
    return middle - start, time.perf_counter() - middle, cov


def gtsam_all(graph, poses) -> tuple[float, float, np.ndarray]:
    """(gtsam.Marginals s, per-key loop s, covariances) with GTSAM's built-in factors."""
    factors, values = to_gtsam(graph.with_poses(poses))
    key0 = int(graph.ids[0])
    factors.add(gtsam.PriorFactorPose3(key0, values.atPose3(key0), gtsam.noiseModel.Isotropic.Sigma(6, 1e-8)))
    keys = [int(k) for k in graph.ids]
    start = time.perf_counter()
    marginals = gtsam.Marginals(factors, values)
    middle = time.perf_counter()
    cov = np.stack([marginals.marginalCovariance(k) for k in keys])
    return middle - start, time.perf_counter() - middle, cov


def relative_error(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.linalg.norm(a - b, axis=(1, 2)) / np.linalg.norm(b, axis=(1, 2))).max())


def dense_error(graph, poses) -> float:
    """Barfoot chart against the dense (J^T J)^-1 of the sheet's left Jacobians (gauge columns removed)."""
    lin = between_factors(graph).linearize(poses)
    n, m = graph.num_vertices, graph.num_edges
    jac = np.zeros((m, 6, n, 6))
    for slot in (0, 1):
        jac[np.arange(m), :, lin.keys[:, slot], :] += lin.jacobians[:, slot]
    free = np.setdiff1d(np.arange(n), graph.gauge_vertices())
    jac = jac[:, :, free].reshape(6 * m, 6 * free.size)
    dense = np.einsum("iaib->iab", np.linalg.inv(jac.T @ jac).reshape(free.size, 6, free.size, 6))
    return relative_error(posegraph.marginals(graph, poses)[free], dense)


def attribution(graph, poses) -> float:
    """Seconds of GTSAM's per-key marginalCovariance over posegraph's own Bayes tree."""
    pm = PoseMarginals(graph, poses)
    start = time.perf_counter()
    for v in range(pm._count):
        pm._tree.marginalCovariance(v)
    return time.perf_counter() - start


def run(name: str, args: argparse.Namespace) -> list[object]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        graph = posegraph.load(name)
    poses = posegraph.solve(graph).poses
    ours(graph, poses)  # warm-up: imports, first LAPACK calls
    runs = [ours(graph, poses) for _ in range(args.repeats)]
    ours_lin = statistics.median(r[0] for r in runs)
    ours_marg = statistics.median(r[1] for r in runs)
    ours_total = statistics.median(r[0] + r[1] for r in runs)
    g_runs = [gtsam_all(graph, poses) for _ in range(args.gtsam_repeats)]
    g_lin = statistics.median(r[0] for r in g_runs)
    g_loop = statistics.median(r[1] for r in g_runs)
    g_total = statistics.median(r[0] + r[1] for r in g_runs)
    free = np.setdiff1d(np.arange(graph.num_vertices), graph.gauge_vertices())
    agree = relative_error(runs[-1][2][free], g_runs[-1][2][free])
    dense = dense_error(graph, poses) if graph.num_vertices <= args.dense_max else None
    extra = [round(attribution(graph, poses), 3)] if args.attribution else []
    print(f"{name}: done", flush=True)
    return [
        name,
        graph.num_vertices,
        graph.num_edges,
        round(ours_lin, 3),
        round(ours_marg, 3),
        round(ours_total, 3),
        round(g_lin, 3),
        round(g_loop, 3),
        round(g_total, 3),
        round(g_total / ours_total, 1),
        f"{agree:.1e}",
        "" if dense is None else f"{dense:.1e}",
        *extra,
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--graphs", nargs="+", default=["sphere2500", "torus3D"])
    parser.add_argument("--repeats", type=int, default=5, help="runs of posegraph per graph (median)")
    parser.add_argument("--gtsam-repeats", type=int, default=3, help="runs of GTSAM per graph (median)")
    parser.add_argument("--dense-max", type=int, default=200, help="dense (J^T J)^-1 check up to this many poses")
    parser.add_argument("--attribution", action="store_true", help="GTSAM's per-key loop on posegraph's tree")
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    headers = [
        "graph",
        "poses",
        "edges",
        "posegraph lin+elim s",
        "posegraph marginals s",
        "posegraph total s",
        "gtsam.Marginals s",
        "GTSAM per-key loop s",
        "GTSAM total s",
        "GTSAM / posegraph",
        "max rel diff (gtsam chart)",
        "barfoot vs dense",
    ]
    if args.attribution:
        headers.append("GTSAM per-key loop on posegraph's tree s")
    rows = [run(name, args) for name in args.graphs]
    print((markdown_table if args.markdown else table)(headers, rows))


if __name__ == "__main__":
    main()
