"""SE(3) exp, log, left Jacobian (and its inverse) and Q block: posegraph against jaxlie, Sophus, pytransform3d, GTSAM.

Accuracy: every library gets the same twists, those of posegraph's accuracy
grid (``posegraph.lie.accuracy``: for each rotation angle of ``ANGLES``,
random unit axes, ``|rho|`` uniform in [0, 10] with the largest always in),
and is judged against the 50-digit series references of
``posegraph.lie.reference``; a cell is the largest relative error
``||f - f_ref||_F / max(1, ||f_ref||_F)`` over the samples at that angle.
``log`` is given the float64 rounding of the exact ``exp(xi)`` and judged
against ``xi``.  Each peer's function is converted to posegraph's
conventions (``[rho, phi]`` order, left Jacobian; see
``scripts/peers/lie.py``); where a peer does not offer a function the cell
is n/a.

Throughput: ``exp`` of 1,000,000 twists to 4x4 matrices and ``log`` of the
1,000,000 matrices, median of ``--repeat`` runs; batched where the library
batches (jaxlie: ``jax.jit`` of its natively batched functions, timed with
``block_until_ready``, compilation excluded and reported), otherwise a
Python loop over ``--loop-n`` elements extrapolated to 1,000,000.

Writes the "bench_lie_peers" section of docs/benchmarks.md, the chart
docs/benchmarks_lie.png (error against angle, log-log, one line per library)
and docs/benchmarks_lie.json.

sophuspy 1.2.0 (the newest on PyPI) crashes under numpy 2, which jax and this
project's environment use, so it is not in the ``bench`` extra; give
``--numpy1-python`` an interpreter with sophuspy and numpy<2 to include Sophus
(it then runs in a child process of that interpreter on the same inputs).

    python scripts/bench_lie_peers.py [--samples 20] [--seed 0] [--n 1000000] [--repeat 3]
                                      [--loop-n 20000] [--numpy1-python PATH] [--no-write]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from peers import lie, report

FUNCTIONS = {
    "exp": "exp(xi) (4x4)",
    "log": "log(T)",
    "left_jacobian": "left Jacobian J(xi)",
    "left_jacobian_inv": "inverse left Jacobian J(xi)^-1",
    "q_matrix": "Q block of J(xi)",
}
FLOOR = 1e-18  # plotted in place of an exact 0
ROUNDING = 1e-15  # both errors at or below this: a tie at the rounding level


def references(grid):
    """Per angle, per sample: (xi, reference values by function, the float64 input of log)."""
    import mpmath as mp

    from posegraph.lie import reference as ref

    out = []
    for s in grid:
        rows = []
        for xi in s.xi:
            t_ref = ref.se3_exp(xi)
            j_ref = ref.se3_left_jacobian(xi)
            with mp.workdps(ref.DIGITS):
                rows.append(
                    (
                        xi,
                        {
                            "exp": t_ref,
                            "log": mp.matrix([mp.mpf(float(v)) for v in xi]),
                            "left_jacobian": j_ref,
                            "left_jacobian_inv": mp.inverse(j_ref),
                            "q_matrix": j_ref[0:3, 3:6],
                        },
                        ref.to_numpy(t_ref),
                    )
                )
        out.append(rows)
    return out


def remote(name: str, args, refs, tmp: str):
    """Library ``name`` run by ``args.numpy1_python`` on the grid's inputs (see peers.lie.remote)."""
    from posegraph.lie import se3

    xi = np.array([x for rows in refs for x, _, _ in rows])
    t = np.array([m for rows in refs for _, _, m in rows])
    rng = np.random.default_rng(0)
    m = min(args.loop_n, args.n)
    xi_speed = np.concatenate([rng.uniform(-10, 10, (m, 3)), rng.normal(size=(m, 3))], axis=1)
    return lie.remote(name, args.numpy1_python, xi, t, xi_speed, se3.exp(xi_speed), args.repeat, tmp)


