"""The ``gtsam`` and ``gtsam-custom`` backends: GTSAM's own optimisers on the graph.

``gtsam``: GTSAM's built-in ``BetweenFactorPose3`` / ``BetweenFactorPose2``
(robust noise models when a loss is given).  ``gtsam-custom``: the sheet's
factors wrapped as ``gtsam.CustomFactor`` (3D only), to cross-check the
posegraph backend and to show what per-factor Python costs inside GTSAM.

The gauge is fixed by a tight ``PriorFactor`` (sigma 1e-6) on each gauge
vertex; it is zero at the start and, the cost being gauge invariant, zero at
the optimum, and it is left out of every reported cost; the gauge poses are
returned exactly as given.  Gauss-Newton and Dogleg stop when a step raises
the cost ("diverged") and return the poses before that step.  Iterations are
driven one at a time from Python (``optimizer.iterate()``) so that the
history, progress and Ctrl-C work; the convergence test is GTSAM's own
``checkConvergence`` with the same tolerances.

GNC (``optimizer="gnc"`` or ``gnc=GncParams(...)``): GTSAM's ``GncLMOptimizer``
with the TLS loss, the known inliers of ``gnc.known_inliers`` (odometry: edges
between consecutive ids; the extra factors and the gauge priors always), the
threshold ``barcSq = c2 / 2`` on GTSAM's factor error for ``c2`` on the
squared whitened residual (see ``posegraph.optimizer.gnc``), GTSAM's schedule
settings from ``gnc``.  Its costs are TLS costs, as posegraph's GNC reports
them; its outer iteration count is read from GTSAM's own summary (the wrapper
has no accessor for it).
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Sequence
from dataclasses import replace

import gtsam
import numpy as np

from factors import FactorSet
from factors.loss import RobustLoss
from posegraph.bridge import custom_factors, from_values, to_gtsam, to_values
from posegraph.graph import PoseGraph

from .gnc import GncParams, edge_r2, known_inlier_edges, tls_costs
from .params import LMParams, converged
from .problem import between_factors
from .result import Iteration, ProgressCallback, Rejection, Result

__all__ = ["OPTIMIZERS", "GAUGE_SIGMA", "custom_edges", "gauge_priors", "gnc_params", "run"]

OPTIMIZERS = ("lm", "gn", "dogleg", "gnc")
GAUGE_SIGMA = 1e-6


def custom_edges(graph: PoseGraph, factor_sets) -> gtsam.NonlinearFactorGraph:
    """Factor sets over the graph's vertex indices as ``gtsam.CustomFactor``, keyed by vertex id."""
    ids = np.asarray(graph.ids)
    out = gtsam.NonlinearFactorGraph()
    for factor_set in factor_sets:
        for f in custom_factors(factor_set, key_of=lambda index: int(ids[index])):
            out.add(f)
    return out


def gauge_priors(graph: PoseGraph, values: gtsam.Values, gauge: np.ndarray) -> gtsam.NonlinearFactorGraph:
    """A tight prior at its current pose on each gauge vertex."""
    priors = gtsam.NonlinearFactorGraph()
    ids = np.asarray(graph.ids)
    if graph.dim == 3:
        model = gtsam.noiseModel.Isotropic.Sigma(6, GAUGE_SIGMA)
        for v in gauge:
            key = int(ids[v])
            priors.add(gtsam.PriorFactorPose3(key, values.atPose3(key), model))
    else:
        model = gtsam.noiseModel.Isotropic.Sigma(3, GAUGE_SIGMA)
        for v in gauge:
            key = int(ids[v])
            priors.add(gtsam.PriorFactorPose2(key, values.atPose2(key), model))
    return priors


def gnc_params(params: LMParams, gnc: GncParams, known_inliers: Sequence[int]) -> gtsam.GncLMParams:
    """GTSAM's GNC settings for ``gnc`` (TLS, Linear scheduler) around the LM settings ``params``."""
    p = gtsam.GncLMParams(params.to_gtsam())
    p.setLossType(gtsam.GncLossType.TLS)
    p.setScheduler(gtsam.GncScheduler.Linear)
    p.setLambdaStep(gnc.mu_step)
    if gnc.max_iterations != p.maxIterations:  # the setter prints a warning even when unchanged
        p.setMaxIterations(gnc.max_iterations)
    p.setRelativeCostTol(gnc.relative_cost_tol)
    p.setWeightsTol(gnc.weights_tol)
    p.setKnownInliers(list(known_inliers))
    p.setVerbosityGNC(gtsam.GncLMParams.Verbosity.SUMMARY)  # its "final iterations" line: the count
    return p


