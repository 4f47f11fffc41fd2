"""posegraph conventions: Jacobians of SE(3) in every chart, with numbers; the formulas table of seven
libraries; covariance conversion; exact vs approximate on a graph.

The numbers come from ``posegraph.conventions`` (``jacobians``, ``check_jacobians``, ``formulas``,
``convert_covariance``, ``compare_jacobians``); this module parses, prints and writes.  Poses on the
command line are 7 numbers ``x y z qx qy qz qw`` (g2o's VERTEX_SE3:QUAT order; the quaternion is
normalised).
"""

from __future__ import annotations

import argparse
import os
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

__all__ = ["HELP", "DESCRIPTION", "DEFAULT_CHARTS", "MATRICES", "POSE", "add_arguments", "run"]

HELP = "compare Jacobian conventions (charts, conversions, formulas of seven libraries, exact vs approximate)"
DESCRIPTION = (
    "For a twist (or N random ones): each chart's exp and log Jacobians, the between-factor Jacobians, the "
    "adjoint, act on a point, inverse, compose, plus/minus and interpolation Jacobians, the conversion between "
    "two charts, and the error of each against the complex-step derivative (five-point with --judge). "
    "--formulas: the table of formulas of the sheet, GTSAM, Sophus, manif, jaxlie, Ceres and g2o, each cell "
    "checked. --convert-covariance: a 6x6 covariance from one chart to another at a pose. "
    "With --graph: the same graph optimised from one start with exact, identity (J ~ 1) and first-order "
    "(J ~ 1 + xi^/2) Jacobians, in the right chart, and with the two mistakes people make: the step applied on "
    "the wrong side (left Jacobians, right step, and the reverse) and read in the wrong order ([phi; rho]); "
    "each variant's final cost, termination and distance from the exact optimum."
)
DEFAULT_CHARTS = ("barfoot", "gtsam")
POSE = ("X", "Y", "Z", "QX", "QY", "QZ", "QW")
MATRICES = (
    ("exp Jacobian", "exp_jacobian"),
    ("log Jacobian", "log_jacobian"),
    ("between H_i", "between_H_i"),
    ("between H_j", "between_H_j"),
    ("adjoint", "adjoint"),
    ("act d(Tp)/dT", "act_T"),
    ("act d(Tp)/dp", "act_p"),
    ("inverse d(T^-1)/dT", "inverse"),
    ("compose d(T_i T_j)/dT_i", "compose_1"),
    ("compose d(T_i T_j)/dT_j", "compose_2"),
    ("plus d(T_i + d)/dT_i", "plus_T"),
    ("plus d(T_i + d)/dd", "plus_d"),
    ("minus d(T_j - T_i)/dT_i", "minus_1"),
    ("minus d(T_j - T_i)/dT_j", "minus_2"),
    ("interpolation dT(alpha)/dT_i", "interp_1"),
    ("interpolation dT(alpha)/dT_j = A(alpha, xi) here", "interp_2"),
)