def accuracy_table(libs, refs) -> tuple[dict, dict]:
    """errors[function][library] = [max error per angle] (None: n/a); problems[(function, library)] = message."""
    from posegraph.lie import reference as ref

    errors: dict[str, dict[str, list | None]] = {f: {} for f in FUNCTIONS}
    problems: dict[tuple[str, str], str] = {}
    for f in FUNCTIONS:
        for lib in libs:
            fn = lib.function(f)
            if fn is None:
                errors[f][lib.name] = None
                continue
            per_angle = []
            for rows in refs:
                worst = 0.0
                for xi, values, t_in in rows:
                    try:
                        value = np.asarray(fn(t_in if f == "log" else xi), dtype=float)
                        e = ref.relative_error(value.reshape(-1, 1) if f == "log" else value, values[f])
                    except Exception as exc:  # a peer refusing an input is a result, not a crash
                        problems[(f, lib.name)] = f"{type(exc).__name__}: {exc}".splitlines()[0][:120]
                        e = math.inf
                    worst = max(worst, e) if not math.isnan(e) else math.inf
                per_angle.append(worst)
            errors[f][lib.name] = per_angle
    return errors, problems


def throughput(libs, n: int, repeat: int, loop_n: int) -> dict[str, dict]:
    """Per library: seconds per 1e6 elements for exp and log, how measured, first call (jax: compilation)."""
    from posegraph.lie import se3

    rng = np.random.default_rng(0)
    xi = np.concatenate([rng.uniform(-10, 10, (n, 3)), rng.normal(size=(n, 3))], axis=1)
    t = se3.exp(xi)
    out = {}
    for lib in libs:
        if hasattr(lib, "remote_speed"):
            info = lib.remote_speed
            row = {
                "how": f"loop of {info['elements']:,}, extrapolated (separate interpreter)",
                "exp": info["per_element"]["exp"] * 1e6,
                "log": info["per_element"]["log"] * 1e6,
            }
            out[lib.name] = row
            print(f"{lib.name:<16} exp {row['exp']:8.3f} s/1e6   log {row['log']:8.3f} s/1e6   ({row['how']})")
            continue
        m = n if lib.batched else min(loop_n, n)
        xin, tin = lib.prepare(xi[:m], t[:m])
        row = {"how": "batched" if lib.batched else f"loop of {m:,}, extrapolated", "elements": m}
        for key, fn, arg in (("exp", lib.batch_exp, xin), ("log", lib.batch_log, tin)):
            start = time.perf_counter()
            lib.block(fn(arg))  # warm-up (jax: compilation for this shape)
            first = time.perf_counter() - start
            runs = []
            for _ in range(repeat):
                start = time.perf_counter()
                lib.block(fn(arg))
                runs.append(time.perf_counter() - start)
            row[key] = float(np.median(runs)) / m * 1e6  # seconds per 1e6 elements
            row[key + "_first"] = first / m * 1e6
        if hasattr(lib, "native"):
            import jaxlie as jl

            exp_native, log_native = lib.native
            params = jl.SE3.from_matrix(tin).wxyz_xyz.block_until_ready()
            for key, fn, arg in (("exp_native", exp_native, xin), ("log_native", log_native, params)):
                fn(arg).block_until_ready()
                runs = []
                for _ in range(repeat):
                    start = time.perf_counter()
                    fn(arg).block_until_ready()
                    runs.append(time.perf_counter() - start)
                row[key] = float(np.median(runs)) / n * 1e6
        out[lib.name] = row
        print(f"{lib.name:<16} exp {row['exp']:8.3f} s/1e6   log {row['log']:8.3f} s/1e6   ({row['how']})", flush=True)
    return out


def fmt(e: float | None) -> str:
    if e is None:
        return "n/a"
    if math.isinf(e):
        return "fail"
    return "0" if e == 0 else f"{e:.1e}"


