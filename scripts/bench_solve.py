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
5. Whole processes (``--whole``), what a user runs: ``posegraph optimize X -o out.g2o -q``
   against the few lines of GTSAM they would write instead (``readG2o``, a prior on the
   first pose, ``LevenbergMarquardtOptimizer`` with default parameters, ``writeG2o``;
   ``GTSAM_SCRIPT``), and for 3D graphs the same with GTSAM's chordal start
   (``InitializePose3``) before it; A and B in turn, ``--repeat`` pairs, CPU time
   (user + system) and peak memory of each child from the kernel's accounting
   (``os.wait4``); medians of the pairwise ratios, and the cost each reaches.

    python scripts/bench_solve.py [--repeat R] [--datasets a,b] [--skip-custom] [--whole] [--only-whole]
"""

from __future__ import annotations

import argparse
import gzip
import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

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


GTSAM_SCRIPT = textwrap.dedent(
    """
    import sys
    import gtsam
    import numpy as np
    path, out, dim, chordal = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4] == "1"
    graph, initial = gtsam.readG2o(path, dim == 3)
    if dim == 3:
        prior = gtsam.PriorFactorPose3(0, initial.atPose3(0), gtsam.noiseModel.Unit.Create(6))
    else:
        prior = gtsam.PriorFactorPose2(0, initial.atPose2(0), gtsam.noiseModel.Unit.Create(3))
    graph.add(prior)
    if chordal:
        initial = gtsam.InitializePose3.initialize(graph)
    result = gtsam.LevenbergMarquardtOptimizer(graph, initial, gtsam.LevenbergMarquardtParams()).optimize()
    gtsam.writeG2o(graph, result, out)
    print(graph.error(result))
    """
)


def compile_bytecode() -> None:
    """Write the bytecode of posegraph and factors, as ``pip install`` does, so that the timed children
    start as an installed copy starts (from an editable checkout under PYTHONDONTWRITEBYTECODE, every
    child would otherwise compile every module it imports: about 70 ms of CPU per process)."""
    import compileall

    import factors
    import posegraph

    for package in (posegraph, factors):
        compileall.compile_dir(os.path.dirname(package.__file__), quiet=1)


def timed(argv: list[str]) -> tuple[float, float, str]:
    """(CPU seconds, peak MiB, stdout) of one child process, from the kernel's accounting of it."""
    with tempfile.TemporaryFile() as out:
        proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(argv)} exited {proc.returncode}")
        out.seek(0)
        text = out.read().decode()
    return usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0, text


def whole_process(names: list[str], info: dict, repeat: int) -> None:
    """Section 5: ``posegraph optimize`` against the GTSAM script, whole processes, A and B in turn."""
    print("5. whole processes: posegraph optimize X -o out.g2o -q against the GTSAM script (median of pairs)")
    compile_bytecode()
    print(
        f"{'dataset':<15} {'pg cpu s':>8} {'gt cpu s':>8} {'cpu ratio':>9} {'pg MiB':>7} {'gt MiB':>7} "
        f"{'mem ratio':>9} {'pg cost':>14} {'gtsam cost':>14} {'chordal+LM cpu':>14} {'ratio':>6} {'cost':>14}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "gtsam_lm.py"
        script.write_text(GTSAM_SCRIPT)
        for n in names:
            path = Path(tmp) / f"{n}.g2o"
            path.write_bytes(gzip.decompress(info[n].path.read_bytes()))
            dim = str(info[n].dim)
            ours = [sys.executable, "-m", "posegraph", "optimize", str(path), "-o", str(Path(tmp) / "a.g2o"), "-q"]
            theirs = [sys.executable, str(script), str(path), str(Path(tmp) / "b.g2o"), dim, "0"]
            chordal = [sys.executable, str(script), str(path), str(Path(tmp) / "c.g2o"), dim, "1"]
            rows = {"a": [], "b": [], "c": []}
            for _ in range(repeat):
                rows["a"].append(timed(ours))
                rows["b"].append(timed(theirs))
                if info[n].dim == 3:
                    rows["c"].append(timed(chordal))
            cpu = {k: [r[0] for r in v] for k, v in rows.items()}
            mib = {k: [r[1] for r in v] for k, v in rows.items()}
            pg_cost = float(rows["a"][-1][2].split("\n")[2].split()[4])
            gt_cost = float(rows["b"][-1][2].split()[-1])
            cpu_ratio = np.median(np.array(cpu["a"]) / np.array(cpu["b"]))
            mem_ratio = np.median(mib["a"]) / np.median(mib["b"])
            line = (
                f"{n:<15} {np.median(cpu['a']):8.2f} {np.median(cpu['b']):8.2f} {cpu_ratio:9.2f} "
                f"{np.median(mib['a']):7.0f} {np.median(mib['b']):7.0f} {mem_ratio:9.2f} "
                f"{pg_cost:14.7f} {gt_cost:14.7f}"
            )
            if rows["c"]:
                c_ratio = np.median(np.array(cpu["a"]) / np.array(cpu["c"]))
                c_cost = float(rows["c"][-1][2].split()[-1])
                line += f" {np.median(cpu['c']):14.2f} {c_ratio:6.2f} {c_cost:14.7f}"
            print(line, flush=True)
    print("targets: cpu ratio <= 1.0 (<= 1.1 under 2,000 poses), memory ratio <= 1.2; where GTSAM from the file ends")
    print("above posegraph's cost: posegraph faster than GTSAM's chordal start + LM, at the lower cost\n")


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
    parser.add_argument("--whole", action="store_true", help="add section 5 (whole processes against GTSAM)")
    parser.add_argument("--only-whole", action="store_true", help="run section 5 only")
    args = parser.parse_args()
    names = [n for n in args.datasets.split(",") if n] or list(datasets.DATASETS)
    info = {n: datasets.info(n) for n in names}
    if args.whole or args.only_whole:
        whole_process(names, info, args.repeat)
    if args.only_whole:
        return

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
