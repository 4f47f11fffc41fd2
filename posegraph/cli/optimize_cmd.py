"""posegraph optimize INPUT -o OUTPUT.g2o: optimise a pose graph, write it, report."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from . import signals
from .common import (
    EXIT_FAILED,
    EXIT_OK,
    add_force,
    add_information,
    check_files,
    choices_help,
    outputs,
    progress_printer,
    say,
    show_outputs,
    usage_errors,
)

__all__ = [
    "HELP",
    "DESCRIPTION",
    "SOLVE_FLAGS",
    "LM_FLAGS",
    "DONE",
    "add_arguments",
    "graph_file",
    "information_report",
    "rejection_report",
    "without_edges",
    "run",
]

HELP = "optimise a g2o pose graph"
DESCRIPTION = (
    "Optimise a g2o pose graph (a path or a bundled dataset name, see 'posegraph datasets') "
    "and write the result as g2o, full precision, every other line of the input kept."
)
SOLVE_FLAGS = {
    "backend": "--backend",
    "init": "--init",
    "optimizer": "--optimizer",
    "loss": "--robust",
    "robust": "--robust",
    "known_inliers": "--known-inliers",
}
LM_FLAGS = {"max_iters": "--max-iters", "relative_tol": "--rel-tol"}
DONE = ("converged: cost below tolerance", "nothing to optimise")  # nothing left to improve: not a failure


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags; their choices are the optimiser's."""
    from ..optimizer import BACKEND_ALIASES, BACKENDS, INITS, KNOWN_INLIERS, OPTIMIZERS

    aliases = ", ".join(f"'{old}' is an old name of {new}" for old, new in BACKEND_ALIASES.items())
    p.add_argument("input", help="a g2o file, - for standard input, a bundled dataset name (sphere2500) or gtsam:NAME")
    p.add_argument("-o", "--output", help="where to write the optimised graph (g2o; .gz compresses)")
    p.add_argument(
        "--backend",
        default=BACKENDS[0],
        choices=(*BACKENDS, *BACKEND_ALIASES),
        metavar=choices_help(BACKENDS),
        help="posegraph: the sheet's factors in posegraph's own Levenberg-Marquardt (3D; default, 2D graphs go to "
        "gtsam); gtsam: GTSAM's built-in factors and optimisers; gtsam-custom: the sheet's factors as "
        f"gtsam.CustomFactor (slow, for cross-checks); {aliases}",
    )
    p.add_argument(
        "--init",
        default=INITS[0],
        choices=INITS,
        help="initial guess: auto (chordal when it costs less than the file's poses; with --robust gnc, 3D, "
        "posegraph backend: the robust chordal guess when its TLS cost is lower), the file's poses, the chordal "
        "relaxation, or edges composed along a spanning tree",
    )
    p.add_argument(
        "--robust",
        default="none",
        metavar="LOSS",
        help="robust loss on each edge: huber:K, cauchy:K (K in whitened units), none (default), or gnc / "
        "gnc:THRESH: graduated non-convexity with truncated least squares, rejecting outlier edges (THRESH on the "
        "squared whitened residual; default the chi-square 0.99 quantile, 16.81 in 3D, 11.34 in 2D)",
    )
    _add_gnc_arguments(p, KNOWN_INLIERS)
    p.add_argument(
        "--optimizer",
        default=OPTIMIZERS[0],
        choices=OPTIMIZERS,
        help="with --backend gtsam: Levenberg-Marquardt (default), Gauss-Newton, Dogleg, or graduated "
        "non-convexity for outliers",
    )
    p.add_argument("--max-iters", type=int, default=100, metavar="N", help="iteration limit (default 100)")
    p.add_argument(
        "--rel-tol",
        type=float,
        default=1e-8,
        metavar="TOL",
        help="stop when the cost decreases by less than TOL relative (default 1e-8)",
    )
    add_information(p)
    from ..conventions.names import ALIASES, EXPONENTIAL_CHARTS

    p.add_argument(
        "--covariances",
        metavar="FILE",
        help="write every pose's marginal covariance at the result: .npz (arrays ids, cov, chart) or .json",
    )
    p.add_argument(
        "--chart",
        default="barfoot",
        choices=(*EXPONENTIAL_CHARTS, *ALIASES),
        metavar="NAME",
        help="chart of --covariances: barfoot (left, [rho, phi]; default), gtsam (right, [omega, v]), "
        "sophus = manif = jaxlie (right, [v, omega]), left-rot (left, [omega, v])",
    )
    p.add_argument("--plot", metavar="FILE.png", help="before/after trajectories and cost per iteration (PNG)")
    p.add_argument(
        "--report",
        metavar="FILE.json",
        help="initial_cost, final_cost, iterations, time_s, backend, init, termination, history, and how the "
        "information was read (mode, the lines of the repaired edges)",
    )
    add_force(p)


