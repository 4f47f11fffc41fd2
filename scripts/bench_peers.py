"""posegraph's default solver against GTSAM, g2o, Ceres and mrob, side by side, on every bundled benchmark graph.

Each peer starts from the file's initial guess (for files without VERTEX
lines: the poses posegraph composes from the edges, the same for everyone)
in its usual Levenberg-Marquardt setup (see ``scripts/peers/solvers.py``),
with at most 100 iterations; posegraph runs its default,
``posegraph.solve(graph)`` (auto initialisation), and also from the file's
start.  Every run is a child process of its own (``scripts/peers/child.py``),
so that its peak memory (maximum resident set size) is its own.  Reported
per run:

- final cost, **evaluated for every peer with GTSAM's cost** (``graph.error``
  of BetweenFactors with the file's information in GTSAM's order, see
  ``datasets/README.md``) on the poses read back from the peer, so that g2o's
  quaternion-based information convention does not distort the comparison;
- wall time of the solve, median of ``--repeat`` runs (a single run where the
  first took more than ``--long`` seconds); problem construction is not
  timed, posegraph's time includes its initialisation;
- iterations, as each peer counts them; peak memory of the child process.

Writes the "bench_peers" section of docs/benchmarks.md, the chart
docs/benchmarks_solvers.png (time against final cost relative to the lowest)
and the raw numbers docs/benchmarks_solvers.json.

mrob 0.0.17 (the newest on PyPI) crashes under numpy 2, which jax and this
project's environment use, so it is not in the ``bench`` extra: give
``--numpy1-python`` an interpreter that has mrob and numpy<2 (and nothing else
is needed there) to include it, e.g.
``python3 -m venv /tmp/mrob && /tmp/mrob/bin/pip install mrob "numpy<2"``.

    python scripts/bench_peers.py [--repeat 3] [--datasets a,b] [--peers g2o,ceres]
                                  [--timeout 300] [--numpy1-python PATH] [--no-write]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from peers import report, solvers

CHILD = Path(__file__).resolve().parent / "peers" / "child.py"
LABELS = {
    "posegraph": "posegraph (default)",
    "posegraph-file": "posegraph (file start)",
    "gtsam": "GTSAM LM",
    "g2o": "g2o",
    "ceres": "Ceres",
    "mrob": "mrob",
}
PROBES = {
    "posegraph": "import posegraph.optimizer",
    "posegraph-file": "import posegraph.optimizer",
    "gtsam": "import gtsam, posegraph.bridge",
    "g2o": "import g2opy; g2opy.SparseOptimizer()",
    "ceres": "import pyceres; pyceres.Problem()",
    "mrob": "import numpy, mrob; mrob.SE3(numpy.zeros(6)).T()",
}
DISTS = {
    "posegraph": "posegraph",
    "posegraph-file": "posegraph",
    "gtsam": "gtsam",
    "g2o": "g2opy",
    "ceres": "pyceres",
    "mrob": "mrob",
}


def probe(peer: str, python: str) -> tuple[bool, str]:
    """(works, version or the reason it does not) of a peer under interpreter ``python``."""
    code = (
        PROBES[peer] + "\nfrom importlib.metadata import version\n"
        f"print(version({DISTS[peer]!r}), 'numpy', version('numpy'))"
    )
    try:
        proc = subprocess.run([python, "-c", code], capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"cannot run {python}: {exc}"
    if proc.returncode == 0:
        return True, proc.stdout.strip().splitlines()[-1]
    if proc.returncode < 0:
        return False, f"crashed with signal {-proc.returncode} on import and first call"
    lines = [x for x in proc.stderr.strip().splitlines() if x.strip()]
    return False, lines[-1] if lines else f"exit code {proc.returncode}"


def run_child(python: str, job: dict, timeout: float) -> dict:
    try:
        proc = subprocess.run([python, str(CHILD), json.dumps(job)], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"status": "timeout"}
    if proc.returncode != 0:
        lines = [x for x in proc.stderr.strip().splitlines() if x.strip()]
        why = f"signal {-proc.returncode}" if proc.returncode < 0 else lines[-1] if lines else f"exit {proc.returncode}"
        return {"status": f"failed: {why}"}
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["status"] = "ok"
    return out


def bench_case(peer: str, python: str, dataset: str, npz: str, tmp: str, args) -> dict:
    """Run one peer on one dataset ``args.repeat`` times; median time, the last run's other figures."""
    out_path = str(Path(tmp) / f"{dataset}-{peer}.npy")
    job = {"peer": peer, "npz": npz, "out": out_path, "dataset": dataset, "max_iters": solvers.MAX_ITERS}
    runs = []
    for _ in range(args.repeat):
        r = run_child(python, job, args.timeout)
        if r["status"] != "ok":
            if not runs:
                return {"status": r["status"], "runs": 0}
            break
        runs.append(r)
        if r["time"] > args.long:
            break
    out = dict(runs[-1])
    out["times"] = [r["time"] for r in runs]
    out["time"] = float(np.median(out["times"]))
    out["runs"] = len(runs)
    out["peak_mib"] = max(r["peak_mib"] for r in runs)
    out["poses_file"] = out_path
    return out