def _charts_epilog() -> str:
    """'Charts: barfoot = left = posegraph (left, [rho, phi]; ...), ...' from the library's tables."""
    from ..conventions import ALIASES, ALL_CHARTS

    names = [" = ".join([name, *(a for a, target in ALIASES.items() if target == name)]) for name in ALL_CHARTS]
    charts = ", ".join(f"{n} ({c.label}; {c.used_by})" for n, c in zip(names, ALL_CHARTS.values()))
    return f"Charts: {charts}. Poses (--ti, --tj, --z, --pose): x y z qx qy qz qw."


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags; the chart names, judges and starts are the library's."""
    from ..conventions import DEFAULT_ALPHA, DEFAULT_POINT, DEFAULT_TWIST, JUDGES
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
    what.add_argument(
        "--formulas", action="store_true", help="the formulas table of seven libraries, each cell checked"
    )
    what.add_argument(
        "--convert-covariance",
        nargs=2,
        metavar=("FROM", "TO"),
        help="convert the 6x6 covariance of --cov at --pose from chart FROM to chart TO",
    )
    p.add_argument(
        "--chart",
        action="append",
        metavar="NAME",
        help=f"a chart to show (twice: the pair to convert between; default {' and '.join(DEFAULT_CHARTS)})",
    )
    for flag, what_pose in (("--ti", "T_i"), ("--tj", "T_j"), ("--z", "the measurement Z of T_i^-1 T_j")):
        p.add_argument(flag, nargs=7, type=float, metavar=POSE, help=f"{what_pose} (default from the twist)")
    p.add_argument(
        "--point", nargs=3, type=float, metavar=("X", "Y", "Z"), help=f"the point T acts on (default {DEFAULT_POINT})"
    )
    p.add_argument(
        "--alpha", type=float, default=DEFAULT_ALPHA, help=f"interpolation fraction (default {DEFAULT_ALPHA})"
    )
    p.add_argument("--judge", choices=JUDGES, default=JUDGES[0], help="the numerical derivative (default complex-step)")
    p.add_argument("--markdown", action="store_true", help="with --formulas: the table in Markdown, unchecked")
    p.add_argument("--pose", nargs=7, type=float, metavar=POSE, help="with --convert-covariance: the pose")
    p.add_argument("--cov", metavar="FILE", help="with --convert-covariance: 36 numbers (6 lines of 6, or one line)")
    p.add_argument("--init", default=INITS[0], choices=INITS, help="with --graph: the common start (default auto)")
    add_information(p)
    p.add_argument("--max-iters", type=int, default=100, metavar="N", help="with --graph: iteration limit")
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="with --graph: costs per iteration (log scale) and distances from the optimum",
    )
    p.add_argument("--report", metavar="FILE.json", help="the numbers, as JSON (not written if a check fails)")
    add_force(p)


def _pose(values, flag: str):
    """A 4x4 pose from x y z qx qy qz qw (the quaternion normalised)."""
    import numpy as np

    from ..lie.rotations import homogeneous, normalise_quaternion, quaternion_to_matrix

    v = np.asarray(values, dtype=float)
    q, norm = normalise_quaternion(v[3:])
    if not np.isfinite(v).all() or not norm > 0:
        raise UsageError(f"{flag}: the quaternion must be finite and non-zero")
    return homogeneous(quaternion_to_matrix(q), v[:3])


def _matrix(m, indent: str = "    ") -> str:
    import numpy as np

    return "\n".join(indent + " ".join(f"{v:11.6f}" for v in row) for row in np.atleast_2d(m))


def _numbers(v) -> str:
    return ", ".join(f"{x:g}" for x in v)


def _one_twist(ex, charts) -> dict:
    """Print every chart's matrices at one example and the conversion between the first and last; their JSON."""
    import numpy as np

    from .. import conventions as cv

    report: dict = {"charts": {}, "example": {k: np.asarray(getattr(ex, k)).tolist() for k in ("ti", "tj", "z")}}
    report["example"].update(point=ex.point.tolist(), alpha=ex.alpha)
    print(
        f"xi = [{_numbers(ex.xi)}] ([rho, phi]), |phi| = {np.linalg.norm(ex.xi[3:]):.6g} rad; T = exp(xi); "
        f"T_i, T_j, Z: {'given' if not np.allclose(ex.ti, ex.t) else 'T, T T, exp(0.9 xi)'}; "
        f"point p = [{_numbers(ex.point)}]; alpha = {ex.alpha:g}"
    )
    for c in charts:
        m = cv.jacobians(c, ex)
        print(f"\nchart {c.name} ({c.label}; {c.used_by}); T in this chart = [{_numbers(m['xi'])}]")
        print(f"  between error e = [{_numbers(m['between_error'])}]")
        for label, key in MATRICES:
            print(f"  {label}:\n{_matrix(m[key])}")
        report["charts"][c.name] = {k: np.asarray(v).tolist() for k, v in m.items()}
    a, b = charts[0], charts[-1]
    m = cv.tangent_map(a, b, ex.t)
    print(
        f"\nconversion {a.name} -> {b.name} at T: d_{b.name} = M d_{a.name}, M = from_left_b(T) to_left_a(T) "
        "(exponential charts: S_b^T Ad(T)^-s_b Ad(T)^s_a S_a; vectors M d, covariances M S M^T, "
        "information M^-T O M^-1, Jacobians H M^-1):"
    )
    print(_matrix(m))
    report["conversion"] = {"from": a.name, "to": b.name, "M": m.tolist()}
    return report


