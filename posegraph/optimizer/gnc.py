"""Graduated non-convexity (GNC) with the truncated least squares (TLS) loss, for outlier edges.

Yang, Antonante, Tzoumas, Carlone, "Graduated Non-Convexity for Robust Spatial
Perception: From Non-Minimal Solvers to Global Outlier Rejection", IEEE
Robotics and Automation Letters 5(2), 1127-1134, 2020 (arXiv:1909.08605), with
the schedule and defaults of GTSAM's ``GncOptimizer`` (``GncOptimizer.h``,
``GncParams.h``: TLS loss, Linear scheduler), run in posegraph's own
Levenberg-Marquardt (3D; 2D graphs go through GTSAM's ``GncOptimizer``, see
``gtsam_backend``).

Conventions.  ``r2 = |R e|^2`` is an edge's squared whitened residual and
``c2`` the inlier threshold on it (an inlier has ``r2 <= c2``); the default is
the chi-square quantile at ``INLIER_PROBABILITY`` (0.99) of the edge's
dimension: ``chi2_inv(0.99, 6) = 16.8119`` (3D), ``chi2_inv(0.99, 3) = 11.3449``
(2D).  GTSAM states its threshold ``barcSq`` on the factor error
``0.5 r2``, so ``barcSq = c2 / 2``; the weights and mu below are the same in
either unit.  The TLS cost of an edge is ``0.5 min(r2, c2)`` (GTSAM's 0.5),
of a known inlier ``0.5 r2``.

The schedule (all edges at once, arrays of shape (m,)):

1. Least squares with every weight 1, from the start poses; skipped after a
   robust start (``start_weights``, ``robust_start.py``: this solve would pull
   the outliers back in).
2. ``mu0 = c2 / (2 r2_max - c2)`` (the paper's Remark 5) over the edges with
   ``2 r2 > c2`` at the start poses, at least 1e-6; with no such edge every
   residual is small already and the least-squares result stands.  After a
   robust start, over the edges it kept (start weight >= 0.5) and the known
   inliers only: Remark 5 makes the surrogate convex over every residual,
   which for the edges the start has already rejected (r2 in the millions)
   means mu0 at its floor, some 20 more stages, and early ones that weigh
   every loop closure down against the odometry (torus3D, 10% false
   closures: 412 s -> 68 s, both exact; see docs/outliers.md).
3. Repeat: the weights from the residuals at the current poses (the paper's
   eq. 14, :func:`tls_weights`), known inliers at 1; Levenberg-Marquardt to
   convergence on the reweighted edges (``sqrt_information`` scaled by
   ``sqrt(w)``, the structure kept: ``LevenbergMarquardt.set_factors``); stop
   when every weight is within ``weights_tol`` of 0 or 1, or the weighted cost
   changed by less than ``relative_cost_tol`` (``|c - c_prev| / max(c_prev,
   1e-7)``), or after ``max_iterations``; else ``mu <- mu_step mu``.
4. Readmission (``readmit``, on by default; not in GTSAM): the rejected edges
   are given back, smallest residual first, while they fit within ``c2`` once
   back (:func:`readmit`, in doubling blocks).

Every inner solve starts from the start poses, as GTSAM's does
(``warm_start=True`` starts each from the last result instead: fewer inner
iterations, but measured worse at 50-70% outliers, see ``docs/outliers.md``).
Where posegraph's run is cheaper than GTSAM's: the solver holds only the edges
of nonzero weight (rejected edges between far-apart poses stop filling in the
elimination), the first solve stops at a relative decrease of 1e-3 (its
result only sets the first weights, at mu0), the stages after it at GTSAM
LM's default relative tolerance (1e-5), and the last one is polished at the
given ``LMParams``.  An edge is rejected when its final weight is below 0.5.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from factors import BetweenFactors, FactorSet
from posegraph.graph import connected_components

from .params import LMParams
from .problem import edge_r2
from .result import Iteration, ProgressCallback, Rejection, Result

__all__ = [
    "GncParams",
    "KNOWN_INLIERS",
    "INLIER_PROBABILITY",
    "CHI2_99",
    "edge_dof",
    "default_threshold",
    "known_inlier_edges",
    "tls_weights",
    "weights_binary",
    "initial_mu",
    "tls_costs",
    "tls_cost",
    "readmit",
    "variance_factor",
    "run",
    "edge_r2",
]

KNOWN_INLIERS = ("odometry", "none")
INLIER_PROBABILITY = 0.99
CHI2_99 = {6: 16.811893829770927, 3: 11.344866730144373, 1: 6.6348966010212145}  # chi2_inv(0.99, dof), GTSAM's
MU_MIN = 1e-6  # GTSAM's floor on mu0
STAGE_RELATIVE_TOL = 1e-5  # the inner solves' relative tolerance before the last (GTSAM LM's default)
FIRST_RELATIVE_TOL = 1e-3  # the first (all weights 1) solve's: its result only sets the first weights
REBUILD_ZEROS = 0.05  # rebuild the solver when more of its edges than this have weight 0 (fill-in)
COST_FLOOR = 1e-7  # GTSAM's floor on the previous cost in the relative cost test


@dataclass(frozen=True)
class GncParams:
    """GNC settings (GTSAM's ``GncParams`` defaults); ``threshold`` is ``c2`` on ``|R e|^2``.

    ``threshold`` None: ``CHI2_99`` of the edge dimension.  ``known_inliers``: ``odometry`` (edges between
    consecutive vertex ids keep weight 1, as GTSAM's ``setKnownInliers``) or ``none``.  ``readmit``: after
    GNC, give rejected edges back whose least-squares fit stays within the threshold (see ``readmit``).
    """

    threshold: float | None = None
    known_inliers: str = "odometry"
    mu_step: float = 1.4
    max_iterations: int = 100
    relative_cost_tol: float = 1e-5
    weights_tol: float = 1e-4
    warm_start: bool = False
    readmit: bool = True

    def __post_init__(self) -> None:
        """ValueErrors naming the setting first (``robust`` for the threshold, the CLI's --robust)."""
        if self.threshold is not None and not (np.isfinite(self.threshold) and self.threshold > 0):
            raise ValueError(f"robust gnc threshold must be a positive number, got {self.threshold}")
        if self.known_inliers not in KNOWN_INLIERS:
            raise ValueError(f"known_inliers {self.known_inliers!r} is not one of {', '.join(KNOWN_INLIERS)}")
        if not self.mu_step > 1:
            raise ValueError("mu_step must be above 1")
        if self.max_iterations < 1:
            raise ValueError("max_iterations must be at least 1")

    def c2(self, dim: int) -> float:
        """The threshold on ``|R e|^2`` for a graph of ``dim`` 2 or 3."""
        return default_threshold(dim) if self.threshold is None else float(self.threshold)


def edge_dof(dim: int) -> int:
    """The dimension of an edge's residual: 6 for 3D graphs, 3 for 2D."""
    return 6 if dim == 3 else 3


def default_threshold(dim: int) -> float:
    """chi2_inv(0.99, 6) for 3D graphs, chi2_inv(0.99, 3) for 2D."""
    return CHI2_99[edge_dof(dim)]


def known_inlier_edges(ids: np.ndarray, edge_i: np.ndarray, edge_j: np.ndarray, mode: str) -> np.ndarray:
    """Indices (k,) of the edges trusted as inliers: between consecutive ids (odometry), or none."""
    if mode not in KNOWN_INLIERS:
        raise ValueError(f"known_inliers {mode!r} is not one of {', '.join(KNOWN_INLIERS)}")
    if mode == "none":
        return np.zeros(0, dtype=np.intp)
    ids = np.asarray(ids, dtype=np.int64)
    return np.flatnonzero(np.abs(ids[edge_j] - ids[edge_i]) == 1).astype(np.intp)


def tls_weights(r2: np.ndarray, mu: float, c2: float) -> np.ndarray:
    """The TLS weights (m,) for squared whitened residuals r2 (m,) (paper eq. 14, GTSAM Linear scheduler):
    1 for ``r2 <= mu/(mu+1) c2``, 0 for ``r2 >= (mu+1)/mu c2``, else ``sqrt(c2 mu (mu+1) / r2) - mu``."""
    r2 = np.asarray(r2, dtype=float)
    lower, upper = mu / (mu + 1.0) * c2, (mu + 1.0) / mu * c2
    with np.errstate(divide="ignore"):
        middle = np.clip(np.sqrt(c2 * mu * (mu + 1.0) / r2) - mu, 0.0, 1.0)
    return np.where(r2 <= lower, 1.0, np.where(r2 >= upper, 0.0, middle))


def initial_mu(r2: np.ndarray, c2: float) -> float:
    """mu0 = min c2 / (2 r2 - c2) over the residuals with 2 r2 > c2 (Remark 5), at least 1e-6;
    -1 when there is none (no GNC needed: every residual is below the threshold)."""
    r2 = np.asarray(r2, dtype=float)
    excess = 2.0 * r2 - c2
    if not (excess > 0).any():
        return -1.0
    mu = float(np.min(c2 / excess[excess > 0]))
    return max(mu, MU_MIN) if np.isfinite(mu) else -1.0


def tls_costs(r2: np.ndarray, c2: float, known: np.ndarray) -> np.ndarray:
    """The TLS cost of each edge (m,): ``0.5 min(r2, c2)``, ``0.5 r2`` for the known inliers."""
    cost = 0.5 * np.minimum(r2, c2)
    cost[known] = 0.5 * np.asarray(r2)[known]
    return cost


def tls_cost(r2: np.ndarray, c2: float, known: np.ndarray, factors: Sequence[FactorSet], poses: np.ndarray) -> float:
    """The TLS cost of a run: the edges' (``tls_costs`` of r2 (m,)) plus the extra factors' at ``poses``."""
    return float(np.sum(tls_costs(r2, c2, known))) + float(sum(f.cost(poses) for f in factors))


def variance_factor(
    r2: np.ndarray, weights: np.ndarray, i: np.ndarray, j: np.ndarray, n: int, fixed: np.ndarray, dof: int
) -> float:
    """The a posteriori variance factor of the kept edges (weight >= 0.5), ``sum r2 / redundancy``, edges only.

    r2 (m,) at the result; edges (i, j) (m,) over n poses, ``fixed`` the poses held; ``dof`` 6 (3D) or
    3 (2D).  The redundancy is ``dof`` times the kept edges less the free poses, where each connected
    piece of the kept edges without a fixed pose has one pose's worth of freedom fewer (its gauge); NaN
    without redundancy.  1 when the information matches the residuals; far below 1, the information is
    weaker than the residuals say, and a false edge can be fitted within the threshold by bending the graph."""
    kept = np.asarray(weights) >= 0.5
    labels = connected_components(n, i[kept], j[kept])
    held = np.zeros(n, dtype=bool)
    held[np.asarray(fixed, dtype=np.intp)] = True
    anchored = np.zeros(int(labels.max(initial=-1)) + 1, dtype=bool)  # labels 0 .. c-1
    anchored[labels[held]] = True
    pieces = int(np.count_nonzero(~anchored))  # pieces without a fixed pose
    unknowns = n - int(held.sum()) - pieces
    redundancy = dof * (int(kept.sum()) - unknowns)
    return float(np.sum(np.asarray(r2)[kept]) / redundancy) if redundancy > 0 else float("nan")


def weights_binary(weights: np.ndarray, tol: float) -> bool:
    """Every weight (m,) within ``tol`` of 0 or 1 (GNC's convergence on the weights)."""
    return bool(np.all(np.abs(weights - np.round(weights)) <= tol))


class _Problem:
    """The edges, their square-root information and the solver, for one GNC run.

    The solver holds the edges of nonzero weight only (an edge of weight 0 has no rows, so this is the same
    least-squares problem): it is rebuilt when that set changes, so that rejected edges between far-apart
    poses stop filling in the elimination; otherwise only the weights are swapped (``set_factors``).
    """

    def __init__(self, edges: BetweenFactors, factors, poses, fixed, lm_params: LMParams) -> None:
        self.edges = edges
        self.sqrt_info = edges.sqrt_information
        self.factors = list(factors)
        self.poses, self.fixed, self.lm_params = poses, fixed, lm_params
        self.active: np.ndarray | None = None
        self.lm = None
        self._r2: tuple[np.ndarray, np.ndarray] | None = None  # the last poses asked about and their r2

    def r2(self, poses: np.ndarray) -> np.ndarray:
        """Every edge's r2 (m,) at poses (n, 4, 4); the same array asked again gets the same numbers, not
        computed again (a stage's cost and the next weights are taken at its result)."""
        if self._r2 is not None and self._r2[0] is poses:
            return self._r2[1].copy()
        r = np.einsum("mij,mj->mi", self.sqrt_info, self.edges.residuals(poses))
        r2 = np.einsum("mi,mi->m", r, r)
        self._r2 = (poses, r2)
        return r2.copy()

    def tls_cost(self, poses: np.ndarray, c2: float, known: np.ndarray) -> float:
        return tls_cost(self.r2(poses), c2, known, self.factors, poses)

    def solve(self, weights: np.ndarray, start: np.ndarray | None, params: LMParams | None = None) -> Result:
        """LM to convergence with the edges reweighted by ``weights`` (m,), from ``start`` (None: the given poses),
        at ``params`` (None: those of the last solve; they stay for the next).

        The solver is rebuilt when an edge of nonzero weight is not in it, or when more than ``REBUILD_ZEROS``
        of the edges in it have weight 0; else the weights are swapped in place."""
        from .lm import LevenbergMarquardt

        active = weights > 0
        if self.lm is not None:
            inside = np.zeros(active.size, dtype=bool)
            inside[self.active] = True
            stale = (active & ~inside).any() or (~active[self.active]).sum() > REBUILD_ZEROS * self.active.size
        if self.lm is None or stale:
            self.active = np.flatnonzero(active)
        sub = self.edges.take(self.active)
        sub = replace(sub, sqrt_information=np.sqrt(weights[self.active])[:, None, None] * sub.sqrt_information)
        if params is not None:
            self.lm_params = params
        if self.lm is None or stale:
            self.lm = LevenbergMarquardt([sub, *self.factors], self.poses, fixed=self.fixed, params=self.lm_params)
        else:
            self.lm.set_factors(0, sub)
            self.lm.params = self.lm_params
        return self.lm.run(start=start)


def run(
    edges: BetweenFactors,
    poses: np.ndarray,
    fixed: Sequence[int],
    known: np.ndarray,
    gnc: GncParams = GncParams(),
    lm_params: LMParams = LMParams(),
    factors: Sequence[FactorSet] = (),
    progress: ProgressCallback | None = None,
    start_weights: np.ndarray | None = None,
) -> Result:
    """GNC-TLS on the graph's ``edges`` from ``poses`` (n, 4, 4); ``known`` (k,) edge indices held at weight 1;
    ``factors``: extra sets, always weight 1; ``start_weights`` (m,): the robust start's weights (skip the first
    least-squares solve; mu0 over the edges it kept, see the module docstring).  Costs in
    the Result are TLS costs (see the module docstring); ``iterations`` counts GNC stages (the first
    least-squares solve included when run), ``robust`` holds the weights."""
    start_time = time.perf_counter()
    m = len(edges)
    c2 = gnc.c2(3)
    # the stages in between stop at GTSAM's default relative tolerance (at least); the last is polished
    stage_params = replace(lm_params, relative_tol=max(lm_params.relative_tol, STAGE_RELATIVE_TOL))
    problem = _Problem(edges, factors, poses, fixed, stage_params)
    weights = np.ones(m)
    initial_cost = problem.tls_cost(poses, c2, known)
    history = [Iteration(0, initial_cost, lm_params.initial_damping, 0.0, 0.0)]
    if progress:
        progress(history[0])
    unknown = np.ones(m, dtype=bool)
    unknown[known] = False
    mus: list[float] = []
    inner = 0

    def stage(result: Result) -> None:
        nonlocal inner
        inner += result.iterations
        cost = problem.tls_cost(result.poses, c2, known)
        last = result.history[-1]
        history.append(Iteration(len(history), cost, last.lambda_, float("nan"), time.perf_counter() - start_time))
        if progress:
            progress(history[-1])

    # the first solve, every weight 1 and the outliers in, only sets the first weights: a looser tolerance
    if start_weights is not None:
        result = Result.unchanged(poses, initial_cost, "start")
    else:
        first_params = replace(stage_params, relative_tol=max(stage_params.relative_tol, FIRST_RELATIVE_TOL))
        result = problem.solve(weights, None, first_params)
        stage(result)
    considered = np.ones(m, dtype=bool) if start_weights is None else np.asarray(start_weights) >= 0.5
    considered[known] = True
    if start_weights is not None:  # the start's rejections stand should no stage run (every kept r2 small)
        weights = considered.astype(float)
    mu = initial_mu(problem.r2(poses)[considered], c2)
    termination = _first_termination(mu, unknown, result)
    prev_cost = None if start_weights is not None else result.final_cost  # None: nothing to compare with
    while termination is None:
        mus.append(mu)
        weights = tls_weights(problem.r2(result.poses), mu, c2)
        weights[known] = 1.0
        result = problem.solve(weights, result.poses if gnc.warm_start else None, stage_params)
        stage(result)
        termination = _termination(gnc, weights, result, prev_cost, len(mus))
        mu *= gnc.mu_step
        prev_cost = result.final_cost
    if termination != "interrupted" and stage_params != lm_params:
        result = problem.solve(weights, result.poses, lm_params)
        stage(result)
    readmitted: list[int] = []
    if gnc.readmit and termination != "interrupted":
        weights, result, readmitted, trial_iterations = readmit(problem, weights, result, known, c2)
        inner += trial_iterations
        if readmitted:
            stage(result)
        if result.termination == "interrupted":
            termination = "interrupted"
    rejection = Rejection(
        weights=weights,
        threshold=c2,
        known_inliers=gnc.known_inliers,
        known=np.asarray(known, dtype=np.intp),
        mu=tuple(mus),
        inner_iterations=inner,
        readmitted=tuple(readmitted),
    )
    out = Result.from_history(result.poses, history, termination, time.perf_counter() - start_time, "posegraph")
    return replace(out, robust=rejection)


def readmit(
    problem: _Problem, weights: np.ndarray, result: Result, known: np.ndarray, c2: float
) -> tuple[np.ndarray, Result, list[int], int]:
    """Give rejected edges back whose least-squares fit stays within the threshold (the consensus check).

    TLS rejects an edge when dropping it lowers the cost, which an inlier's fit sometimes does at the
    0.99 quantile (about 1 in 100 true edges); the question a user asks is whether the edge is consistent
    with the rest.  The rejected edges are tried in order of their ``r2`` at the GNC result, smallest
    first, in blocks: a block is given weight 1 and LM solves from the current poses; it is kept when the
    ``r2`` of each of its edges and of every kept edge not a known inlier stay within ``c2`` (no kept edge
    newly above it).  The block doubles after a success and goes back to one edge after a failure; a
    single edge that fails ends the pass (the rest have larger residuals).  As one edge at a time, the
    edges given back are a prefix of that order and all fit at the last block's result; with many to give back
    (torus3D: 128), in a few dozen solves instead of one each.  Returns the weights, the result, the
    readmitted edge indices in order and the LM iterations the trials took; the result's termination is
    ``interrupted`` when a solve was (its poses the last accepted ones).
    """
    unknown = np.ones(weights.size, dtype=bool)
    unknown[known] = False
    r2 = problem.r2(result.poses)
    candidates = np.flatnonzero(unknown & (weights < 0.5))
    order = candidates[np.argsort(r2[candidates], kind="stable")].tolist()
    readmitted: list[int] = []
    iterations, block = 0, 1
    while order:
        edges = order[:block]
        trial = weights.copy()
        trial[edges] = 1.0
        kept = unknown & (weights >= 0.5)  # the kept edges before this block: none may newly go above c2
        over = int(np.count_nonzero(r2[kept] > c2))
        out = problem.solve(trial, result.poses)
        iterations += out.iterations
        if out.termination == "interrupted":  # the last accepted poses, marked
            result = replace(result, termination="interrupted")
            break
        trial_r2 = problem.r2(out.poses)
        if (trial_r2[edges] > c2).any() or np.count_nonzero(trial_r2[kept] > c2) > over:
            if block == 1:
                break
            block = 1  # the next edge alone: a misfit costs one solve more than one at a time, not log2(block)
            continue
        weights, result, r2 = trial, out, trial_r2
        readmitted.extend(edges)
        del order[:block]
        block *= 2
    if readmitted and result.iterations > 1:  # a block's solve ran to the tolerance from a farther start: again
        out = problem.solve(weights, result.poses)
        iterations += out.iterations
        result = out if out.termination != "interrupted" else replace(result, termination="interrupted")
    return weights, result, readmitted, iterations


def _first_termination(mu: float, unknown: np.ndarray, result: Result) -> str | None:
    """Why GNC stops before its loop (GTSAM's degenerate cases), or None."""
    if result.termination == "interrupted":
        return "interrupted"
    if not unknown.any():
        return "converged: every edge a known inlier"
    if mu <= 0:
        return "converged: every residual below the GNC threshold"
    return None


def _termination(
    gnc: GncParams, weights: np.ndarray, result: Result, prev_cost: float | None, count: int
) -> str | None:
    """GTSAM's checkConvergence (cost, binary weights) and its iteration limit, after a reweighted solve."""
    if result.termination == "interrupted":
        return "interrupted"
    cost = result.final_cost
    if prev_cost is not None and abs(cost - prev_cost) / max(prev_cost, COST_FLOOR) < gnc.relative_cost_tol:
        return "converged: GNC cost"
    if weights_binary(weights, gnc.weights_tol):
        return "converged: GNC weights binary"
    if count >= gnc.max_iterations:
        return "max iterations"
    return None