def comparisons(errors, angle_labels) -> tuple[int, list[str], dict]:
    """posegraph against each peer, cell by cell (function x angle x peer).

    Returns (number of comparisons, the cells where posegraph's error exceeds the
    peer's and is above ROUNDING, and per (function, peer) the cells where it
    exceeds the peer's at the rounding level: count, worst posegraph error, the
    peer's error there).
    """
    cells, above, rounding = 0, [], {}
    for f in FUNCTIONS:
        ours = errors[f].get("posegraph")
        if ours is None:
            continue
        for name, theirs in errors[f].items():
            if name == "posegraph" or theirs is None:
                continue
            for k, label in enumerate(angle_labels):
                cells += 1
                if ours[k] <= theirs[k]:
                    continue
                if ours[k] > ROUNDING:
                    above.append(f"{FUNCTIONS[f]} at angle {label}: posegraph {fmt(ours[k])}, {name} {fmt(theirs[k])}")
                    continue
                count, worst, peer = rounding.get((f, name), (0, 0.0, 0.0))
                rounding[(f, name)] = (count + 1, *((ours[k], theirs[k]) if ours[k] > worst else (worst, peer)))
    return cells, above, rounding


def render(libs, missing, errors, problems, speed, args, angle_labels, total) -> str:
    from posegraph.lie import accuracy

    lines = ["## SE(3) kernels (`scripts/bench_lie_peers.py`)", ""]
    lines.append(f"Machine: {report.machine()}. Total run time {total / 60:.1f} min.")
    lines.append("")
    not_run = "; not run: " + "; ".join(f"{k} ({v})" for k, v in missing.items()) if missing else ""
    lines.append("Libraries: " + "; ".join(f"{lib.name} {lib.version}" for lib in libs) + not_run + ".")
    lines.append("")
    lines.append(
        f"Accuracy: {args.samples} twists per rotation angle (posegraph's accuracy grid: random unit axes, "
        f"`|rho|` uniform in [0, {accuracy.RHO_MAX:g}], the largest always in; seed {args.seed}), the same twists "
        "for every library; a cell is the largest relative error `||f - f_ref||_F / max(1, ||f_ref||_F)` "
        "against 50-digit series references (`posegraph.lie.reference`). `log` gets the float64 rounding "
        "of the exact `exp(xi)` and is judged against `xi`. Every peer is converted to posegraph's "
        "conventions (`[rho, phi]` order, left Jacobian, `J_right(xi) = J(-xi)`); n/a: the library does "
        "not offer the function."
    )
    lines.append("")
    derived = []
    for lib in libs:
        for f, how in lib.notes.items():
            derived.append(f"{lib.name} {FUNCTIONS[f]}: `{how}`")
    if derived:
        lines.append("Derived from what the peer offers: " + "; ".join(derived) + ".")
        lines.append("")
    header = ["library"] + list(angle_labels) + ["max"]
    for f, title in FUNCTIONS.items():
        rows = []
        for lib in libs:
            e = errors[f][lib.name]
            cells = ["n/a"] * (len(angle_labels) + 1) if e is None else [fmt(x) for x in e] + [fmt(max(e))]
            rows.append([lib.name] + cells)
        lines += [f"### {title}", "", report.table(header, rows), ""]
    if problems:
        refused = "; ".join(f"{lib} {FUNCTIONS[f]}: {msg}" for (f, lib), msg in problems.items())
        lines.append(f"Inputs a peer refused (counted as `fail`): {refused}.")
        lines.append("")
    cells, above, rounding = comparisons(errors, angle_labels)
    lines.append("### posegraph against every peer, function by function and angle by angle")
    lines.append("")
    strict = len(above) + sum(c for c, _, _ in rounding.values())
    lines.append(
        f"{cells} comparisons (function x angle x peer). posegraph's error is at most the peer's in "
        f"{cells - strict}; it is above the peer's but at the rounding level (at most {ROUNDING:g}, "
        f"a few units in the last place) in {strict - len(above)}; above the peer's and above the "
        f"rounding level in {len(above)}" + (":" if above else ".")
    )
    lines.append("")
    if above:
        lines += [f"- {x}" for x in above]
        lines.append("")
    if rounding:
        rows = [[FUNCTIONS[f], name, str(c), fmt(w), fmt(p)] for (f, name), (c, w, p) in rounding.items()]
        lines.append(
            "The rounding-level cells, by function and peer (the largest posegraph error among them, "
            "and the peer's error in that cell):"
        )
        lines.append("")
        lines.append(report.table(["function", "peer", "cells", "posegraph", "peer"], rows, "llrrr"))
        lines.append("")
    rows = []
    for lib in libs:
        row = [lib.name]
        for f in FUNCTIONS:
            e = errors[f][lib.name]
            if e is None:
                row.append("n/a")
                continue
            k = int(np.argmax(e))
            row.append(f"{fmt(e[k])} (at {angle_labels[k]})")
        rows.append(row)
    worst = report.table(["library"] + list(FUNCTIONS.values()), rows)
    lines += ["Worst error over all angles (and where):", "", worst, ""]
    lines.append("![error against angle, log-log](benchmarks_lie.png)")
    lines.append("")
    lines.append(f"### Throughput: exp and log of {args.n:,} twists")
    lines.append("")
    lines.append(
        "Seconds per 1,000,000 elements (median of "
        f"{args.repeat}); exp returns 4x4 matrices, log takes 4x4 matrices (the same for every library). "
        "Libraries without batched functions run a Python loop, extrapolated. jax's compiled kernels may use "
        "every core (here 2); numpy code and the loops use one."
    )
    lines.append("")
    rows = []
    for lib in libs:
        s = speed[lib.name]
        rows.append(
            [lib.name, f"{s['exp']:.3g}", f"{1 / s['exp']:.3g}", f"{s['log']:.3g}", f"{1 / s['log']:.3g}", s["how"]]
        )
        if "exp_native" in s:
            rows.append(
                [
                    f"{lib.name}, own parameters",
                    f"{s['exp_native']:.3g}",
                    f"{1 / s['exp_native']:.3g}",
                    f"{s['log_native']:.3g}",
                    f"{1 / s['log_native']:.3g}",
                    "exp to / log from its wxyz + xyz parameters instead of 4x4 matrices",
                ]
            )
    lines.append(report.table(["library", "exp s", "exp M/s", "log s", "log M/s", "how"], rows, "lrrrrl"))
    lines.append("")
    jax_rows = [
        f"{n}: first call {speed[n]['exp_first']:.2f} s (exp), {speed[n]['log_first']:.2f} s (log) including "
        "jit compilation"
        for n in speed
        if n == "jaxlie"
    ]
    if jax_rows:
        lines.append("Compilation: " + "; ".join(jax_rows) + ".")
        lines.append("")
    return "\n".join(lines)


