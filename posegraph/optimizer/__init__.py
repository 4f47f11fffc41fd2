"""Optimise a pose graph: ``solve(graph, backend=..., init=...)`` -> ``Result``.

Backends (one result type):

- ``posegraph`` (3D; ``document`` is an alias): the sheet's batched factors
  in the project's own left-perturbation Levenberg-Marquardt
  (``lm.LevenbergMarquardt``), GTSAM doing the sparse elimination.
- ``gtsam``: GTSAM's built-in factors in GTSAM's optimisers (``optimizer`` =
  lm, gn, dogleg, gnc); 2D and 3D.
- ``gtsam-custom`` (3D): the sheet's factors as ``gtsam.CustomFactor`` in
  GTSAM's optimisers; for cross-checks, slow by design.

Initialisation: ``file`` (the graph's poses), ``spanning-tree`` (edges composed
from the gauge vertices), ``chordal`` (see ``initialise``), or ``auto``: the
chordal guess when it costs less than the file's, else the file's; on a graph
without loop closures, the spanning tree (which is then the optimum).  A chordal
guess that cannot be had (a singular system, see ``initialise``) gives way to the
spanning tree, with a note.  The gauge is
one fixed pose per connected component (``PoseGraph.gauge_vertices``) unless
``gauge`` says otherwise.  Extra factor sets (``factors``: priors,
interpolation factors, ... over the graph's vertex indices) are optimised
beside the edges, 3D only.  Costs are GTSAM's (``0.5 sum e^T Omega e``, or
the robust loss), extra factors included; the file's cost is evaluated once and
the same number is reported everywhere (the ``auto`` note and ``Result.file_cost``).

Outlier edges (``gnc``, a ``gnc.GncParams``): graduated non-convexity with the
truncated least squares loss (``posegraph.optimizer.gnc``), in posegraph's own
optimiser for 3D graphs and through GTSAM's ``GncOptimizer`` for 2D ones (and
with the ``gtsam`` backend); the known inliers and the threshold are set the
same way in both.  ``parse_robust`` reads ``gnc``, ``gnc:THRESH`` (on the
squared whitened residual), ``huber:K``, ``cauchy:K`` or ``none``.  The
costs of a GNC run are TLS costs; ``Result.robust`` holds each edge's weight;
``auto`` initialisation starts posegraph's GNC (3D) from the file's poses or
from the robust chordal guess (``robust_start``: GNC on the chordal rotations),
whichever has the lower TLS cost, then restarts it from the chordal guess over
the edges it kept while that lowers the TLS cost (``restarts``), and GTSAM's GNC
from the file's poses (the
plain chordal and spanning-tree guesses are built from every edge, outliers
included; GTSAM's GNC begins with a least-squares solve over every edge, which
would undo a robust start).

Refused as input errors (``InputError``, naming the file and the edge's line
when the graph was read): an information matrix that is not finite, symmetric
and positive definite or has an entry above ``INFORMATION_MAX``
(``posegraph.graph.model.information_problem``), and a cost that is not finite
at the file's poses or at the start (``problem.cost_error``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from factors import FactorSet
from factors.loss import RobustLoss
from posegraph.errors import InputError
from posegraph.graph import PoseGraph
from posegraph.graph.model import information_problem

from .gnc import KNOWN_INLIERS, GncParams, known_inlier_edges
from .gtsam_backend import OPTIMIZERS
from .initialise import chordal_or_tree, spanning_tree
from .params import LMParams
from .problem import between_factors, cost_error, graph_cost
from .result import TERMINATIONS, Iteration, ProgressCallback, Rejection, Result

BACKENDS = ("posegraph", "gtsam", "gtsam-custom")
BACKEND_ALIASES = {"document": "posegraph"}
INITS = ("auto", "file", "chordal", "spanning-tree")
VARIANCE_FACTOR_RANGE = (1e-2, 1e2)  # GNC notes a kept set whose variance factor is outside (1 when calibrated)
ROBUST = ("none", "huber:K", "cauchy:K", "gnc", "gnc:THRESH")

__all__ = [
    "BACKENDS",
    "BACKEND_ALIASES",
    "INITS",
    "OPTIMIZERS",
    "ROBUST",
    "KNOWN_INLIERS",
    "GncParams",
    "Rejection",
    "parse_robust",
    "LMParams",
    "Result",
    "Iteration",
    "ProgressCallback",
    "TERMINATIONS",
    "solve",
    "graph_cost",
    "between_factors",
    "initial_poses",
    "resolve_backend",
]


def resolve_backend(graph: PoseGraph, backend: str) -> str:
    """The backend that runs: aliases resolved, and ``posegraph`` on a 2D graph -> ``gtsam``
    (posegraph's own optimiser is for SE(3)); ValueError for an unknown name."""
    backend = BACKEND_ALIASES.get(backend, backend)
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    return "gtsam" if graph.dim == 2 and backend == "posegraph" else backend


def parse_robust(text: str, known_inliers: str = "odometry") -> tuple[RobustLoss | None, GncParams | None]:
    """(loss, GNC settings) for 'huber:K', 'cauchy:K', 'none', 'gnc' or 'gnc:THRESH' (THRESH on |R e|^2)."""
    from factors import parse_loss

    name, sep, value = text.strip().lower().partition(":")
    if name != "gnc":
        return parse_loss(text), None
    try:
        threshold = float(value) if sep else None
    except ValueError:
        raise ValueError(f"robust {text!r}: gnc:THRESH needs a number, as in gnc:16.81") from None
    return None, GncParams(threshold=threshold, known_inliers=known_inliers)


def initial_poses(
    graph: PoseGraph, init: str = "auto", loss: RobustLoss | None = None, factors: Sequence[FactorSet] = ()
) -> tuple[np.ndarray, str, list[str]]:
    """(poses, the initialisation used, notes) for ``init`` in INITS."""
    poses, used, notes, _ = _initial(graph, init, loss, factors)
    return poses, used, notes


def _initial(
    graph: PoseGraph, init: str, loss: RobustLoss | None, factors: Sequence[FactorSet]
) -> tuple[np.ndarray, str, list[str], float | None]:
    """initial_poses, and the cost at the file's poses where it was evaluated (``auto``), else None."""
    if init not in INITS:
        raise ValueError(f"unknown initialisation {init!r}: expected one of {', '.join(INITS)}")
    gauge = graph.gauge_vertices()
    if init == "file":
        return graph.poses, "file", [], None
    loops = graph.num_edges - (graph.num_vertices - (int(graph.components().max(initial=-1)) + 1))
    if init == "spanning-tree" or (init == "auto" and loops <= 0 and not factors):
        notes = (
            ["auto: no loop closures, so the edges composed along the tree are the optimum"] if init == "auto" else []
        )
        return spanning_tree(graph, gauge), "spanning-tree", notes, None
    notes: list[str] = []
    guess, used = chordal_or_tree(graph, gauge, notes)
    if init == "chordal":
        return guess, used, notes, None
    file_cost, guess_cost = graph_cost(graph, None, loss, factors), graph_cost(graph, guess, loss, factors)
    if guess_cost < file_cost:
        notes.append(f"auto: {used} start (cost {guess_cost:.6g}) over the file's (cost {file_cost:.6g})")
        return guess, used, notes, file_cost
    notes.append(f"auto: the file's start (cost {file_cost:.6g}) over {used} (cost {guess_cost:.6g})")
    return graph.poses, "file", notes, file_cost


def _start(
    graph: PoseGraph,
    init: str,
    loss: RobustLoss | None,
    factors: Sequence[FactorSet],
    gnc: GncParams | None,
    backend: str,
    gauge: np.ndarray,
) -> tuple[np.ndarray, str, list[str], float | None, np.ndarray | None]:
    """``_initial``, but ``auto`` with GNC: posegraph's (3D) from ``_gnc_start`` (``gauge`` keeping their
    poses), GTSAM's from the file; and the robust start's weights (m,) when it was taken, else None."""
    gnc_auto = gnc is not None and init == "auto"  # chordal and tree starts would use the outlier edges
    poses, used, notes, file_cost = _initial(graph, "file" if gnc_auto else init, loss, factors)
    start_weights = None
    if gnc_auto and backend == "posegraph" and graph.dim == 3:
        poses, used, file_cost, start_weights = _gnc_start(graph, gauge, gnc, factors, notes)
    elif gnc_auto:
        notes.append("auto with GNC: the file's poses (a chordal or spanning-tree start would use every edge)")
    return poses, used, notes, file_cost, start_weights


def _gnc_start(
    graph: PoseGraph, gauge: np.ndarray, gnc: GncParams, factors: Sequence[FactorSet], notes: list[str]
) -> tuple[np.ndarray, str, float, np.ndarray | None]:
    """GNC's ``auto`` start: the file's poses or the robust chordal guess (the ``gauge`` vertices keep their
    poses), whichever has the lower TLS cost (a note says which); the file's TLS cost; the robust start's
    weights (m,) when it is taken, else None."""
    from .gnc import tls_cost
    from .problem import edge_r2
    from .robust_start import robust_chordal

    c2 = gnc.c2(graph.dim)
    known = known_inlier_edges(graph.ids, graph.edge_i, graph.edge_j, gnc.known_inliers)

    def cost(poses: np.ndarray) -> float:
        return tls_cost(edge_r2(graph, poses), c2, known, factors, poses)

    file_cost = cost(graph.poses)
    try:
        robust = robust_chordal(graph, gauge, known, gnc)
    except (RuntimeError, np.linalg.LinAlgError) as exc:  # as chordal_or_tree: the file's poses, with a note
        notes.append(f"robust chordal start failed ({' '.join(str(exc).split())[:120]}); the file's poses instead")
        return graph.poses, "file", file_cost, None
    guess_cost = cost(robust.poses) if np.isfinite(robust.poses).all() else np.inf
    if guess_cost < file_cost:
        notes.append(f"auto with GNC: robust chordal (TLS cost {guess_cost:.6g}) over the file's ({file_cost:.6g})")
        return robust.poses, "robust-chordal", file_cost, robust.weights
    notes.append(f"auto with GNC: the file's start (TLS cost {file_cost:.6g}) over robust chordal ({guess_cost:.6g})")
    return graph.poses, "file", file_cost, None


def _with_variance_factor(graph: PoseGraph, result: Result, gauge: np.ndarray, notes: list[str]) -> Rejection:
    """The GNC result's Rejection with the kept edges' a posteriori variance factor; a note when it is outside
    ``VARIANCE_FACTOR_RANGE`` (the information then far from what the residuals say, see docs/outliers.md);
    none when the kept edges fit exactly (factor 0)."""
    from .gnc import edge_dof, variance_factor
    from .problem import edge_r2

    robust = result.robust
    r2 = edge_r2(graph, result.poses)
    n = graph.num_vertices
    factor = variance_factor(r2, robust.weights, graph.edge_i, graph.edge_j, n, gauge, edge_dof(graph.dim))
    low, high = VARIANCE_FACTOR_RANGE
    if np.isfinite(factor) and factor > 0 and not low <= factor <= high:
        side = "weaker" if factor < low else "stronger"
        notes.append(
            f"GNC: the kept edges' a posteriori variance factor is {factor:.3g}: their information is about "
            f"{max(factor, 1 / factor):.3g}x {side} than their residuals say, so the threshold "
            f"{robust.threshold:.4g} is not the chi-square quantile it is meant to be"
            + (
                "; false edges can be fitted within it by bending the graph: a lower threshold, in the graph's "
                "own units, separates them (--robust gnc:THRESH, see docs/outliers.md)"
                if factor < low
                else ""
            )
        )
    return replace(robust, variance_factor=factor)


def _check_gnc(backend: str, loss: RobustLoss | None, optimizer: str, gnc: GncParams | None) -> None:
    """The refusals of GNC combinations (ValueErrors naming the parameter first)."""
    if gnc is None:
        return
    if loss is not None:
        raise ValueError("robust: give either gnc or a robust loss, not both")
    if backend == "gtsam-custom":
        raise ValueError("backend gtsam-custom has no GNC: use posegraph (3D) or gtsam")
    if optimizer not in ("lm", "gnc"):
        raise ValueError(f"optimizer {optimizer} cannot run GNC: GNC's inner solves are Levenberg-Marquardt")


def _check(graph: PoseGraph, backend: str, loss: RobustLoss | None, optimizer: str, factors) -> None:
    """Every refusal of a combination, once: ValueError (a usage error) or InputError (the graph).

    A ValueError about one parameter starts with its name (``backend ...``, ``optimizer ...``), so that a
    command line can name its flag instead.
    """
    if graph.num_edges == 0 and not factors:
        raise InputError(graph.source or "graph", None, "the graph has no edges: nothing to optimise")
    bad = information_problem(graph.information)
    if bad is not None:
        k, reason = bad
        lines = graph.edge_lines
        line = int(lines[k]) if lines is not None and len(lines) == graph.num_edges and lines[k] > 0 else None
        ids = np.asarray(graph.ids)
        edge = f"edge {ids[graph.edge_i[k]]} -> {ids[graph.edge_j[k]]}"
        raise InputError(graph.source or "graph", line, f"{edge}: {reason}")
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"unknown optimizer {optimizer!r}: expected one of {', '.join(OPTIMIZERS)}")
    if backend == "gtsam-custom" and graph.dim != 3:
        raise ValueError("backend gtsam-custom is for 3D graphs; use the gtsam backend for 2D graphs")
    if factors and graph.dim != 3:
        raise ValueError("extra factor sets are SE(3) factors: 3D graphs only")
    if optimizer != "lm" and backend != "gtsam":
        raise ValueError(f"optimizer {optimizer} needs the gtsam backend (posegraph's own runs LM only)")
    if optimizer == "gnc" and loss is not None:
        raise ValueError(
            "optimizer gnc (graduated non-convexity, GNC) makes every edge robust itself: give it no robust loss"
        )