def _example(args: argparse.Namespace, xi):
    from .. import conventions as cv

    given = {k: None if getattr(args, k) is None else _pose(getattr(args, k), f"--{k}") for k in ("ti", "tj", "z")}
    point = cv.DEFAULT_POINT if args.point is None else args.point
    with usage_errors({"xi": "--xi", "point": "--point"}):
        return cv.example(xi, given["ti"], given["tj"], given["z"], point, args.alpha)


def _cell(v) -> str:
    return "n/a (near pi)" if v is None else f"{v:.1e}"


def _twist_report(args: argparse.Namespace, charts) -> int:
    """The matrices (one example) and the errors against the numerical derivatives (every example)."""
    import numpy as np

    from .. import conventions as cv
    from ..io.atomic import json_bytes
    from ..io.tables import table

    if args.random is not None:
        with usage_errors({"n": "--random"}):
            xis = cv.sample_twists(args.random)
        examples = [_example(args, xi) for xi in xis]
    else:
        xis = np.array([args.xi or cv.DEFAULT_TWIST], dtype=float)
        examples = [_example(args, xis[0])]
    report: dict = {"twists": xis.tolist(), "charts": {}}
    if len(examples) == 1:
        report.update(_one_twist(examples[0], charts))
    checks = cv.check_jacobians(charts, examples, judge=args.judge)
    judges = sorted({j for e in checks.judges.values() for j in e.values()} | {checks.conversion_judge})
    rows = [[k] + [_cell(checks.charts[c.name][k]) for c in charts] for k in cv.JACOBIANS]
    print(
        f"\nerror max |H - N| / max(1, |N|) against the numerical derivative N over {len(examples)} example(s); "
        f"judge: {', '.join(judges)} (complex step resolves ~1e-16; five-point, h = {checks.step:g}, ~1e-11):"
    )
    print(table(["Jacobian"] + [c.name for c in charts], rows, align="<" + ">" * len(charts)))
    print(
        f"conversion {checks.conversion_from} -> {checks.conversion_to}: {checks.conversion_error:.2e} "
        f"({checks.conversion_judge})"
    )
    report["checks"] = checks.to_dict()
    if not checks.passed:
        print("posegraph conventions: a Jacobian check failed; nothing written", file=sys.stderr)
        return EXIT_FAILED
    if args.report:
        with outputs(args, ("--report", args.report)) as out:
            out.write(0, json_bytes(report))
    return EXIT_OK


def _formulas(args: argparse.Namespace) -> int:
    """The formulas table: Markdown (the table only), or text with every cell's check."""
    from ..conventions import formulas
    from ..io.atomic import json_bytes

    if args.markdown:
        sys.stdout.write(formulas.markdown_table())
        return EXIT_OK
    verdicts = {(c.row, c.library): c.check() for c in formulas.CELLS}
    sys.stdout.write(formulas.text_table(verdicts))
    failed = [k for k, v in verdicts.items() if not v.passed]
    worst = max(v.error for v in verdicts.values())
    print(f"{len(verdicts)} cells checked, worst error {worst:.1e} (pass below {formulas.FORMULA_TOL:g})")
    if failed:
        print(f"posegraph conventions: {len(failed)} formula check(s) failed; nothing written", file=sys.stderr)
        return EXIT_FAILED
    if args.report:
        cells = [
            {"row": c.row, "library": c.library, "formula": c.formula, "source": c.source}
            | {"max_error": verdicts[(c.row, c.library)].error, "against": verdicts[(c.row, c.library)].against}
            for c in formulas.CELLS
        ]
        with outputs(args, ("--report", args.report)) as out:
            out.write(0, json_bytes({"formulas": cells}))
    return EXIT_OK


def _read_covariance(path: str):
    """A 6x6 from a file of 36 numbers (6 lines of 6, or any layout), as UsageError when it is not."""
    import numpy as np

    try:
        text = open(path, encoding="utf-8").read()
        values = np.array([float(v) for v in text.replace(",", " ").split()])
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"--cov: {path}: {exc.strerror if isinstance(exc, OSError) else exc}") from None
    except ValueError as exc:
        raise UsageError(f"--cov: {path}: not a number: {exc}") from None
    if values.size != 36:
        raise UsageError(f"--cov: {path}: expected 36 numbers (a 6x6), found {values.size}")
    sigma = values.reshape(6, 6)
    if not np.isfinite(sigma).all():
        raise UsageError(f"--cov: {path}: the covariance must be finite")
    return sigma