def plot(libs, errors, angles, labels, path: Path) -> None:
    """Top row: error against the angle (log-log); bottom row: against pi - angle, for angles >= 1."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from posegraph.io.atomic import atomic_path

    angles = np.asarray(angles, dtype=float)
    x_small = np.where(angles > 0, angles, 1e-17)
    near = angles >= 1.0
    x_pi = np.pi - angles[near]
    fig, axes = plt.subplots(2, len(FUNCTIONS), figsize=(4.0 * len(FUNCTIONS), 6.6), sharey=True)
    styles = ["o-", "s--", "^--", "v--", "D--", "x--", "P--"]
    colors = ["C3", "C1", "C2", "C0", "C9", "C4", "C5"]
    for col, (f, title) in enumerate(FUNCTIONS.items()):
        for k, lib in enumerate(libs):
            e = errors[f][lib.name]
            if e is None:
                continue
            y = np.array([min(max(v, FLOOR), 1e3) for v in e])
            kw = dict(
                label=lib.name,
                color=colors[k % len(colors)],
                lw=2.4 if lib.name == "posegraph" else 1.2,
                ms=4,
                zorder=3 if lib.name == "posegraph" else 2,
            )
            axes[0, col].plot(x_small, y, styles[k % len(styles)], **kw)
            axes[1, col].plot(x_pi, y[near], styles[k % len(styles)], **kw)
        axes[0, col].set_title(title, fontsize=10)
        axes[0, col].set_xlabel("rotation angle, rad (0 drawn at 1e-17)", fontsize=8)
        axes[1, col].set_xlabel("pi - rotation angle, rad (angles 1 ... pi - 1e-6)", fontsize=8)
        for ax in axes[:, col]:
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=7)
    for ax in axes[:, 0]:
        ax.set_ylabel(f"max relative error (exact 0 at {FLOOR:g})", fontsize=8)
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=len(names), fontsize=8, frameon=False)
    fig.suptitle(
        "SE(3) kernels against 50-digit references (posegraph's conventions): near 0 (top), near pi (bottom)",
        fontsize=11,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 0.96))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)


def main() -> None:
    from posegraph.lie import accuracy

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=20, help="twists per angle (default 20)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--n", type=int, default=1_000_000, help="elements for throughput (default 1e6)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per throughput figure, median (default 3)")
    parser.add_argument("--loop-n", type=int, default=20_000, help="elements timed for per-element loops")
    parser.add_argument(
        "--numpy1-python",
        default="",
        help="interpreter with numpy<2 and sophuspy, for Sophus (it crashes under numpy 2)",
    )
    parser.add_argument("--no-write", action="store_true", help="print only; leave docs/ alone")
    args = parser.parse_args()
    warnings.simplefilter("ignore")

    started = time.perf_counter()
    rng = np.random.default_rng(args.seed)
    grid = [accuracy.samples(a, args.samples, rng) for a in accuracy.ANGLES]
    refs = references(grid)
    print(f"references: {time.perf_counter() - started:.1f} s", flush=True)

    libs, missing = [], {}
    with tempfile.TemporaryDirectory(prefix="bench_lie_peers_") as tmp:
        for name, factory in lie.FACTORIES.items():
            works, why = lie.probe(name, sys.executable)
            try:
                if works:
                    libs.append(factory())
                elif args.numpy1_python and lie.probe(name, args.numpy1_python)[0]:
                    libs.append(remote(name, args, refs, tmp))
                else:
                    missing[name] = why + ("" if args.numpy1_python else "; see --numpy1-python")
            except Exception as exc:  # a peer that does not install or import is reported, not fatal
                missing[name] = f"{type(exc).__name__}: {exc}".splitlines()[0]
    print("libraries:", ", ".join(f"{lib.name} {lib.version}" for lib in libs), "| missing:", missing or "none")
    errors, problems = accuracy_table(libs, refs)
    for f, title in FUNCTIONS.items():
        print(title)
        for lib in libs:
            e = errors[f][lib.name]
            print(f"  {lib.name:<16} " + ("n/a" if e is None else " ".join(f"{fmt(v):>7}" for v in e)))
    print(f"accuracy done: {time.perf_counter() - started:.1f} s", flush=True)
    speed = throughput(libs, args.n, args.repeat, args.loop_n)
    total = time.perf_counter() - started

    body = render(libs, missing, errors, problems, speed, args, accuracy.ANGLE_LABELS, total)
    print()
    print(body)
    if not args.no_write:
        from posegraph.io.atomic import write_json

        report.write_section("bench_lie_peers", body)
        docs = report.REPO / "docs"
        write_json(
            docs / "benchmarks_lie.json",
            {
                "machine": report.machine(),
                "libraries": {lib.name: lib.version for lib in libs},
                "missing": missing,
                "angles": list(accuracy.ANGLE_LABELS),
                "errors": errors,
                "problems": {f"{f} {n}": m for (f, n), m in problems.items()},
                "throughput": speed,
            },
        )
        plot(libs, errors, accuracy.ANGLES, accuracy.ANGLE_LABELS, docs / "benchmarks_lie.png")
        print(f"wrote {report.DOC}, {docs / 'benchmarks_lie.png'}, {docs / 'benchmarks_lie.json'}")


if __name__ == "__main__":
    main()
