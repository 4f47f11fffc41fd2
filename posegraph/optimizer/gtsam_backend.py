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
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import gtsam
import numpy as np

from factors import FactorSet
from factors.loss import RobustLoss
from posegraph.bridge import custom_factors, from_values, to_gtsam, to_values
from posegraph.graph import PoseGraph

from .params import LMParams, converged
from .problem import between_factors
from .result import Iteration, ProgressCallback, Result

__all__ = ["OPTIMIZERS", "GAUGE_SIGMA", "GNC_INLIER_PROBABILITY", "custom_edges", "gauge_priors", "run"]

OPTIMIZERS = ("lm", "gn", "dogleg", "gnc")
GAUGE_SIGMA = 1e-6
GNC_INLIER_PROBABILITY = 0.99  # GNC's inlier threshold: the chi-square quantile of each edge's dimension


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


def _optimizer(kind: str, graph: gtsam.NonlinearFactorGraph, values: gtsam.Values, params: LMParams, known_inliers):
    if kind == "lm":
        return gtsam.LevenbergMarquardtOptimizer(graph, values, params.to_gtsam())
    if kind == "gn":
        p = gtsam.GaussNewtonParams()
    elif kind == "dogleg":
        p = gtsam.DoglegParams()
    elif kind == "gnc":
        gnc = gtsam.GncLMParams(params.to_gtsam())
        gnc.setKnownInliers(list(known_inliers))
        opt = gtsam.GncLMOptimizer(graph, values, gnc)
        opt.setInlierCostThresholdsAtProbability(GNC_INLIER_PROBABILITY)
        return opt
    else:
        raise ValueError(f"unknown optimizer {kind!r}: expected one of {', '.join(OPTIMIZERS)}")
    p.setMaxIterations(params.max_iters)
    p.setRelativeErrorTol(params.relative_tol)
    p.setAbsoluteErrorTol(params.absolute_tol)
    p.setErrorTol(params.error_tol)
    p.setOrderingType(params.ordering.upper())
    return (gtsam.GaussNewtonOptimizer if kind == "gn" else gtsam.DoglegOptimizer)(graph, values, p)


def _problem(graph: PoseGraph, gauge: np.ndarray, backend: str, loss: RobustLoss | None, factors):
    """(edges and extra factors, the same with the gauge priors, initial values, known inliers)."""
    if backend == "gtsam":
        edges, values = to_gtsam(graph, loss=loss)
    elif backend == "gtsam-custom":
        edges, values = custom_edges(graph, [between_factors(graph, loss)]), to_values(graph)
    else:
        raise ValueError(f"unknown GTSAM backend {backend!r}")
    edges.push_back(custom_edges(graph, factors))
    full = gtsam.NonlinearFactorGraph(edges)
    full.push_back(gauge_priors(graph, values, gauge))
    ids = np.asarray(graph.ids)
    odometry = np.nonzero(np.abs(ids[graph.edge_j] - ids[graph.edge_i]) == 1)[0]
    known_inliers = np.concatenate([odometry, np.arange(graph.num_edges, full.size())]).tolist()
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
) -> Result:
    """Optimise ``graph`` from its poses with GTSAM; ``backend`` is 'gtsam' or 'gtsam-custom'.

    ``factors``: extra factor sets over the graph's vertex indices, as ``gtsam.CustomFactor``.
    """
    start = time.perf_counter()
    edges, full, values, known_inliers = _problem(graph, gauge, backend, loss, factors)
    opt = _optimizer(optimizer, full, values, params, known_inliers)
    # the gauge priors sit at the start: zero there
    initial_cost = float(edges.error(values) if optimizer == "gnc" else opt.error())
    if not np.isfinite(initial_cost):
        raise FloatingPointError(f"the cost at the start is not finite ({initial_cost})")
    history = [Iteration(0, initial_cost, params.lambda_initial if optimizer == "lm" else 0.0, 0.0, 0.0)]
    if progress:
        progress(history[0])
    best = values
    try:
        if initial_cost <= params.error_tol:
            termination = "converged: cost below tolerance"
        elif optimizer == "gnc":
            best = opt.optimize()
            termination = "converged: graduated non-convexity finished"
            history.append(Iteration(1, float(edges.error(best)), 0.0, float("nan"), time.perf_counter() - start))
        else:
            termination, best = _iterate(opt, optimizer, params, history, progress, start)
    except KeyboardInterrupt:
        termination = "interrupted"
        if optimizer != "gnc" and len(history) > 1:
            best = gtsam.Values(opt.values())
    if len(history) > 1:  # the soft gauge priors let the gauge poses move a little: hold them exactly
        best = gtsam.Values(best)
        start_values = to_values(graph, gauge)
        for key in start_values.keys():
            best.update(key, start_values.atPose3(key) if graph.dim == 3 else start_values.atPose2(key))
        cost = float(edges.error(best))  # the cost of the poses returned
        last = history[-1]  # the last entry: the edges' cost alone
        history[-1] = Iteration(last.iteration, cost, last.lambda_, last.step_norm, last.time_s)
    poses = from_values(graph, best)
    poses[gauge] = graph.poses[gauge]
    return Result.from_history(poses, history, termination, time.perf_counter() - start, backend)