def _convert_covariance(args: argparse.Namespace) -> int:
    """Sigma_b = M Sigma_a M^T at the pose, printed at full precision."""
    import numpy as np

    from .. import conventions as cv
    from ..io.atomic import json_bytes

    if args.pose is None or args.cov is None:
        raise UsageError("--convert-covariance needs --pose x y z qx qy qz qw and --cov FILE")
    with usage_errors("--convert-covariance"):
        a, b = (cv.chart(n) for n in args.convert_covariance)
    t = _pose(args.pose, "--pose")
    sigma = _read_covariance(args.cov)
    m = cv.tangent_map(a, b, t)
    out = cv.convert_covariance(sigma, a, b, t)
    print(f"covariance {a.name} ({a.label}) -> {b.name} ({b.label}) at the pose: Sigma_b = M Sigma_a M^T, M =")
    print("\n".join("  " + " ".join(f"{v:24.17g}" for v in row) for row in m))
    if "g2o" in (a.name, b.name):
        print(
            "  (g2o: M holds D = diag(1, 1, 1, 1/2, 1/2, 1/2): g2o's rotation tangent is the quaternion's vector part)"
        )
    if "ceres" in (a.name, b.name):
        print("  (ceres: its rotation tangent is half the rotation vector; dp is in the world frame)")
    print("Sigma_b =")
    print("\n".join(" ".join(f"{v:.17g}" for v in row) for row in out))
    if args.report:
        with outputs(args, ("--report", args.report)) as w:
            w.write(
                0,
                json_bytes(
                    {
                        "from": a.name,
                        "to": b.name,
                        "pose": list(args.pose),
                        "M": m.tolist(),
                        "covariance": np.asarray(out).tolist(),
                    }
                ),
            )
    return EXIT_OK


def _graph_report(args: argparse.Namespace) -> int:
    """The graph optimised with each Jacobian variant from one start (the consistent ones, the wrong side and
    the wrong order): a table with each variant's distance from the exact optimum, a plot, a report."""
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
        comparison = compare_jacobians(
            graph, args.init, params, lambda name, it: progress_printer(args, f"  {name:<18} ")(it)
        )
    print(f"{graph.source}, start: {comparison.init}, cost {comparison.initial_cost:.10g}")
    headers, rows, align = comparison.table_rows()
    print(table(headers, rows, align=align))
    with outputs(args, ("--plot", args.plot), ("--report", args.report)) as out:
        if args.plot:
            from ..plots.variants import plot_variants

            with out.writing(0) as plot:
                plot_variants(
                    plot, comparison, title=f"{os.path.basename(graph.source)}: conventions, start {comparison.init}"
                )
        if args.report:
            out.write(1, json_bytes({"graph": args.graph, **comparison.to_dict()}))
    return EXIT_OK


def _refuse_misplaced(args: argparse.Namespace) -> None:
    """Flags that belong to another mode: refused, naming the flag."""
    if args.plot:
        raise UsageError("--plot goes with --graph")
    if args.markdown and not args.formulas:
        raise UsageError("--markdown goes with --formulas")
    if (args.pose is not None or args.cov is not None) and not args.convert_covariance:
        raise UsageError(f"{'--pose' if args.pose is not None else '--cov'} goes with --convert-covariance")


def run(args: argparse.Namespace) -> int:
    """--graph: the variants on a graph; --formulas: the table; --convert-covariance; else the charts at a twist."""
    from .. import conventions as cv

    source = graph_file(args.graph) if args.graph else None
    inputs = [("--graph", args.graph, source), ("--cov", args.cov, args.cov)]
    check_files(args, inputs, [("--report", args.report), ("--plot", args.plot)])
    if args.graph:
        return _graph_report(args)
    _refuse_misplaced(args)
    if args.formulas:
        return _formulas(args)
    if args.convert_covariance:
        return _convert_covariance(args)
    with usage_errors("--chart"):
        charts = [cv.chart(n) for n in (args.chart or DEFAULT_CHARTS)]
    return _twist_report(args, charts)
