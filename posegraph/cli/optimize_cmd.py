"""posegraph optimize INPUT -o OUTPUT.g2o: optimise a pose graph, write it, report."""

from __future__ import annotations

import argparse
import sys

from .common import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, UsageError, add_quiet, require_writable, say, table


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name,
        help="optimise a g2o pose graph",
        description="Optimise a g2o pose graph (a path or a bundled dataset name, see 'posegraph datasets') "
        "and write the result as g2o, full precision, every other line of the input kept.",
    )
    p.add_argument("input", help="a g2o file, a bundled dataset name (sphere2500) or gtsam:NAME")
    p.add_argument("-o", "--output", help="where to write the optimised graph (g2o; .gz compresses)")
    p.add_argument("--backend", default="document", choices=["document", "gtsam", "gtsam-custom"],
                   help="document: the sheet's factors in posegraph's own LM (3D; default, 2D graphs go to gtsam); "
                        "gtsam: GTSAM's built-in factors and optimisers; gtsam-custom: the sheet's factors "
                        "as gtsam.CustomFactor (slow, for cross-checks)")  # fmt: skip
    p.add_argument("--init", default="auto", choices=["auto", "file", "chordal", "spanning-tree"],
                   help="initial guess: auto (chordal when it costs less than the file's poses), the file's "
                        "poses, the chordal relaxation, or edges composed along a spanning tree")  # fmt: skip
    p.add_argument("--robust", default="none", metavar="LOSS",
                   help="robust loss on each edge: huber:K, cauchy:K (K in whitened units) or none (default)")
    p.add_argument("--optimizer", default="lm", choices=["lm", "gn", "dogleg", "gnc"],
                   help="with --backend gtsam: Levenberg-Marquardt (default), Gauss-Newton, Dogleg, or "
                        "graduated non-convexity for outliers")  # fmt: skip
    p.add_argument("--max-iters", type=int, default=100, metavar="N", help="iteration limit (default 100)")
    p.add_argument("--rel-tol", type=float, default=1e-8, metavar="TOL",
                   help="stop when the cost decreases by less than TOL relative (default 1e-8)")
    p.add_argument("--plot", metavar="FILE.png", help="before/after trajectories and cost per iteration (PNG)")
    p.add_argument("--report", metavar="FILE.json",
                   help="initial_cost, final_cost, iterations, time_s, backend, init, termination, history")
    add_quiet(p)


def run(args: argparse.Namespace) -> int:
    from factors import parse_loss

    from ..io import datasets
    from ..io.atomic import atomic_outputs, json_bytes, write_bytes
    from ..io.g2o import encode_g2o
    from ..optimizer import LMParams, solve

    for flag, path in (("--output", args.output), ("--plot", args.plot), ("--report", args.report)):
        require_writable(flag, path)
    if args.max_iters < 1:
        raise UsageError("--max-iters must be at least 1")
    if not args.rel_tol >= 0:
        raise UsageError("--rel-tol must be a number >= 0")
    try:
        loss = parse_loss(args.robust)
    except ValueError as exc:
        raise UsageError(f"--robust: {exc}") from None

    graph = datasets.load(args.input)
    backend = args.backend
    if graph.dim == 2 and backend == "document":
        backend = "gtsam"
        say(args, "2D graph: using the gtsam backend (the document backend is for SE(3))")
    if backend == "gtsam-custom" and graph.dim == 2:
        raise UsageError("--backend gtsam-custom is for 3D graphs")
    if args.optimizer != "lm" and backend != "gtsam":
        raise UsageError(f"--optimizer {args.optimizer} needs --backend gtsam")
    if args.optimizer == "gnc" and loss is not None:
        raise UsageError("--optimizer gnc makes every edge robust itself: leave out --robust")
    say(args, f"{graph.source}: {graph.dim}D, {graph.num_vertices} vertices, {graph.num_edges} edges; "
              f"backend {backend}, init {args.init}")  # fmt: skip

    def progress(it) -> None:
        if it.iteration == 0:
            say(args, f"{'iter':>5} {'cost':>18} {'lambda':>9} {'time s':>8}")
        say(args, f"{it.iteration:>5} {it.cost:18.10g} {it.lambda_:9.1e} {it.time_s:8.2f}")

    params = LMParams(max_iters=args.max_iters, relative_tol=args.rel_tol)
    result = solve(graph, backend=backend, init=args.init, loss=loss, optimizer=args.optimizer,
                   params=params, progress=progress)  # fmt: skip
    for note in result.notes:
        say(args, note)
    if result.termination == "interrupted":
        print("posegraph optimize: interrupted; nothing written", file=sys.stderr)
        return EXIT_INTERRUPTED

    optimised = graph.with_poses(result.poses)
    report = None
    if args.report:
        report = result.to_dict()
        report.update(input=str(args.input), vertices=graph.num_vertices, edges=graph.num_edges,
                      dim=graph.dim, robust=args.robust, optimizer=args.optimizer)  # fmt: skip
    with atomic_outputs(args.output, args.report, args.plot) as (out, rep, plot):  # all or none
        if out:
            write_bytes(out, encode_g2o(optimised, args.output.endswith(".gz")))
        if rep:
            write_bytes(rep, json_bytes(report))
        if plot:
            from ..plots import plot_optimization

            plot_optimization(plot, graph.poses, result.poses, [h.cost for h in result.history],
                              title=f"{graph.source}: {backend}, init {result.init}",
                              edges=(graph.edge_i, graph.edge_j), file_cost=result.file_cost)  # fmt: skip
    print(table(
        ["vertices", "edges", "file cost", "start cost", "final cost", "iterations", "time s", "init", "termination"],
        [[graph.num_vertices, graph.num_edges, result.file_cost, result.initial_cost, result.final_cost,
          result.iterations, round(result.time_s, 3), result.init, result.termination]],
    ))  # fmt: skip
    for flag, path in (("written", args.output), ("report", args.report), ("plot", args.plot)):
        if path:
            say(args, f"{flag}: {path}")
    if result.termination in ("converged: cost below tolerance", "nothing to optimise"):
        return EXIT_OK  # already at zero cost, or every pose fixed: nothing to improve
    if not result.improved:
        print("posegraph optimize: the optimisation did not reduce the cost", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