def _optimizer(kind: str, graph: gtsam.NonlinearFactorGraph, values: gtsam.Values, params: LMParams):
    if kind == "lm":
        return gtsam.LevenbergMarquardtOptimizer(graph, values, params.to_gtsam())
    if kind == "gn":
        p = gtsam.GaussNewtonParams()
    elif kind == "dogleg":
        p = gtsam.DoglegParams()
    else:
        raise ValueError(f"unknown optimizer {kind!r}: expected one of {', '.join(OPTIMIZERS)}")
    p.setMaxIterations(params.max_iters)
    p.setRelativeErrorTol(params.relative_tol)
    p.setAbsoluteErrorTol(params.absolute_tol)
    p.setErrorTol(params.error_tol)
    p.setOrderingType(params.ordering.upper())
    return (gtsam.GaussNewtonOptimizer if kind == "gn" else gtsam.DoglegOptimizer)(graph, values, p)


def _problem(graph: PoseGraph, gauge: np.ndarray, backend: str, loss: RobustLoss | None, factors, known: str):
    """(edges and extra factors, the same with the gauge priors, initial values, known inliers: the edges
    ``known`` names (``gnc.KNOWN_INLIERS``), the extra factors and the priors)."""
    if backend == "gtsam":
        edges, values = to_gtsam(graph, loss=loss)
    elif backend == "gtsam-custom":
        edges, values = custom_edges(graph, [between_factors(graph, loss)]), to_values(graph)
    else:
        raise ValueError(f"unknown GTSAM backend {backend!r}")
    edges.push_back(custom_edges(graph, factors))
    full = gtsam.NonlinearFactorGraph(edges)
    full.push_back(gauge_priors(graph, values, gauge))
    trusted = known_inlier_edges(graph.ids, graph.edge_i, graph.edge_j, known)
    known_inliers = np.concatenate([trusted, np.arange(graph.num_edges, full.size())]).tolist()
    return edges, full, values, known_inliers


def _iterate(opt, optimizer: str, params: LMParams, history: list, progress, start: float):
    """Drive ``opt`` one iteration at a time (history and progress as it goes); (termination,
    the values to return).  Gauss-Newton and Dogleg return the values before an uphill step."""
    current = history[0].cost
    while len(history) <= params.max_iters:
        # a copy: values() refers into the optimizer's state, which the next iterate() replaces
        before = gtsam.Values(opt.values()) if optimizer != "lm" else None  # LM never steps uphill
        opt.iterate()
        new = float(opt.error())  # includes the gauge priors, ~0 (see the module docstring)
        lam = float(opt.lambda_()) if optimizer == "lm" else 0.0
        uphill = not new <= current and optimizer != "lm"  # GN or Dogleg stepped uphill (or to NaN)
        history.append(
            Iteration(len(history), current if uphill else new, lam, float("nan"), time.perf_counter() - start)
        )
        if progress:
            progress(history[-1])
        if uphill:
            return "diverged: cost increased", before
        if optimizer == "lm" and lam >= params.lambda_upper:
            return "lambda limit", gtsam.Values(opt.values())
        if gtsam.checkConvergence(params.relative_tol, params.absolute_tol, params.error_tol, current, new):
            return converged(params, current, new) or "converged: absolute decrease", gtsam.Values(opt.values())
        current = new
    return "max iterations", gtsam.Values(opt.values())


