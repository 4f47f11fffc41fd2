"""False loop closures: posegraph's GNC against GTSAM's GncOptimizer and robust losses, one run side by side.

For each graph, rate and seed: false loop closures between random pose pairs (not consecutive), with
random relative poses (uniform rotations, translations uniform in the graph's extent) and the
information of randomly drawn true loop closures, ``rate`` times the number of true loop closures.
Every method starts as ``--init`` says (default ``auto``: posegraph's GNC from the file's poses or its
robust chordal guess, the lower TLS cost; GTSAM's GNC and the robust losses from the file's poses, as
``solve`` does for GTSAM's GNC: a chordal guess over every edge would carry the outliers) and is
judged against the outlier-free optimum (``solve(graph)``):

- precision and recall of the rejected set (GNC: final weight < 0.5; Huber and Cauchy: robust weight
  at the result < 0.5) against the injected edges;
- the cost of the true edges at the result relative to the outlier-free optimum, ``(c - c*) / c*``;
- the translation RMSE of the poses against the outlier-free optimum after a rigid alignment;
- time (s) and iterations (GNC: outer stages; LM: iterations).

Methods: ``pg-gnc`` (posegraph's GNC, 3D), ``gtsam-gnc`` (GTSAM's GncLMOptimizer, TLS, the same known
inliers and threshold), ``gtsam-huber`` / ``gtsam-cauchy`` (GTSAM LM), ``pg-huber`` / ``pg-cauchy``
(posegraph's LM, 3D); Huber and Cauchy at ``k = sqrt(chi2_inv(0.99, dof))``, the GNC threshold's root.
On 2D graphs posegraph hands GNC and robust losses to GTSAM, so only the GTSAM rows are run.

    python scripts/bench_outliers.py [--graphs a,b] [--rates 0.1,0.3] [--seeds 3] [--threshold C2] [--json F] [--plot F]
    python scripts/bench_outliers.py --write smallGrid3D:0.3:0 OUT.g2o   # one graph with its false edges
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings

import numpy as np

from posegraph.graph.synthetic import add_false_loop_closures, loop_closure_edges

GRAPHS_3D = ("sphere2500", "torus3D", "parking-garage", "smallGrid3D")
GRAPHS_2D = ("intel", "city10000", "manhattan")
RATES = (0.1, 0.3, 0.5, 0.7)
METHODS_3D = ("pg-gnc", "gtsam-gnc", "gtsam-huber", "gtsam-cauchy", "pg-huber", "pg-cauchy")
METHODS_2D = ("gtsam-gnc", "gtsam-huber", "gtsam-cauchy")


def rigid_rmse(est: np.ndarray, ref: np.ndarray) -> float:
    """Translation RMSE of positions est (n, d) against ref (n, d) after the best rigid alignment (Kabsch)."""
    a, b = est - est.mean(0), ref - ref.mean(0)
    u, _, vt = np.linalg.svd(a.T @ b)
    s = np.eye(a.shape[1])
    s[-1, -1] = np.sign(np.linalg.det(u @ vt))
    rot = (u @ s @ vt).T
    return float(np.sqrt(np.mean(np.sum((a @ rot.T - b) ** 2, axis=1))))


def robust_rejected(graph, poses: np.ndarray, loss) -> np.ndarray:
    """Edges whose robust weight at the poses is below 0.5."""
    from posegraph.optimizer.gnc import edge_r2

    return np.flatnonzero(loss.weight(np.sqrt(edge_r2(graph, poses))) < 0.5)


def run_method(method: str, graph, init: str, threshold: float | None = None):
    """(result, rejected edge indices) of one method; ``threshold``: GNC's c2 (None: the chi-square default)."""
    from factors.loss import Cauchy, Huber
    from posegraph.optimizer import GncParams, solve
    from posegraph.optimizer.gnc import default_threshold

    k = float(np.sqrt(default_threshold(graph.dim)))
    backend = "posegraph" if method.startswith("pg-") else "gtsam"
    kind = method.split("-", 1)[1]
    if kind == "gnc":
        result = solve(graph, backend=backend, init=init, gnc=GncParams(threshold=threshold))
        return result, result.robust.rejected
    loss = Huber(k) if kind == "huber" else Cauchy(k)
    result = solve(graph, backend=backend, init="file" if init == "auto" else init, loss=loss)
    return result, robust_rejected(graph, result.poses, loss)


