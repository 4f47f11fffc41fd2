"""Broken information matrices, read by each tool: the same graphs, every reading, one run.

Synthetic graphs with ground truth get cubicle.g2o's defect (cross terms at (z, roll) and
(z, pitch) on a third of the edges, large enough to make those matrices indefinite) and are
written as g2o files.  Each is then optimised as

- GTSAM: ``gtsam.readG2o`` (which builds the noise models through a Cholesky that fails on the
  broken matrices, silently) and its LM with default parameters from the file's poses;
- g2o: the matrices as given, g2o's LM from the file's poses (needs ``g2opy``, the bench extra);
- posegraph, each ``--information`` mode (clip, block-diagonal, isotropic = SE-Sync's reading),
  its default pipeline (chordal start when cheaper, its own LM).

Every result is scored the same way: translation and rotation RMSE of the poses against the
truth (the first pose is the truth's in every tool), and the cost under the clip reading.

    python scripts/bench_information.py [--poses 2500] [--markdown]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

import gtsam
import numpy as np

import posegraph
from posegraph.bridge import from_values
from posegraph.graph import information as inf
from posegraph.graph.synthetic import break_information, make_graph
from posegraph.io.g2o import params_to_information, write_g2o
from posegraph.io.tables import markdown_table, table
from posegraph.lie import so3

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers.solvers import problem_arrays, run_g2o


def errors(poses: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(translation RMSE in m, rotation RMSE in degrees) of poses (n, 4, 4) against the truth."""
    dt = poses[:, :3, 3] - truth[:, :3, 3]
    dr = so3.log(np.swapaxes(truth[:, :3, :3], 1, 2) @ poses[:, :3, :3])
    return float(np.sqrt(np.mean(np.sum(dt**2, 1)))), float(np.degrees(np.sqrt(np.mean(np.sum(dr**2, 1)))))


def gtsam_run(path: Path, graph: posegraph.PoseGraph) -> tuple[np.ndarray, float, str]:
    """GTSAM's reading and LM from the file's poses: (poses, time, how far its matrices are from the file's)."""
    start = time.perf_counter()
    factors, values = gtsam.readG2o(str(path), True)
    factors.add(gtsam.PriorFactorPose3(0, values.atPose3(0), gtsam.noiseModel.Isotropic.Sigma(6, 1e-6)))
    result = gtsam.LevenbergMarquardtOptimizer(factors, values, gtsam.LevenbergMarquardtParams()).optimize()
    spent = time.perf_counter() - start
    raw = params_to_information(graph.edge_tags, graph.edge_params[:, 7:], 3)
    worst = 1.0
    for k in graph.repaired[:200].tolist():  # the models GTSAM built for the broken edges
        r = factors.at(k).noiseModel().R()
        built = r.T @ r
        p = np.array([3, 4, 5, 0, 1, 2])  # GTSAM's order [omega, v]
        worst = max(worst, np.linalg.eigvalsh(built)[-1] / np.linalg.eigvalsh(raw[k][np.ix_(p, p)])[-1])
    return from_values(graph, result), spent, f"largest eigenvalue up to {worst:.3g}x the file's"


def rows_for(shape: str, n: int, directory: Path) -> list[list[object]]:
    synthetic = make_graph(shape, n, seed=11)
    broken = break_information(synthetic.graph, fraction=1 / 3, seed=12)
    path = directory / f"{shape}-broken.g2o"
    write_g2o(broken, path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        graphs = {mode: posegraph.load(path, information=mode) for mode in ("clip", "block-diagonal", "isotropic")}
    clip = graphs["clip"]
    label = f"{shape} {clip.num_vertices} ({clip.repaired.size} of {clip.num_edges} broken)"
    rows = []

    def row(tool: str, reading: str, poses: np.ndarray, spent: float) -> None:
        t_err, r_err = errors(poses, synthetic.truth)
        cost = posegraph.optimizer.graph_cost(clip, poses)
        rows.append([label, tool, reading, f"{cost:.6f}", f"{t_err:.4f}", f"{r_err:.4f}", f"{spent:.2f}"])

    poses, spent, how = gtsam_run(path, clip)
    row("GTSAM readG2o + LM", f"Cholesky of the broken matrices fails silently: {how}", poses, spent)
    try:
        data = problem_arrays(clip)
        data["information"] = params_to_information(clip.edge_tags, clip.edge_params[:, 7:], 3)
        g2o = run_g2o(data)
        row("g2o LM", "as given (indefinite)", g2o["poses"], g2o["time"])
    except ImportError:
        rows.append([label, "g2o LM", "g2opy not installed", "", "", "", ""])
    for mode, graph in graphs.items():
        result = posegraph.solve(graph)
        reading = {"clip": "clip (default)", "block-diagonal": "block-diagonal", "isotropic": "isotropic (SE-Sync)"}
        row("posegraph", reading[mode], result.poses, result.time_s)
    assert inf.diagnose(clip.information).ok
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--poses", type=int, default=2500, help="poses of the sphere graph (the grid: 1/2)")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table (for docs/)")
    args = parser.parse_args()
    headers = ["graph", "tool", "information read as", "cost (clip)", "trans RMSE m", "rot RMSE deg", "time s"]
    with tempfile.TemporaryDirectory() as tmp:
        rows = rows_for("sphere", args.poses, Path(tmp)) + rows_for("grid", args.poses // 2, Path(tmp))
    print((markdown_table if args.markdown else table)(headers, rows, "<<<>>>>"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
