"""posegraph conventions: Jacobians of SE(3) in every chart, with numbers; exact vs approximate on a graph.

The numbers come from ``posegraph.conventions`` (``jacobians``, ``check_jacobians``, ``compare_jacobians``);
this module parses, prints and writes.
"""

from __future__ import annotations

import argparse
import sys

from .common import (
    EXIT_FAILED,
    EXIT_OK,
    UsageError,
    add_force,
    add_information,
    check_files,
    outputs,
    progress_printer,
    say,
    usage_errors,
)
from .optimize_cmd import graph_file

__all__ = ["HELP", "DESCRIPTION", "DEFAULT_CHARTS", "MATRICES", "add_arguments", "run"]

HELP = "compare Jacobian conventions (charts, conversions, exact vs approximate)"
DESCRIPTION = (
    "For a twist (or N random ones): each chart's exp and log Jacobians and the between-factor "
    "Jacobians, the conversion between two charts, and the error of each against central differences. "
    "With --graph: the same graph optimised with exact, identity (J ~ 1), first-order "
    "(J ~ 1 + xi^/2) Jacobians and in the right chart."
)
DEFAULT_CHARTS = ("barfoot", "gtsam")
MATRICES = (
    ("exp Jacobian", "exp_jacobian"),
    ("log Jacobian", "log_jacobian"),
    ("between H_i", "between_H_i"),
    ("between H_j", "between_H_j"),
    ("adjoint Ad(T)", "adjoint"),
)


def _charts_epilog() -> str:
    """'Charts: barfoot = left = posegraph (left, [rho, phi]; ...), ...' from the library's tables."""
    from ..conventions import ALIASES, CHARTS

    names = [" = ".join([name, *(a for a, target in ALIASES.items() if target == name)]) for name in CHARTS]
    return "Charts: " + ", ".join(f"{n} ({c.label}; {c.used_by})" for n, c in zip(names, CHARTS.values())) + "."


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags; the chart names and the starts are the library's."""
    from ..conventions import DEFAULT_TWIST
    from ..optimizer import INITS

    p.epilog = _charts_epilog()
    what = p.add_mutually_exclusive_group()
    what.add_argument(
        "--xi",
        nargs=6,
        type=float,
        metavar=("R1", "R2", "R3", "P1", "P2", "P3"),
        help=f"a twist [rho, phi] in the sheet's order (default: {' '.join(f'{v:g}' for v in DEFAULT_TWIST)})",
    )
    what.add_argument("--random", type=int, metavar="N", help="N random twists (angles up to pi - 1e-4, tiny ones too)")
    what.add_argument(
        "--graph", metavar="INPUT", help="a 3D g2o file or dataset: optimise it with each Jacobian variant"
    )
    p.add_argument(
        "--chart",
        action="append",
        metavar="NAME",
        help=f"a chart to show (twice: the pair to convert between; default {' and '.join(DEFAULT_CHARTS)})",
    )
    p.add_argument("--init", default=INITS[0], choices=INITS, help="with --graph: the common start (default auto)")
    add_information(p)
    p.add_argument("--max-iters", type=int, default=100, metavar="N", help="with --graph: iteration limit")
    p.add_argument("--plot", metavar="FILE.png", help="with --graph: cost per iteration of every variant (log scale)")
    p.add_argument("--report", metavar="FILE.json", help="the numbers, as JSON (not written if a check fails)")
    add_force(p)


def _matrix(m, indent: str = "    ") -> str:
    return "\n".join(indent + " ".join(f"{v:11.6f}" for v in row) for row in m)


def _numbers(v) -> str:
    return ", ".join(f"{x:g}" for x in v)


def _one_twist(xi_sheet, charts) -> dict:
    """Print every chart's matrices at one twist and the conversion between the first and last; their JSON."""
    import numpy as np

    from .. import conventions as cv
    from ..lie import se3

    report: dict = {"charts": {}}
    print(
        f"xi = [{_numbers(xi_sheet)}] ([rho, phi]), |phi| = {np.linalg.norm(xi_sheet[3:]):.6g} rad; "
        "T = exp(xi); between example: T_i = T, T_j = T T, Z = exp(0.9 xi)"
    )
    for c in charts:
        m = cv.jacobians(c, xi_sheet)
        print(f"\nchart {c.name} ({c.label}; {c.used_by}); xi in this chart = [{_numbers(m['xi'])}]")
        for label, key in MATRICES:
            print(f"  {label}:\n{_matrix(m[key])}")
        keys = ("exp_jacobian", "log_jacobian", "between_error", "between_H_i", "between_H_j")
        report["charts"][c.name] = {k: m[k].tolist() for k in keys}
    a, b = charts[0], charts[-1]
    m = cv.tangent_map(a, b, se3.exp(xi_sheet))
    print(
        f"\nconversion {a.name} -> {b.name} at T: d_{b.name} = M d_{a.name}, M = S_b^T Ad(T)^-s_b Ad(T)^s_a S_a "
        "(vectors M d, covariances M S M^T, information M^-T O M^-1, Jacobians H M^-1):"
    )
    print(_matrix(m))
    report["conversion"] = {"from": a.name, "to": b.name, "M": m.tolist()}
    return report