def _add_gnc_arguments(p: argparse.ArgumentParser, known_inliers: Sequence[str]) -> None:
    """--known-inliers and --drop-outliers (with --robust gnc)."""
    p.add_argument(
        "--known-inliers",
        default=known_inliers[0],
        choices=known_inliers,
        help="with --robust gnc: edges GNC trusts (weight 1): odometry (between consecutive ids; default) or none",
    )
    p.add_argument(
        "--drop-outliers",
        action="store_true",
        help="with --robust gnc: write the graph without the rejected edges (default: every edge, verbatim)",
    )


def graph_file(name: str) -> str:
    """The file a graph argument reads (as ``posegraph.io.datasets.resolve`` finds it; '-' is standard
    input); InputError if there is none."""
    from ..io import datasets

    return str(datasets.resolve(name))


def run(args: argparse.Namespace) -> int:
    """Check the flags and files, load, solve; write all outputs (or none, if it failed), summarise."""
    from ..io import datasets
    from ..optimizer import LMParams, parse_robust, resolve_backend, solve

    if args.covariances:
        from ..io.covariances import covariance_format

        with usage_errors("--covariances"):
            covariance_format(args.covariances)
    check_files(
        args,
        [("", args.input, graph_file(args.input))],
        [
            ("--output", args.output),
            ("--report", args.report),
            ("--plot", args.plot),
            ("--covariances", args.covariances),
        ],
    )
    with usage_errors("--robust"):
        loss, gnc = parse_robust(args.robust, args.known_inliers)
    _check_drop(args, gnc)
    with usage_errors(LM_FLAGS):
        params = LMParams(max_iters=args.max_iters, relative_tol=args.rel_tol)

    graph = datasets.load(args.input, information=args.information)
    with usage_errors(SOLVE_FLAGS):
        backend = resolve_backend(graph, args.backend)
    if backend != args.backend and graph.dim == 2:
        say(args, f"2D graph: using the {backend} backend (posegraph's own is for SE(3))")
    say(
        args,
        f"{graph.source}: {graph.dim}D, {graph.num_vertices} vertices, {graph.num_edges} edges; "
        f"backend {backend}, init {args.init}",
    )
    with usage_errors(SOLVE_FLAGS):
        result = solve(
            graph,
            backend=args.backend,
            init=args.init,
            loss=loss,
            optimizer=args.optimizer,
            params=params,
            progress=progress_printer(args),
            gnc=gnc,
        )
    signals.checkpoint()
    if result.termination == "interrupted":  # Ctrl-C reached the optimiser, not through our handler
        raise KeyboardInterrupt
    for note in result.notes:
        say(args, note)
    if result.termination not in DONE and not result.improved:
        _summary(graph, result)
        print("posegraph optimize: the optimisation did not reduce the cost; nothing written", file=sys.stderr)
        return EXIT_FAILED
    cov = None
    if args.covariances:
        from ..uncertainty import marginals

        cov = marginals(graph, result.poses, chart=args.chart, loss=loss)
    _write(args, graph, result, cov)
    _summary(graph, result)
    show_outputs(
        args, ("written", args.output), ("report", args.report), ("plot", args.plot), ("covariances", args.covariances)
    )
    return EXIT_OK