def fmt_cost(c: float) -> str:
    return f"{c:.9g}" if c < 1e6 else f"{c:.4e}"


def fmt_excess(c: float, best: float) -> str:
    rel = (c - best) / best if best > 0 else c - best
    if rel <= 1e-9:
        return "**lowest**"
    return f"+{rel:.1e}"


def main() -> None:
    from posegraph.bridge import gtsam_cost
    from posegraph.io import datasets
    from posegraph.optimizer import graph_cost

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per case, median time (default 3)")
    parser.add_argument(
        "--long",
        type=float,
        default=20.0,
        help="a case whose first run takes longer than this (s) is run once (default 20)",
    )
    parser.add_argument("--timeout", type=float, default=300.0, help="time limit of one run, s (default 300)")
    parser.add_argument("--datasets", default="", help="comma-separated names (default: all bundled)")
    parser.add_argument("--peers", default="", help=f"comma-separated, from {','.join(solvers.RUNNERS)} (default all)")
    parser.add_argument(
        "--numpy1-python",
        default=sys.executable,
        help="interpreter with mrob and numpy<2, for mrob (it crashes under numpy 2)",
    )
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/ alone")
    parser.add_argument(
        "--replot",
        action="store_true",
        help="only redraw docs/benchmarks_solvers.png from docs/benchmarks_solvers.json",
    )
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    if args.replot:
        raw = json.loads((report.REPO / "docs" / "benchmarks_solvers.json").read_text())
        done = [p for p, (ok, _) in raw["peers"].items() if ok]
        plot(list(raw["results"]), done, raw["results"], report.REPO / "docs" / "benchmarks_solvers.png")
        return

    names = [n for n in args.datasets.split(",") if n] or list(datasets.DATASETS)
    peers = [p for p in args.peers.split(",") if p] or list(solvers.RUNNERS)
    pythons = {p: (args.numpy1_python if p == "mrob" else sys.executable) for p in peers}
    status = {p: probe(p, pythons[p]) for p in peers}
    for p in peers:
        print(
            f"{LABELS[p]:<24} {'ok ' if status[p][0] else 'n/a'} {status[p][1]}"
            + (f" ({pythons[p]})" if pythons[p] != sys.executable else ""),
            flush=True,
        )
    active = [p for p in peers if status[p][0]]

    started = time.perf_counter()
    results: dict[str, dict[str, dict]] = {}
    meta: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="bench_peers_") as tmp:
        for name in names:
            graph = datasets.load(name)
            npz = str(Path(tmp) / f"{name}.npz")
            np.savez(npz, **solvers.problem_arrays(graph))
            meta[name] = {
                "dim": graph.dim,
                "vertices": graph.num_vertices,
                "edges": graph.num_edges,
                "start_cost": gtsam_cost(graph),
                "reference": datasets.info(name).reference_cost,
            }
            results[name] = {}
            for p in active:
                r = bench_case(p, pythons[p], name, npz, tmp, args)
                if r["status"] == "ok":
                    poses = np.load(r.pop("poses_file"))
                    r["cost"] = gtsam_cost(graph.with_poses(poses))
                    r["cost_posegraph"] = graph_cost(graph, poses)
                results[name][p] = r
                shown = r["status"]
                if r["status"] == "ok":
                    shown = (
                        f"cost {fmt_cost(r['cost']):>14}  {r['time']:8.3f} s  {r['iterations']:>3} it  "
                        f"{r['peak_mib']:6.0f} MiB  ({r['runs']} runs)"
                    )
                print(f"{name:<15} {LABELS[p]:<24} {shown}", flush=True)
    total = time.perf_counter() - started
    print(f"total {total:.0f} s")

    body = render(names, peers, status, pythons, results, meta, args, total)
    print()
    print(body)
    if not args.no_write:
        report.write_section("bench_peers", body)
        docs = report.REPO / "docs"
        raw = {
            "machine": report.machine(),
            "peers": {p: list(status[p]) for p in peers},
            "meta": meta,
            "results": results,
        }
        from posegraph.io.atomic import write_json

        write_json(docs / "benchmarks_solvers.json", raw)
        plot(names, active, results, docs / "benchmarks_solvers.png")
        print(f"wrote {report.DOC}, {docs / 'benchmarks_solvers.png'}, {docs / 'benchmarks_solvers.json'}")