def measure(
    method: str, graph, truth_graph, outliers: np.ndarray, ref_cost: float, ref_poses, init: str, threshold=None
) -> dict:
    from posegraph.optimizer import graph_cost

    t0 = time.perf_counter()
    result, rejected = run_method(method, graph, init, threshold)
    wall = time.perf_counter() - t0
    injected = set(outliers.tolist())
    hit = len(injected & set(rejected.tolist()))
    d = graph.dim
    return {
        "method": method,
        "precision": hit / len(rejected) if len(rejected) else 1.0,
        "recall": hit / len(injected) if injected else 1.0,
        "rejected": len(rejected),
        "false_rejections": int(len(rejected) - hit),
        "cost_rel": (graph_cost(truth_graph, result.poses) - ref_cost) / ref_cost,
        "rmse": rigid_rmse(result.poses[:, :d, d], ref_poses[:, :d, d]),
        "time_s": wall,
        "iterations": result.iterations,
        "inner_iterations": result.robust.inner_iterations if result.robust is not None else None,
        "termination": result.termination,
    }


def bench(graphs, rates, seeds: int, init: str, log, only=None, threshold=None) -> list[dict]:
    from posegraph.io import datasets
    from posegraph.optimizer import solve

    rows = []
    for name in graphs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            graph = datasets.load(name)
        ref = solve(graph)
        methods = [m for m in (METHODS_3D if graph.dim == 3 else METHODS_2D) if not only or m in only]
        log(
            f"{name}: {graph.num_vertices} poses, {graph.num_edges} edges, "
            f"{loop_closure_edges(graph).size} loop closures, "
            f"outlier-free optimum {ref.final_cost:.9g}"
        )
        for rate in rates:
            for seed in range(seeds):
                noisy, outliers = add_false_loop_closures(graph, rate, seed)
                for method in methods:
                    row = measure(method, noisy, graph, outliers, ref.final_cost, ref.poses, init, threshold)
                    row.update(graph=name, rate=rate, seed=seed, outliers=int(outliers.size), threshold=threshold)
                    rows.append(row)
                    log(_line(row))
    return rows


def _line(row: dict) -> str:
    return (
        f"  {row['rate']:.0%} seed {row['seed']} {row['method']:13s} P {row['precision']:.3f} "
        f"R {row['recall']:.3f} cost {row['cost_rel']:+.2e} rmse {row['rmse']:.3g} {row['time_s']:.2f}s "
        f"it {row['iterations']}"
    )


def summary(rows: list[dict]) -> list[list]:
    """Per graph, rate and method: worst precision and recall, worst cost and RMSE, median time and iterations."""
    out = []
    graphs = list(dict.fromkeys(r["graph"] for r in rows))
    keys = sorted(
        {(r["graph"], r["rate"], r["method"]) for r in rows},
        key=lambda t: (graphs.index(t[0]), t[1], METHODS_3D.index(t[2])),
    )
    for g, rate, method in keys:
        sel = [r for r in rows if (r["graph"], r["rate"], r["method"]) == (g, rate, method)]
        out.append(
            [
                g,
                f"{rate:.0%}",
                method,
                len(sel),
                min(r["precision"] for r in sel),
                min(r["recall"] for r in sel),
                max(r["cost_rel"] for r in sel),
                max(r["rmse"] for r in sel),
                float(np.median([r["time_s"] for r in sel])),
                float(np.median([r["iterations"] for r in sel])),
            ]
        )
    return out


HEADERS = ["graph", "rate", "method", "runs", "precision", "recall", "cost rel", "rmse", "time s", "iters"]