def _twist_report(args: argparse.Namespace, charts) -> int:
    """The matrices (one twist) and the errors against central differences (every twist)."""
    import numpy as np

    from .. import conventions as cv
    from ..io.atomic import json_bytes
    from ..io.tables import table

    if args.random is not None:
        with usage_errors({"n": "--random"}):
            xis = cv.sample_twists(args.random)
    else:
        xis = np.array([args.xi or cv.DEFAULT_TWIST], dtype=float)
    report: dict = {"twists": xis.tolist(), "charts": {}}
    if len(xis) == 1:
        report.update(_one_twist(xis[0], charts))
    checks = cv.check_jacobians(charts, xis)
    rows = [[c.name, c.label] + [f"{checks.charts[c.name][k]:.1e}" for k in cv.JACOBIANS] for c in charts]
    print(f"\nmax abs error against five-point central differences (h = {checks.step:g}) over {len(xis)} twist(s):")
    print(table(["chart", "side, order", "exp J", "log J", "between H_i", "between H_j"], rows, align="<<>>>>"))
    print(f"conversion {checks.conversion_from} -> {checks.conversion_to}: {checks.conversion_error:.2e}")
    report["checks"] = checks.to_dict()
    if not checks.passed:
        print("posegraph conventions: a Jacobian check failed; nothing written", file=sys.stderr)
        return EXIT_FAILED
    if args.report:
        with outputs(args, ("--report", args.report)) as out:
            out.write(0, json_bytes(report))
    return EXIT_OK


def _graph_report(args: argparse.Namespace) -> int:
    """The graph optimised with each Jacobian variant from one start: a table, a plot, a report."""
    from ..conventions.variants import compare_jacobians
    from ..io import datasets
    from ..io.atomic import json_bytes
    from ..io.tables import table
    from ..optimizer import LMParams

    with usage_errors({"max_iters": "--max-iters"}):
        params = LMParams(max_iters=args.max_iters)
    graph = datasets.load(args.graph, information=args.information)
    say(args, f"{graph.source}: {graph.num_vertices} vertices, {graph.num_edges} edges; init {args.init}")
    with usage_errors("--graph"):
        used, results = compare_jacobians(
            graph, args.init, params, lambda name, it: progress_printer(args, f"  {name:<14} ")(it)
        )
    best = min(r.final_cost for _, r in results)
    scale = best if best > 0 else 1.0  # relative to the best cost; absolute when the best is zero
    above = [(r.final_cost - best) / scale for _, r in results]
    rows = [
        [name, r.iterations, f"{r.final_cost:.10g}", f"{d:.1e}", f"{r.time_s:.3f}", r.termination]
        for (name, r), d in zip(results, above)
    ]
    print(f"{graph.source}, start: {used}, cost {results[0][1].initial_cost:.10g}")
    print(table(["Jacobians", "iterations", "final cost", "above best", "time s", "termination"], rows, align="<>>>><"))
    with outputs(args, ("--plot", args.plot), ("--report", args.report)) as out:
        if args.plot:
            from ..plots import plot_cost_curves

            with out.writing(0) as plot:
                plot_cost_curves(
                    plot,
                    {name: [h.cost for h in r.history] for name, r in results},
                    title=f"{graph.source}: cost per iteration, start {used}",
                )
        if args.report:
            variants = {name: r.to_dict() for name, r in results}
            out.write(1, json_bytes({"graph": args.graph, "init": used, "variants": variants}))
    return EXIT_OK


def run(args: argparse.Namespace) -> int:
    """--graph: the variants on a graph; else the charts at a twist (or N)."""
    from .. import conventions as cv

    source = graph_file(args.graph) if args.graph else None
    check_files(args, [("--graph", args.graph, source)], [("--report", args.report), ("--plot", args.plot)])
    if args.graph:
        return _graph_report(args)
    if args.plot:
        raise UsageError("--plot goes with --graph")
    with usage_errors("--chart"):
        charts = [cv.chart(n) for n in (args.chart or DEFAULT_CHARTS)]
    return _twist_report(args, charts)