def _best(res: dict[str, dict]) -> float:
    costs = [r["cost"] for r in res.values() if r["status"] == "ok"]
    return min(costs) if costs else float("nan")


def render(names, peers, status, pythons, results, meta, args, total) -> str:
    active = [p for p in peers if status[p][0]]
    lines = ["## Pose-graph solvers (`scripts/bench_peers.py`)", ""]
    lines.append(f"Machine: {report.machine()}. Total run time {total / 60:.1f} min.")
    lines.append("")
    lines.append("Peers (version, and the numpy it ran with):")
    lines.append("")
    for p in peers:
        where = "" if pythons[p] == sys.executable else " — run under a separate interpreter with numpy<2 (see below)"
        hint = ""
        if p == "mrob" and not status[p][0]:
            hint = " (not in the `bench` extra; run with `--numpy1-python`, see below)"
        lines.append(f"- {LABELS[p]}: {status[p][1] if status[p][0] else 'not run: ' + status[p][1]}{where}{hint}")
    lines.append("")
    lines.append(
        "Every peer starts from the file's initial guess with its usual Levenberg-Marquardt setup "
        f"(at most {solvers.MAX_ITERS} iterations, the rest its own defaults); posegraph runs "
        "`posegraph.solve(graph)` (its default: auto initialisation, which picks the chordal guess when "
        "it costs less, posegraph backend in 3D, gtsam backend in 2D) and, for comparison, the same "
        "from the file's start. **Final costs are all GTSAM's** (`0.5 sum e^T Omega e`, "
        "`e = Logmap(Z^-1 Ti^-1 Tj)`, the file's information in GTSAM's order) evaluated on the poses "
        "read back from each peer, so each peer is judged by the same function whatever it minimised. "
        f"Times: the solve only (problem construction not timed; posegraph's includes its "
        f"initialisation), median of {args.repeat} runs in separate child processes (one run where the "
        f"first took over {args.long:g} s); time limit {args.timeout:g} s per run. Peak memory: the "
        "maximum resident set size of the child process (interpreter, imports and data included)."
    )
    lines.append("")

    # 1. final costs
    header = ["dataset", "start cost", "reference"] + [LABELS[p] for p in active]
    rows = []
    for n in names:
        res, best = results[n], _best(results[n])
        ref = meta[n]["reference"]
        row = [f"{n} ({meta[n]['dim']}D)", fmt_cost(meta[n]["start_cost"]), "" if ref is None else f"{ref:.9g}"]
        for p in active:
            r = res[p]
            row.append(f"{fmt_cost(r['cost'])} ({fmt_excess(r['cost'], best)})" if r["status"] == "ok" else r["status"])
        rows.append(row)
    lines += [
        "### Final cost (GTSAM's cost for every peer) and excess over the lowest",
        "",
        "reference: the lowest cost `datasets/README.md` records (GTSAM 4.3.0's LM from the file's "
        "guess or from a chordal start).",
        "",
        report.table(header, rows),
        "",
    ]

    # 2. time and iterations
    header = ["dataset"] + [LABELS[p] for p in active]
    rows = []
    for n in names:
        row = [n]
        for p in active:
            r = results[n][p]
            if r["status"] != "ok":
                row.append(r["status"])
                continue
            runs = "" if r["runs"] == args.repeat else f", {r['runs']} run" + ("s" if r["runs"] > 1 else "")
            row.append(f"{r['time']:.3g} s / {r['iterations']} it{runs}")
        rows.append(row)
    lines += ["### Wall time (median) and iterations", "", report.table(header, rows), ""]

    # 3. memory
    rows = []
    for n in names:
        row = [n]
        for p in active:
            r = results[n][p]
            ok = r["status"] == "ok"
            row.append(f"{r['peak_mib']:.0f} (+{r['peak_mib'] - r['base_mib']:.0f})" if ok else r["status"])
        rows.append(row)
    lines += [
        "### Peak memory, MiB (in parentheses: the growth during construction and solve)",
        "",
        report.table(header, rows),
        "",
    ]

    # 4. notes computed from the numbers
    notes = []
    worst = 0.0
    for n in names:
        res, best = results[n], _best(results[n])
        for p in active:
            r = res[p]
            if r["status"] != "ok":
                notes.append(f"{n}: {LABELS[p]} {r['status']}.")
                continue
            worst = max(worst, abs(r["cost"] - r["cost_posegraph"]) / max(1.0, abs(r["cost"])))
            if r["iterations"] >= solvers.MAX_ITERS:
                notes.append(f"{n}: {LABELS[p]} stopped at the {solvers.MAX_ITERS}-iteration limit.")
        pg = res.get("posegraph")
        ref = meta[n]["reference"]
        if pg and pg["status"] == "ok" and ref and (ref - pg["cost"]) / ref > 1e-6:
            notes.append(
                f"{n}: posegraph's default reaches {fmt_cost(pg['cost'])}, below the reference "
                f"{ref:.9g} of datasets/README.md (from its {pg.get('init', '?')} start)."
            )
        if pg and pg["status"] == "ok" and (pg["cost"] - best) / best > 1e-9:
            who = min((p for p in active if res[p]["status"] == "ok"), key=lambda p: res[p]["cost"])
            notes.append(
                f"{n}: posegraph's default ({fmt_cost(pg['cost'])}) is above the lowest, "
                f"{LABELS[who]}'s {fmt_cost(best)} (+{(pg['cost'] - best) / best:.1e})."
            )
    notes.append(f"GTSAM's cost and posegraph's own `graph_cost` agree on every result to {worst:.1e} (relative).")
    lines += ["### Notes from this run", ""] + [f"- {x}" for x in notes] + [""]
    lines.append("![time against final cost relative to the lowest](benchmarks_solvers.png)")
    lines.append("")
    lines.append(WHY)
    return "\n".join(lines)


