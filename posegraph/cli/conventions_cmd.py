"""posegraph conventions: Jacobians of SE(3) in every chart, with numbers; exact vs approximate on a graph."""

from __future__ import annotations

import argparse

import numpy as np

from .common import EXIT_FAILED, EXIT_OK, UsageError, add_quiet, require_writable, say, table

_DEFAULT_XI = (0.5, -1.0, 2.0, 0.3, -0.6, 1.2)
CHECK_TOL = 1e-9


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name,
        help="compare Jacobian conventions (charts, conversions, exact vs approximate)",
        description="For a twist (or N random ones): each chart's exp and log Jacobians and the between-factor "
        "Jacobians, the conversion between two charts, and the error of each against central differences. "
        "With --graph: the same graph optimised with exact, identity (J ~ 1), first-order "
        "(J ~ 1 + xi^/2) Jacobians and in the right chart.",
        epilog="Charts: barfoot (left, [rho, phi]; the sheet, posegraph), gtsam (right, [omega, v]), "
        "sophus = manif = jaxlie (right, [v, omega]), left-rot (left, [omega, v]).",
    )
    what = p.add_mutually_exclusive_group()
    what.add_argument("--xi", nargs=6, type=float, metavar=("R1", "R2", "R3", "P1", "P2", "P3"),
                      help="a twist [rho, phi] in the sheet's order (default: 0.5 -1 2 0.3 -0.6 1.2)")
    what.add_argument("--random", type=int, metavar="N", help="N random twists (angles up to pi - 1e-4, tiny ones too)")
    what.add_argument("--graph", metavar="INPUT", help="a 3D g2o file or dataset: optimise it with each Jacobian variant")
    p.add_argument("--chart", action="append", metavar="NAME", help="a chart to show (twice: the pair to convert between; "
                   "default barfoot and gtsam)")  # fmt: skip
    p.add_argument("--init", default="auto", choices=["auto", "file", "chordal", "spanning-tree"],
                   help="with --graph: the common start (default auto)")
    p.add_argument("--max-iters", type=int, default=100, metavar="N", help="with --graph: iteration limit")
    p.add_argument("--plot", metavar="FILE.png", help="with --graph: cost per iteration of every variant (log scale)")
    p.add_argument("--report", metavar="FILE.json", help="the numbers, as JSON")
    add_quiet(p)


def _matrix(m: np.ndarray, indent: str = "    ") -> str:
    return "\n".join(indent + " ".join(f"{v:11.6f}" for v in row) for row in m)


def _checks(charts, xis: np.ndarray) -> tuple[list[list], dict]:
    """Max abs error against central differences of each chart's Jacobians over the twists."""
    from .. import conventions as cv
    from ..lie import se3
    from ..lie.numerical import numerical_jacobian

    a, b = charts[0], charts[-1]
    errors = {c.name: {"exp": 0.0, "log": 0.0, "H_i": 0.0, "H_j": 0.0} for c in charts}
    conv = 0.0
    for xi_sheet in xis:
        t = se3.exp(xi_sheet)
        tj, z = t @ t, se3.exp(0.9 * xi_sheet)
        for c in charts:
            xi = c.from_sheet(xi_sheet)
            e_exp = np.abs(c.exp_jacobian(xi) - numerical_jacobian(lambda d: c.local(t, c.exp(xi + d)), np.zeros(6)))
            err = errors[c.name]
            err["exp"] = max(err["exp"], float(e_exp.max()))
            if np.linalg.norm(xi_sheet[3:]) < np.pi - 1e-3:
                num = numerical_jacobian(lambda d: c.log(c.perturb(t, d)), np.zeros(6))
                err["log"] = max(err["log"], float(np.abs(c.log_jacobian(t) - num).max()))
            _, hi, hj = cv.between_jacobians(c, t, tj, z)
            f = lambda ti, tjj: c.from_sheet(se3.log(se3.inverse(ti @ z) @ tjj))  # noqa: E731
            err["H_i"] = max(err["H_i"], float(np.abs(hi - numerical_jacobian(lambda d: f(c.perturb(t, d), tj), np.zeros(6))).max()))
            err["H_j"] = max(err["H_j"], float(np.abs(hj - numerical_jacobian(lambda d: f(t, c.perturb(tj, d)), np.zeros(6))).max()))
        num = numerical_jacobian(lambda d: b.local(t, a.perturb(t, d)), np.zeros(6))
        conv = max(conv, float(np.abs(cv.tangent_map(a, b, t) - num).max()))
    rows = [[c.name, c.label] + [f"{errors[c.name][k]:.1e}" for k in ("exp", "log", "H_i", "H_j")] for c in charts]
    return rows, {"charts": errors, "conversion": {"from": a.name, "to": b.name, "max_abs_error": conv}}


