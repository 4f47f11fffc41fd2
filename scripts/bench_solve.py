"""The optimiser against its targets, side by side in one run, on every bundled benchmark.

Every figure comes from its own child process (so that peak memory, the
maximum resident set size, belongs to that run alone); times are medians of
``--repeat`` runs.  Printed:

1. Defaults (``posegraph.solve(graph)``: auto initialisation, posegraph
   backend for 3D, gtsam for 2D): final cost against the reference cost of
   ``datasets/README.md`` (target: within 1e-6 relative, or lower), time, peak memory.
2. 3D: posegraph, gtsam and gtsam-custom backends from the same start (the
   chordal guess) with the same tolerances: final costs (target: posegraph and
   gtsam within 1e-9 relative) and times (target: posegraph <= 1.5x gtsam on
   sphere2500 and torus3D; gtsam-custom reported beside them).
3. torus3D: the default run's total time (initialisation included) against
   GTSAM's own Levenberg-Marquardt with its default parameters from the
   file's guess (target: at most 1/5).
4. The gtsam backend's overhead over calling GTSAM directly on the same graph
   with the same settings (target: under 5%).

    python scripts/bench_solve.py [--repeat R] [--datasets a,b] [--skip-custom]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import textwrap

import numpy as np

CHILD = textwrap.dedent(
    """
    import json, sys, time, warnings
    warnings.simplefilter("ignore")
    import numpy as np
    from posegraph.io import datasets
    from posegraph.optimizer import LMParams, solve
    from posegraph.optimizer.initialise import chordal
    job = json.loads(sys.argv[1])
    graph = datasets.load(job["dataset"])
    out = {}
    if job["kind"] == "default":
        r = solve(graph, backend="posegraph")
        out = dict(cost=r.final_cost, time=r.time_s, iterations=r.iterations, init=r.init,
                   init_time=r.init_time_s, termination=r.termination)
    elif job["kind"] == "backend":
        t0 = time.perf_counter()
        start = graph.with_poses(chordal(graph, graph.gauge_vertices()))
        t_init = time.perf_counter() - t0
        r = solve(start, backend=job["backend"], init="file")
        out = dict(cost=r.final_cost, time=r.time_s, iterations=r.iterations, init_time=t_init)
    elif job["kind"] == "gtsam-direct-file":
        import gtsam
        from posegraph.bridge import to_gtsam
        t0 = time.perf_counter()
        edges, values = to_gtsam(graph)
        g = gtsam.NonlinearFactorGraph(edges)
        key = int(graph.ids[0])
        g.add(gtsam.PriorFactorPose3(key, values.atPose3(key), gtsam.noiseModel.Isotropic.Sigma(6, 1e-6)))
        opt = gtsam.LevenbergMarquardtOptimizer(g, values, gtsam.LevenbergMarquardtParams())
        res = opt.optimize()
        out = dict(cost=edges.error(res), time=time.perf_counter() - t0, iterations=opt.iterations())
    elif job["kind"] == "overhead-ours":
        t0 = time.perf_counter()
        r = solve(graph, backend="gtsam", init="file")
        out = dict(cost=r.final_cost, time=time.perf_counter() - t0, iterations=r.iterations)
    elif job["kind"] == "overhead-direct":
        import gtsam
        from posegraph.bridge import to_gtsam
        t0 = time.perf_counter()
        edges, values = to_gtsam(graph)
        g = gtsam.NonlinearFactorGraph(edges)
        prior = gtsam.PriorFactorPose3 if graph.dim == 3 else gtsam.PriorFactorPose2
        at = values.atPose3 if graph.dim == 3 else values.atPose2
        key = int(graph.ids[0])
        g.add(prior(key, at(key), gtsam.noiseModel.Isotropic.Sigma(6 if graph.dim == 3 else 3, 1e-6)))
        opt = gtsam.LevenbergMarquardtOptimizer(g, values, LMParams().to_gtsam())
        res = opt.optimize()
        out = dict(cost=edges.error(res), time=time.perf_counter() - t0, iterations=opt.iterations())
    # peak resident set of this process alone (ru_maxrss can carry the parent's over across exec)
    with open("/proc/self/status") as status:
        hwm = next(line for line in status if line.startswith("VmHWM:"))
    out["peak_mib"] = int(hwm.split()[1]) / 1024
    print(json.dumps(out))
    """
)


def run(job: dict, repeat: int = 1) -> dict:
    """Run one job ``repeat`` times in child processes; the median time, the last run's other figures."""
    runs = []
    for _ in range(repeat):
        proc = subprocess.run([sys.executable, "-c", CHILD, json.dumps(job)], capture_output=True, text=True)
        if proc.returncode != 0:
            raise SystemExit(f"benchmark job {job} failed:\n{proc.stderr}")
        runs.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    out = dict(runs[-1])
    out["time"] = float(np.median([r["time"] for r in runs]))
    out["peak_mib"] = max(r["peak_mib"] for r in runs)
    return out