WHY = """### What each peer minimises, and why their costs differ

- **g2o** (g2opy, the g2o authors' binding; `OptimizationAlgorithmLevenberg` over
  `BlockSolverSE3(LinearSolverEigenSE3)`, stopped when the relative chi2 gain falls below 1e-6):
  its `EdgeSE3` rotation error is the vector part of a quaternion, about half the angle, so the
  file's information weighs rotation about four times less than GTSAM's cost does. g2o converges
  to the optimum of *its* cost, which is not the optimum of GTSAM's: that, not a solver defect, is
  its excess in 3D. In 2D g2o's `EdgeSE2` error matches GTSAM's to first order, so an excess there
  is convergence: g2o's LM starts its damping at 1e-5 of the largest Hessian diagonal entry and,
  from a poor start, can crawl to the iteration limit or settle in another local minimum.
- **Ceres** (pyceres): the residual of Ceres' `pose_graph_3d`/`pose_graph_2d` examples
  (translation error in the frame of the first pose, `2 vec(q_ab q_est^*)` for rotation), whitened
  with the Cholesky factor of the information, `SPARSE_NORMAL_CHOLESKY` LM with Ceres' default
  tolerances. Both examples express the translation error in the frame of the first pose, where
  g2o and GTSAM use the frame of the measurement, so the file's information weighs a rotated
  error: a slightly different optimum in 3D, and a very different one on 2D graphs with strongly
  anisotropic, correlated information (there Ceres ends far lower on its own objective than
  GTSAM's optimum scores on it: a different objective, not a failure to converge).
  pyceres offers no pose-graph cost in C++, so the residual and its analytic Jacobian are a Python
  `CostFunction`: Ceres calls into Python once per edge per evaluation, which dominates its time.
- **mrob**: `FGraph` with its pose-pose factors, the information permuted to mrob's
  `[rotation, translation]` order as mrob's own g2o example does, `solve(mrob.LM)`. Its 3D residual
  is `Ln(Ti Z Tj^-1)`, an error in the world frame, so the file's information weighs a rotated
  error, and the lever arm of far-away poses enters the translation error: its optimum is far from
  GTSAM's. Its 2D residual is the same as Ceres' example's (the first pose's frame) and lands
  where Ceres does. mrob 0.0.17, the newest on PyPI, segfaults on the first numpy array it is
  given under numpy 2 (`mrob.SE3(numpy.zeros(6))`), so it is not in the `bench` extra;
  `--numpy1-python` runs it from an interpreter of its own with numpy 1.x.
- **GTSAM LM**: `BetweenFactorPose3`/`Pose2` from the file, a tight prior on the first pose,
  `LevenbergMarquardtOptimizer` with GTSAM's default parameters: what `gtsam.readG2o` plus LM gives.
- **posegraph**: the default differs from GTSAM LM in its start (auto: chordal when cheaper; on
  torus3D that avoids the local minimum every file-start solver falls into), in tighter
  tolerances (1e-8 relative), so it ends a little lower where GTSAM stops early, and in 3D from
  the chordal guess in its first damping (1e-9 instead of GTSAM's 1e-5).
"""


def plot(names, active, results, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    from posegraph.io.atomic import atomic_path

    floor = 1e-10  # within 1e-9 of the lowest: drawn here, as the lowest
    cols = 5
    rows = (len(names) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 3.0 * rows), squeeze=False)
    markers = dict(zip(solvers.RUNNERS, "o*sD^v"))
    colors = dict(zip(solvers.RUNNERS, ["C3", "C1", "C0", "C2", "C4", "C5"]))
    for ax, n in zip(axes.ravel(), names):
        res, best = results[n], _best(results[n])
        for p in active:
            r = res[p]
            if r["status"] != "ok":
                continue
            rel = (r["cost"] - best) / best
            y = floor if rel <= 1e-9 else rel
            ax.scatter(
                r["time"],
                y,
                marker=markers[p],
                color=colors[p],
                s=60 if p == "posegraph" else 36,
                label=LABELS[p],
                zorder=3,
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylim(floor / 5, None)
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_title(n, fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        ax.set_xlabel("solve time, s", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(names) :]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("cost / lowest - 1 (lowest drawn at 1e-10)", fontsize=8)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.suptitle("Final cost (GTSAM's, for every peer) against solve time, from the file's initial guess", fontsize=11)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


if __name__ == "__main__":
    main()