def _write(args: argparse.Namespace, graph, result, cov=None) -> None:
    """The optimised graph, the report, the plot and the covariances: all or none."""
    from ..io.atomic import json_bytes
    from ..io.g2o import encode_g2o

    named = [("--output", args.output), ("--report", args.report), ("--plot", args.plot)]
    with outputs(args, *named, ("--covariances", args.covariances)) as out:
        if args.covariances:
            from ..conventions import chart
            from ..io.covariances import encode_covariances

            out.write(3, encode_covariances(args.covariances, graph.ids, cov, chart(args.chart).name))
        if args.output:
            written = graph.with_poses(result.poses)
            if args.drop_outliers and result.robust is not None:
                written = without_edges(written, result.robust.rejected)
            out.write(0, encode_g2o(written, args.output.endswith(".gz")))
        if args.report:
            report = result.to_dict()
            report.update(
                input=str(args.input),
                vertices=graph.num_vertices,
                edges=graph.num_edges,
                dim=graph.dim,
                robust=args.robust,
                optimizer=args.optimizer,
                information=information_report(graph),
            )
            if result.robust is not None:
                report["gnc"].update(known_inliers=args.known_inliers, drop_outliers=args.drop_outliers)
                report["gnc"]["rejected_edges"] = rejection_report(graph, result.robust)
            out.write(1, json_bytes(report))
        if args.plot:
            from ..plots import plot_optimization
            from ..uncertainty import position_covariances

            with out.writing(2) as plot:
                plot_optimization(
                    plot,
                    graph.poses,
                    result.poses,
                    [h.cost for h in result.history],
                    title=f"{os.path.basename(graph.source)}: {result.backend}, init {result.init}",
                    edges=(graph.edge_i, graph.edge_j),
                    file_cost=result.file_cost,
                    rejected=None if result.robust is None else result.robust.rejected,
                    position_cov=None if cov is None else position_covariances(cov, result.poses, args.chart),
                )


def information_report(graph) -> dict:
    """How the graph's information matrices were read: the mode and the lines of the edges it repaired."""
    repaired = [] if graph.repaired is None else graph.repaired
    lines = [] if graph.edge_lines is None else [int(graph.edge_lines[k]) for k in repaired]
    return {"mode": graph.information_mode, "repaired": len(lines), "repaired_lines": lines}


def _check_drop(args: argparse.Namespace, gnc) -> None:
    """--drop-outliers needs GNC and an output."""
    from .common import UsageError

    if args.drop_outliers and gnc is None and args.optimizer != "gnc":
        raise UsageError("--drop-outliers needs --robust gnc (the edges it rejects are the ones dropped)")
    if args.drop_outliers and not args.output:
        raise UsageError("--drop-outliers needs --output (the graph it writes)")


def rejection_report(graph, robust) -> list[dict]:
    """The rejected edges: index, line in the input (None if not read from a file), vertex ids, final weight."""
    import numpy as np

    rejected = robust.rejected
    ids = np.asarray(graph.ids)
    lines = graph.edge_lines if graph.edge_lines is not None and len(graph.edge_lines) == graph.num_edges else None
    return [
        {
            "edge": int(k),
            "line": int(lines[k]) if lines is not None and lines[k] > 0 else None,
            "from": int(ids[graph.edge_i[k]]),
            "to": int(ids[graph.edge_j[k]]),
            "weight": float(robust.weights[k]),
        }
        for k in rejected.tolist()
    ]


def without_edges(graph, drop):
    """The graph without the edges ``drop`` (indices), their file records with them (so their lines go)."""
    import numpy as np

    keep = np.ones(graph.num_edges, dtype=bool)
    keep[np.asarray(drop, dtype=np.intp)] = False
    return graph.with_edges(keep)


def _summary(graph, result) -> None:
    """The one-row table on stdout."""
    from ..io.tables import table

    headers = [
        "vertices",
        "edges",
        "file cost",
        "start cost",
        "final cost",
        "iterations",
        "time s",
        "init",
        "termination",
    ]
    row = [
        graph.num_vertices,
        graph.num_edges,
        result.file_cost,
        result.initial_cost,
        result.final_cost,
        result.iterations,
        round(result.time_s, 3),
        result.init,
        result.termination,
    ]
    print(table(headers, [row]))
    if result.robust is not None:
        robust = result.robust
        print(
            f"GNC rejected {robust.rejected.size} of {graph.num_edges} edges (threshold {robust.threshold:.4g} on "
            f"|r|^2, {len(robust.known)} known inliers: {robust.known_inliers}"
            + (f"; {len(robust.readmitted)} readmitted" if robust.readmitted else "")
            + ")"
        )