def _settings_for_start(
    params: LMParams, backend: str, loss: RobustLoss | None, gnc: GncParams | None, used: str
) -> LMParams:
    """``params`` with the first damping for the start ``used``: least squares in posegraph's own LM
    may start nearly undamped from a chordal guess (``LMParams.for_start``); every other run as GTSAM."""
    return params.for_start(used) if backend == "posegraph" and loss is None and gnc is None else params


def solve(
    graph: PoseGraph,
    backend: str = "posegraph",
    init: str = "auto",
    loss: RobustLoss | None = None,
    optimizer: str = "lm",
    params: LMParams = LMParams(),
    progress: ProgressCallback | None = None,
    factors: Sequence[FactorSet] = (),
    gauge: Sequence[int] | None = None,
    gnc: GncParams | None = None,
) -> Result:
    """Optimise ``graph`` (and the extra ``factors``); see the module docstring for the choices.

    ``gauge``: vertex indices held fixed (default ``graph.gauge_vertices()``: one per component).
    ``gnc``: graduated non-convexity for outlier edges (``optimizer="gnc"`` is the same with the defaults).
    """
    backend = resolve_backend(graph, backend)
    factors = [f for f in factors if len(f)]
    _check(graph, backend, loss, optimizer, factors)
    _check_gnc(backend, loss, optimizer, gnc)
    if optimizer == "gnc" and gnc is None:
        gnc = GncParams()
    start = time.perf_counter()
    gauge = graph.gauge_vertices() if gauge is None else np.asarray(gauge, dtype=np.intp)
    poses, used, notes, file_cost, start_weights = _start(graph, init, loss, factors, gnc, backend, gauge)
    init_time = time.perf_counter() - start
    params = _settings_for_start(params, backend, loss, gnc, used)
    if file_cost is None and used != "file":  # evaluated once: before the run, so that a bad file stops it
        file_cost = graph_cost(graph, None, loss, factors)
    if file_cost is not None and not np.isfinite(file_cost):
        raise cost_error(graph, None, "the file's poses", loss, factors)
    try:
        if backend == "posegraph" or len(gauge) == graph.num_vertices:  # the latter: nothing to optimise
            from .lm import LevenbergMarquardt

            edges = [between_factors(graph, loss)] if graph.dim == 3 else []
            if graph.dim == 3 and gnc is not None and len(gauge) < graph.num_vertices:
                from . import gnc as gnc_run

                known = known_inlier_edges(graph.ids, graph.edge_i, graph.edge_j, gnc.known_inliers)
                result = gnc_run.run(edges[0], poses, gauge, known, gnc, params, factors, progress, start_weights)
                if init == "auto":
                    from .restarts import restart

                    result = restart(graph, edges[0], result, gauge, known, gnc, params, factors, progress, notes)
            elif graph.dim == 3:
                result = LevenbergMarquardt(edges + factors, poses, fixed=gauge, params=params).run(progress)
            else:
                cost = graph_cost(graph, poses, loss)
                result = Result.unchanged(poses, cost, "nothing to optimise")
        else:
            from . import gtsam_backend

            result = gtsam_backend.run(
                graph.with_poses(poses), gauge, backend, optimizer, loss, params, progress, factors, gnc
            )
    except FloatingPointError:
        where = "the file's poses" if used == "file" else f"the {used} start"
        raise cost_error(graph, poses, where, loss, factors) from None
    if file_cost is None:  # the start is the file's poses: its cost is the start's (no second evaluation)
        file_cost = result.initial_cost
    if result.final_cost >= result.initial_cost and result.termination not in ("interrupted", "nothing to optimise"):
        notes.append("the optimisation did not reduce the cost")
    if result.robust is not None:
        result = replace(result, robust=_with_variance_factor(graph, result, gauge, notes))
    return replace(
        result,
        time_s=time.perf_counter() - start,
        backend=backend,
        init=used,
        init_time_s=init_time,
        file_cost=file_cost,
        notes=tuple(notes),
    )