def markdown(table_rows: list[list]) -> str:
    def fmt(v):
        if isinstance(v, float):
            return f"{v:.3g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.2e}"
        return str(v)

    lines = ["| " + " | ".join(HEADERS) + " |", "|" + "---|" * len(HEADERS)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in table_rows]
    return "\n".join(lines)


def plot(rows: list[dict], path: str) -> None:
    """Recall and RMSE (worst over seeds) against the outlier rate, one panel pair per graph."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    graphs = list(dict.fromkeys(r["graph"] for r in rows))
    fig, axes = plt.subplots(2, len(graphs), figsize=(3.6 * len(graphs), 6.4), squeeze=False, sharey="row")
    for c, g in enumerate(graphs):
        methods = list(dict.fromkeys(r["method"] for r in rows if r["graph"] == g))
        for method in methods:
            sel = [r for r in rows if r["graph"] == g and r["method"] == method]
            rates = sorted({r["rate"] for r in sel})
            recall = [min(r["recall"] for r in sel if r["rate"] == x) for x in rates]
            rmse = [max(r["rmse"] for r in sel if r["rate"] == x) for x in rates]
            x = 100 * np.array(rates)
            style = dict(color=f"C{METHODS_3D.index(method)}", ls="--" if method.startswith("pg-") else "-")
            style.update(marker="x" if method.startswith("pg-") else "o", ms=5, label=method)
            axes[0, c].plot(x, recall, **style)
            axes[1, c].semilogy(x, np.maximum(rmse, 1e-12), **style)
        axes[0, c].set_title(g)
        axes[0, c].set_ylim(-0.05, 1.05)
        axes[0, c].set_ylabel("recall (worst seed)")
        axes[1, c].set_ylabel("translation RMSE (worst seed)")
        axes[1, c].set_xlabel("false loop closures [% of true]")
        axes[1, c].yaxis.set_tick_params(labelleft=True)  # shared limits, every panel labelled
        for ax in axes[:, c]:
            ax.grid(alpha=0.3, which="both")
        axes[0, c].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def write_corrupted(spec: str, out: str) -> int:
    """Write GRAPH with RATE false loop closures (seed SEED) appended after its own edges, as g2o."""
    from posegraph.io import datasets
    from posegraph.io.g2o import write_g2o

    name, rate, seed = spec.split(":")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        graph = datasets.load(name)
    noisy, outliers = add_false_loop_closures(graph, float(rate), int(seed))
    write_g2o(noisy, out)
    print(f"{out}: {noisy.num_edges} edges, the last {outliers.size} false loop closures")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--graphs", default=",".join(GRAPHS_3D + GRAPHS_2D))
    p.add_argument("--rates", default=",".join(map(str, RATES)))
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--init", default="auto", help="the start: auto (see above), file, chordal, spanning-tree")
    p.add_argument("--methods", help="comma-separated subset of the methods (default all)")
    p.add_argument("--threshold", type=float, help="GNC's threshold on |R e|^2 (default: the chi-square quantile)")
    p.add_argument("--json", help="write every run's numbers here")
    p.add_argument("--plot", help="recall and RMSE against the outlier rate (PNG)")
    p.add_argument("--markdown", help="write the summary table here (markdown)")
    p.add_argument("--from-json", help="comma-separated --json files of earlier runs: tabulate and plot them only")
    p.add_argument("--write", nargs=2, metavar=("GRAPH:RATE:SEED", "OUT.g2o"), help="write one corrupted graph")
    args = p.parse_args(argv)
    if args.write:
        return write_corrupted(*args.write)
    graphs = [g for g in args.graphs.split(",") if g]
    rates = [float(x) for x in args.rates.split(",") if x]

    def log(text: str) -> None:
        print(text, flush=True)

    if args.from_json:
        rows = []
        for name in args.from_json.split(","):
            with open(name) as f:
                rows += [r for r in json.load(f) if r["graph"] in graphs]
    else:
        only = args.methods.split(",") if args.methods else None
        rows = bench(graphs, rates, args.seeds, args.init, log, only, args.threshold)
    table = summary(rows)
    print(markdown(table))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(markdown(table) + "\n")
    if args.plot:
        plot(rows, args.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