def main() -> None:
    from posegraph.io import datasets

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per timed figure (median); default 3")
    parser.add_argument("--datasets", default="", help="comma-separated names (default: all bundled)")
    parser.add_argument("--skip-custom", action="store_true", help="leave out the slow gtsam-custom runs")
    args = parser.parse_args()
    names = [n for n in args.datasets.split(",") if n] or list(datasets.DATASETS)
    info = {n: datasets.info(n) for n in names}

    print("1. defaults: posegraph.solve(graph), auto initialisation")
    print(
        f"{'dataset':<15} {'dim':>3} {'init':<8} {'final cost':>16} {'reference':>14} {'rel diff':>10} {'ok':>3} "
        f"{'iters':>5} {'time s':>7} {'peak MiB':>9}"
    )
    all_ok = True
    for n in names:
        r = run({"dataset": n, "kind": "default"}, args.repeat)
        ref = info[n].reference_cost
        rel = (r["cost"] - ref) / ref
        ok = rel <= 1e-6
        all_ok &= ok
        print(
            f"{n:<15} {info[n].dim:>3} {r['init']:<8} {r['cost']:16.9f} {ref:14.9g} {rel:10.1e} "
            f"{'yes' if ok else 'NO':>3} {r['iterations']:>5} {r['time']:7.2f} {r['peak_mib']:9.0f}"
        )
    print(f"every dataset at its reference cost (1e-6): {'yes' if all_ok else 'NO'}\n")

    three_d = [n for n in names if info[n].dim == 3]
    backends = ["posegraph", "gtsam"] + ([] if args.skip_custom else ["gtsam-custom"])
    print("2. 3D, the same chordal start and tolerances: backends side by side (times exclude the start)")
    print(
        f"{'dataset':<15} "
        + " ".join(f"{b + ' cost':>22} {'s':>7}" for b in backends)
        + f" {'pg/gtsam':>9} {'|dcost|':>8}"
    )
    for n in three_d:
        res = {
            b: run({"dataset": n, "kind": "backend", "backend": b}, args.repeat if b != "gtsam-custom" else 1)
            for b in backends
        }
        ratio = res["posegraph"]["time"] / res["gtsam"]["time"]
        dcost = abs(res["posegraph"]["cost"] - res["gtsam"]["cost"]) / res["gtsam"]["cost"]
        cells = " ".join(f"{res[b]['cost']:22.12f} {res[b]['time']:7.2f}" for b in backends)
        print(f"{n:<15} {cells} {ratio:9.2f} {dcost:8.1e}")
    print("targets: posegraph/gtsam <= 1.5 on sphere2500 and torus3D; |dcost| <= 1e-9\n")

    if "torus3D" in names:
        ours = run({"dataset": "torus3D", "kind": "default"}, args.repeat)
        direct = run({"dataset": "torus3D", "kind": "gtsam-direct-file"}, 1)
        print("3. torus3D: posegraph default (auto) against GTSAM's LM (default parameters) from the file's guess")
        print(
            f"   posegraph: cost {ours['cost']:.7f} in {ours['time']:.2f} s "
            f"({ours['init']} start, {ours['iterations']} iterations)"
        )
        print(f"   GTSAM LM:  cost {direct['cost']:.7f} in {direct['time']:.2f} s ({direct['iterations']} iterations)")
        print(f"   time ratio {ours['time'] / direct['time']:.3f} (target <= 0.2)\n")

    print("4. gtsam backend overhead over calling GTSAM directly (file's start, same settings)")
    for n in [x for x in ("sphere2500", "parking-garage", "city10000") if x in names]:
        ours = run({"dataset": n, "kind": "overhead-ours"}, args.repeat)
        direct = run({"dataset": n, "kind": "overhead-direct"}, args.repeat)
        print(
            f"   {n:<12} posegraph {ours['time']:6.2f} s, direct {direct['time']:6.2f} s: "
            f"overhead {100 * (ours['time'] / direct['time'] - 1):+.1f}% (target < 5%)"
        )


if __name__ == "__main__":
    main()
