"""The whole command at scale: ``posegraph optimize`` against the GTSAM script on large synthetic graphs.

Graphs from ``posegraph.graph.synthetic.make_graph`` (sphere, helix, grid; 1.5-3 edges per pose), written
as g2o files; for each, whole processes in turn, ``--repeat`` pairs: ``posegraph optimize X.g2o -o out.g2o
-q`` (its defaults: ``--init auto``, the posegraph backend) against the few lines of GTSAM a user would
write (``scripts/bench_solve.py``'s ``GTSAM_SCRIPT``: ``readG2o``, a prior on the first pose, default
``LevenbergMarquardtOptimizer``, ``writeG2o``).  Printed: CPU time (user + system) and peak memory of each
child from the kernel's accounting, the median ratios, the final costs and their relative difference; then,
per tool and shape, the exponent of a least-squares fit ``time ~ poses^k`` over the sizes run.

    python scripts/bench_scale.py [--sizes 10000,100000,300000] [--shapes sphere,helix,grid] [--repeat 1]
        [--json runs.json] [--plot scale.png]
    python scripts/bench_scale.py --from-json a.json,b.json --plot scale.png   # tabulate and plot earlier runs
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_solve import GTSAM_SCRIPT, compile_bytecode, timed  # the one copy of the script and the timer

_MAKE = """import sys
from posegraph.graph.synthetic import make_graph
from posegraph.io.g2o import write_g2o
graph = make_graph(sys.argv[1], n_poses=int(sys.argv[2]), seed=0).graph
write_g2o(graph, sys.argv[3])
print(graph.num_edges)
"""


def measure(shape: str, n: int, repeat: int, tmp: Path) -> dict:
    """One graph: the medians of both tools' CPU and memory, their ratios, and the costs they reach."""
    path = tmp / f"{shape}-{n}.g2o"
    # made by a child: a child's peak memory counts its parent's at the fork, so this process stays small
    edges = subprocess.run(
        [sys.executable, "-c", _MAKE, shape, str(n), str(path)], check=True, capture_output=True, text=True
    ).stdout
    script = tmp / "gtsam_lm.py"
    script.write_text(GTSAM_SCRIPT)
    ours = [sys.executable, "-m", "posegraph", "optimize", str(path), "-o", str(tmp / "a.g2o"), "-q"]
    theirs = [sys.executable, str(script), str(path), str(tmp / "b.g2o"), "3", "0"]
    a, b = [], []
    for _ in range(repeat):
        a.append(timed(ours))
        b.append(timed(theirs))
    pg_cost = float(a[-1][2].split("\n")[2].split()[4])
    gt_cost = float(b[-1][2].split()[-1])
    return {
        "shape": shape,
        "poses": n,
        "edges": int(edges),
        "pg_cpu": float(np.median([r[0] for r in a])),
        "gt_cpu": float(np.median([r[0] for r in b])),
        "cpu_ratio": float(np.median([x[0] / y[0] for x, y in zip(a, b)])),
        "pg_mib": float(np.median([r[1] for r in a])),
        "gt_mib": float(np.median([r[1] for r in b])),
        "pg_cost": pg_cost,
        "gt_cost": gt_cost,
    }


def exponent(sizes: list[int], times: list[float]) -> float:
    """k of the least-squares fit log t = k log n + c."""
    return float(np.polyfit(np.log(sizes), np.log(times), 1)[0]) if len(sizes) > 1 else float("nan")


def _line(r: dict) -> str:
    rel = (r["pg_cost"] - r["gt_cost"]) / r["gt_cost"]
    return (
        f"{r['shape']:<8} {r['poses']:>8} {r['edges']:>8} {r['pg_cpu']:9.2f} {r['gt_cpu']:9.2f} {r['cpu_ratio']:9.2f} "
        f"{r['pg_mib']:8.0f} {r['gt_mib']:8.0f} {r['pg_mib'] / r['gt_mib']:9.2f} "
        f"{r['pg_cost']:16.9g} {r['gt_cost']:16.9g} {rel:9.1e}"
    )


def plot(rows: list[dict], path: str) -> None:
    """CPU time and peak memory against poses, both tools, one line per shape (log-log)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from posegraph.io.atomic import atomic_path

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    shapes = list(dict.fromkeys(r["shape"] for r in rows))
    for c, shape in enumerate(shapes):
        mine = sorted((r for r in rows if r["shape"] == shape), key=lambda r: r["poses"])
        n = [r["poses"] for r in mine]
        for ax, key in zip(axes, ("cpu", "mib")):
            ax.plot(n, [r[f"pg_{key}"] for r in mine], "o-", color=f"C{c}", label=f"posegraph, {shape}")
            ax.plot(n, [r[f"gt_{key}"] for r in mine], "s--", color=f"C{c}", label=f"GTSAM script, {shape}")
    for ax, label in zip(axes, ("CPU time (user + system), s", "peak memory, MiB")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("poses")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("posegraph optimize against GTSAM's LM from the file, whole processes", fontsize=11)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--sizes", default="10000,100000,300000", help="comma-separated numbers of poses")
    p.add_argument("--shapes", default="sphere,helix,grid", help="comma-separated make_graph shapes")
    p.add_argument("--repeat", type=int, default=1, help="pairs of runs per graph (medians)")
    p.add_argument("--json", help="write every graph's figures here")
    p.add_argument("--from-json", help="comma-separated --json files of earlier runs: tabulate and plot them only")
    p.add_argument("--plot", help="CPU time and peak memory against poses (PNG)")
    args = p.parse_args(argv)
    print(
        f"{'shape':<8} {'poses':>8} {'edges':>8} {'pg cpu s':>9} {'gt cpu s':>9} {'cpu ratio':>9} {'pg MiB':>8} "
        f"{'gt MiB':>8} {'mem ratio':>9} {'pg cost':>16} {'gtsam cost':>16} {'rel diff':>9}"
    )
    rows = []
    if args.from_json:
        for name in args.from_json.split(","):
            rows += json.loads(Path(name).read_text())
        for r in rows:
            print(_line(r))
    else:
        compile_bytecode()
        with tempfile.TemporaryDirectory() as tmp:
            for shape in [s for s in args.shapes.split(",") if s]:
                for n in [int(s) for s in args.sizes.split(",") if s]:
                    rows.append(measure(shape, n, args.repeat, Path(tmp)))
                    print(_line(rows[-1]), flush=True)
                    if args.json:  # after every graph: a long run stopped keeps what it measured
                        Path(args.json).write_text(json.dumps(rows, indent=1))
    shapes = list(dict.fromkeys(r["shape"] for r in rows))
    if args.plot:
        plot(rows, args.plot)
    print("\nfitted exponent k of cpu time ~ poses^k:")
    for shape in shapes:
        mine = [r for r in rows if r["shape"] == shape]
        n = [r["poses"] for r in mine]
        print(
            f"  {shape:<8} posegraph {exponent(n, [r['pg_cpu'] for r in mine]):.2f}, "
            f"GTSAM {exponent(n, [r['gt_cpu'] for r in mine]):.2f}"
        )
    print("targets: cpu ratio <= 1.0, memory ratio <= 1.2 at 100,000 and 300,000 poses; costs equal to 1e-9")
    return 0


if __name__ == "__main__":
    sys.exit(main())