def _twist_report(args, charts) -> int:
    from .. import conventions as cv
    from ..io.atomic import write_json
    from ..lie.numerical import NUMERICAL_STEP
    from ..lie import se3

    if args.random is not None:
        if args.random < 1:
            raise UsageError("--random needs N >= 1")
        rng = np.random.default_rng(0)
        angles = np.concatenate([[0.0, 1e-9, 1e-5, np.pi - 1e-4], rng.uniform(0, np.pi - 1e-4, max(0, args.random - 4))])
        angles = angles[: args.random]
        axis = rng.normal(size=(len(angles), 3))
        axis /= np.linalg.norm(axis, axis=1, keepdims=True)
        xis = np.concatenate([rng.normal(scale=2.0, size=(len(angles), 3)), angles[:, None] * axis], axis=1)
    else:
        xis = np.array([args.xi if args.xi else _DEFAULT_XI], dtype=float)
    a, b = charts[0], charts[-1]
    report: dict = {"twists": xis.tolist(), "charts": {}}
    if len(xis) == 1:
        xi_sheet = xis[0]
        t = se3.exp(xi_sheet)
        tj, z = t @ t, se3.exp(0.9 * xi_sheet)
        print(f"xi = [{', '.join(f'{v:g}' for v in xi_sheet)}] ([rho, phi]), |phi| = {np.linalg.norm(xi_sheet[3:]):.6g} rad; "
              "T = exp(xi); between example: T_i = T, T_j = T T, Z = exp(0.9 xi)")  # fmt: skip
        for c in charts:
            xi = c.from_sheet(xi_sheet)
            e, hi, hj = cv.between_jacobians(c, t, tj, z)
            print(f"\nchart {c.name} ({c.label}; {c.used_by}); xi in this chart = [{', '.join(f'{v:g}' for v in xi)}]")
            for label, m in (("exp Jacobian", c.exp_jacobian(xi)), ("log Jacobian", c.log_jacobian(t)),
                             ("between H_i", hi), ("between H_j", hj), ("adjoint Ad(T)", c.adjoint(t))):  # fmt: skip
                print(f"  {label}:\n{_matrix(m)}")
            report["charts"][c.name] = {"exp_jacobian": c.exp_jacobian(xi).tolist(), "log_jacobian": c.log_jacobian(t).tolist(),
                                        "between_error": e.tolist(), "between_H_i": hi.tolist(), "between_H_j": hj.tolist()}  # fmt: skip
        m = cv.tangent_map(a, b, t)
        print(f"\nconversion {a.name} -> {b.name} at T: d_{b.name} = M d_{a.name}, M = S_b^T Ad(T)^-s_b Ad(T)^s_a S_a "
              "(vectors M d, covariances M S M^T, information M^-T O M^-1, Jacobians H M^-1):")  # fmt: skip
        print(_matrix(m))
        report["conversion"] = {"from": a.name, "to": b.name, "M": m.tolist()}
    rows, checks = _checks(charts, xis)
    print(f"\nmax abs error against five-point central differences (h = {NUMERICAL_STEP:g}) over {len(xis)} twist(s):")
    print(table(["chart", "side, order", "exp J", "log J", "between H_i", "between H_j"], rows, align="<<>>>>"))
    print(f"conversion {a.name} -> {b.name}: {checks['conversion']['max_abs_error']:.2e}")
    report["checks"] = checks
    if args.report:
        write_json(args.report, report)
    worst = max([max(e.values()) for e in checks["charts"].values()] + [checks["conversion"]["max_abs_error"]])
    return EXIT_OK if worst < CHECK_TOL else EXIT_FAILED


def _graph_report(args) -> int:
    from ..io import datasets
    from ..io.atomic import atomic_outputs, json_bytes, write_bytes
    from ..optimizer import LMParams
    from ..conventions.variants import compare_jacobians

    graph = datasets.load(args.graph)
    if graph.dim != 3:
        raise UsageError("--graph needs a 3D graph (the comparison runs the document backend)")
    say(args, f"{graph.source}: {graph.num_vertices} vertices, {graph.num_edges} edges; init {args.init}")

    def progress(name, it) -> None:
        say(args, f"  {name:<14} iter {it.iteration:>3}  cost {it.cost:.10g}")

    used, results = compare_jacobians(graph, args.init, LMParams(max_iters=args.max_iters), progress)
    best = min(r.final_cost for _, r in results)
    scale = best if best > 0 else 1.0  # relative to the best cost; absolute when the best is zero
    rows = [[name, r.iterations, f"{r.final_cost:.10g}", f"{(r.final_cost - best) / scale:.1e}", f"{r.time_s:.3f}",
             r.termination] for name, r in results]  # fmt: skip
    print(f"{graph.source}, start: {used}, cost {results[0][1].initial_cost:.10g}")
    print(table(["Jacobians", "iterations", "final cost", "above best", "time s", "termination"], rows, align="<>>>><"))
    with atomic_outputs(args.plot, args.report) as (plot, rep):
        if plot:
            from ..plots import plot_cost_curves

            plot_cost_curves(plot, {name: [h.cost for h in r.history] for name, r in results},
                             title=f"{graph.source}: cost per iteration, start {used}")  # fmt: skip
        if rep:
            write_bytes(rep, json_bytes({"graph": args.graph, "init": used,
                                         "variants": {name: r.to_dict() for name, r in results}}))  # fmt: skip
    return EXIT_OK


def run(args: argparse.Namespace) -> int:
    from .. import conventions as cv

    require_writable("--report", args.report)
    require_writable("--plot", args.plot)
    if args.graph:
        return _graph_report(args)
    if args.plot:
        raise UsageError("--plot goes with --graph")
    try:
        charts = [cv.chart(n) for n in (args.chart or ["barfoot", "gtsam"])]
    except ValueError as exc:
        raise UsageError(f"--chart: {exc}") from None
    return _twist_report(args, charts)