def run(
    graph: PoseGraph,
    gauge: np.ndarray,
    backend: str = "gtsam",
    optimizer: str = "lm",
    loss: RobustLoss | None = None,
    params: LMParams = LMParams(),
    progress: ProgressCallback | None = None,
    factors: Sequence[FactorSet] = (),
    gnc: GncParams | None = None,
) -> Result:
    """Optimise ``graph`` from its poses with GTSAM; ``backend`` is 'gtsam' or 'gtsam-custom'.

    ``factors``: extra factor sets over the graph's vertex indices, as ``gtsam.CustomFactor``.
    ``gnc`` (or ``optimizer="gnc"``): GTSAM's GncOptimizer, see the module docstring.
    """
    if gnc is not None or optimizer == "gnc":
        return _run_gnc(graph, gauge, backend, params, progress, factors, gnc or GncParams())
    start = time.perf_counter()
    edges, full, values, _ = _problem(graph, gauge, backend, loss, factors, "odometry")
    opt = _optimizer(optimizer, full, values, params)
    initial_cost = float(opt.error())  # the gauge priors sit at the start: zero there
    if not np.isfinite(initial_cost):
        raise FloatingPointError(f"the cost at the start is not finite ({initial_cost})")
    history = [Iteration(0, initial_cost, params.initial_damping if optimizer == "lm" else 0.0, 0.0, 0.0)]
    if progress:
        progress(history[0])
    best = values
    try:
        if initial_cost <= params.error_tol:
            termination = "converged: cost below tolerance"
        else:
            termination, best = _iterate(opt, optimizer, params, history, progress, start)
    except KeyboardInterrupt:
        termination = "interrupted"
        if len(history) > 1:
            best = gtsam.Values(opt.values())
    if len(history) > 1:
        best = _hold_gauge(graph, gauge, best)
        cost = float(edges.error(best))  # the cost of the poses returned
        last = history[-1]  # the last entry: the edges' cost alone
        history[-1] = Iteration(last.iteration, cost, last.lambda_, last.step_norm, last.time_s)
    poses = from_values(graph, best)
    poses[gauge] = graph.poses[gauge]
    return Result.from_history(poses, history, termination, time.perf_counter() - start, backend)


def _hold_gauge(graph: PoseGraph, gauge: np.ndarray, best: gtsam.Values) -> gtsam.Values:
    """The values with the gauge poses exactly as given (the soft gauge priors let them move a little)."""
    best = gtsam.Values(best)
    start_values = to_values(graph, gauge)
    for key in start_values.keys():
        best.update(key, start_values.atPose3(key) if graph.dim == 3 else start_values.atPose2(key))
    return best


def _optimize_counted(opt) -> tuple[gtsam.Values, int | None]:
    """``opt.optimize()`` and its outer iteration count, read from GTSAM's summary on the C++ stdout."""
    import sys
    import tempfile

    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 1)
        try:
            best = opt.optimize()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        sink.seek(0)
        text = sink.read().decode("utf-8", "replace")
    found = re.search(r"final iterations: (\d+)", text)
    return best, (int(found.group(1)) if found else 0)


def _run_gnc(graph, gauge, backend, params: LMParams, progress, factors, gnc: GncParams) -> Result:
    """GTSAM's GncLMOptimizer (TLS) on the graph; TLS costs, the weights in ``Result.robust``."""
    start = time.perf_counter()
    _, full, values, known_inliers = _problem(graph, gauge, backend, None, factors, gnc.known_inliers)
    m, c2 = graph.num_edges, gnc.c2(graph.dim)
    known = np.asarray(known_inliers[: len(known_inliers) - (full.size() - m)], dtype=np.intp)
    opt = gtsam.GncLMOptimizer(full, values, gnc_params(params, gnc, known_inliers))
    opt.setInlierCostThresholds(0.5 * c2)  # GTSAM's barcSq is on its factor error 0.5 |r|^2

    def cost(poses: np.ndarray) -> float:
        extra = float(sum(f.cost(poses) for f in factors))
        return float(np.sum(tls_costs(edge_r2(graph, poses), c2, known))) + extra

    history = [Iteration(0, cost(graph.poses), 0.0, 0.0, 0.0)]
    if progress:
        progress(history[0])
    try:
        best, outer = _optimize_counted(opt)
        termination = "converged: graduated non-convexity finished"
    except KeyboardInterrupt:
        best, outer, termination = values, 0, "interrupted"
    poses = from_values(graph, _hold_gauge(graph, gauge, best))
    poses[gauge] = graph.poses[gauge]
    weights = np.asarray(opt.getWeights(), dtype=float)[:m] if termination != "interrupted" else np.ones(m)
    if termination != "interrupted":
        history.append(Iteration(outer + 1, cost(poses), 0.0, float("nan"), time.perf_counter() - start))
        if progress:
            progress(history[-1])
    rejection = Rejection(weights=weights, threshold=c2, known_inliers=gnc.known_inliers, known=known)
    result = Result.from_history(poses, history, termination, time.perf_counter() - start, backend)
    return replace(result, robust=rejection)
