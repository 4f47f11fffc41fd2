"""posegraph's own optimiser: the sheet's batched factors in a left-perturbation Levenberg-Marquardt.

Each iteration linearises every factor set with numpy, ``CHUNK`` factors at a
time (whitened residuals (c, 6), left Jacobians (c, k, 6, 6); the residuals of
the cost evaluated at the accepted step are reused), writes the numbers into a
``gtsam.GaussianFactorGraph`` whose structure is built once (the
JacobianFactors' A and b are updated in place through the buffers that
``getA()`` / ``getb()`` return: the wrapper hands out views of the C++ matrices,
not copies, which ``tests/test_solve.py`` checks so that a GTSAM upgrade that
changes it fails loudly), lets
GTSAM eliminate it (COLAMD or METIS ordering, multifrontal Cholesky), and
retracts ``T <- exp(d^) T`` for all free poses at once.  The step control is
GTSAM's: the same damping schedule, model-fidelity test (the linearised
decrease from the undamped system's error at the step, as GTSAM's LM takes it)
and convergence checks (see ``LMParams``), with one addition: where the first
step fails at a ``lambda_initial`` below ``lambda_retry`` (``solve``'s nearly
undamped first step from a chordal guess), the damping goes straight to
``lambda_retry``.  The paths differ from GTSAM's in general, since the
damping ``lambda |d|^2`` is measured in the left chart here and in the right
one there; both end at the same optimum.

A left perturbation depends on where the world's origin is: the Jacobians
hold ``Ad(Z^-1 T_i^-1)``, whose entries grow with the distance from it, so
the normal equations of a graph far from the origin (UTM coordinates, say)
are badly conditioned.  The iterations therefore run in a world frame at the
centroid of the poses (``T <- W^-1 T``, and so the absolute measurements);
every factor is invariant under this change of frame, so nothing else changes.

Poses listed as fixed are not variables (the gauge); factors touching only
fixed poses are constant and count in the cost only, and fixed poses come back
exactly as given.  ``chart="right"`` runs
the same iterations in the right chart instead (``H_right = H_left Ad(T)``,
``T <- T exp(d^)``), for comparing conventions.

``retraction`` applies the step in a chart of its own, for studying what a
mismatch does (``posegraph.conventions.variants``): ``left`` ``exp(d^) T``,
``right`` ``T exp(d^)``, and ``left-swapped`` / ``right-swapped`` the same with
the step read in the other order (``exp((P d)^)``, ``P`` = ``lie.charts.SWAP``).
The default (None) is the chart's own retraction, the only consistent choice.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import NamedTuple

import gtsam
import numpy as np

from factors.base import FactorSet, Linearization
from posegraph.lie import se3
from posegraph.lie.charts import swap_tangent

from .linear import zero_jacobian_factors
from .params import LMParams, converged
from .result import Iteration, ProgressCallback, Result

CHARTS = ("left", "right")
RETRACTIONS = ("left", "right", "left-swapped", "right-swapped")
ORDERINGS = {
    "colamd": "ColamdGaussianFactorGraph",
    "metis": "MetisGaussianFactorGraph",
    "natural": "NaturalGaussianFactorGraph",
}

__all__ = ["LevenbergMarquardt", "CHARTS", "RETRACTIONS", "ORDERINGS", "CHUNK", "chunked_costs"]

CHUNK = 1024  # factors linearised, costed and copied into GTSAM at a time: (CHUNK, k, 6, 6) temporaries of 0.6 MB


@dataclass
class _Group:
    """The factors of one set that touch q distinct free poses, with their JacobianFactors' buffers.

    Factors on the very same poses (e.g. many measurements between one pair of
    keyframes) share one JacobianFactor: their rows are stacked, which is the
    same least-squares problem with fewer, taller factors.
    """

    rows: np.ndarray  # (g,) factor indices within the set, factors on the same poses adjacent
    keys: np.ndarray  # (J, q) variable keys of each JacobianFactor
    select: np.ndarray | None  # (g, k, q) slot -> column, or None when slot s is column s
    bounds: np.ndarray  # (J + 1,) the JacobianFactors' row ranges within ``rows``
    a_views: list
    b_views: list
    factors: list  # keeps the C++ factors (and so the buffers) alive
    single: np.ndarray  # (J1,) the JacobianFactors that hold one factor: copied in bulk
    stacked: np.ndarray  # (J2,) the others: copied one by one
    chunks: list  # (f0, f1, the set's rows of JacobianFactors f0 .. f1-1: a slice where consecutive)

    @classmethod
    def build(cls, rows, keys, select, bounds) -> _Group:
        """The group's JacobianFactors (zeros) and their buffers."""
        heights = np.diff(bounds)
        factors = zero_jacobian_factors(keys, 6, heights)
        a_views = [f.getA() for f in factors]
        b_views = [f.getb() for f in factors]
        single, stacked = np.flatnonzero(heights == 1), np.flatnonzero(heights > 1)
        count = len(factors)
        per = max(1, CHUNK * count // max(1, len(rows)))  # JacobianFactors of about CHUNK rows
        chunks = []
        for f0 in range(0, count, per):
            f1 = min(f0 + per, count)
            part = rows[bounds[f0] : bounds[f1]]
            consecutive = part.size and part[-1] - part[0] == part.size - 1 and bool(np.all(np.diff(part) == 1))
            chunks.append((f0, f1, slice(int(part[0]), int(part[-1]) + 1) if consecutive else part))
        return cls(rows, keys, select, bounds, a_views, b_views, factors, single, stacked, chunks)


class _Trial(NamedTuple):
    """A step tried at one damping: accepted or not, whether the search should stop, and the
    poses, cost and step norm after it (the old ones when it was not accepted)."""

    accepted: bool
    stop: bool
    poses: np.ndarray
    cost: float
    step_norm: float


def _plan(factor_set: FactorSet, variable: np.ndarray) -> list[_Group]:
    """Group the factors of a set by the number of distinct free poses they touch, then by those poses."""
    var_keys = variable[factor_set.keys]  # (m, k), -1 for fixed poses
    m, k = var_keys.shape
    ordered = np.sort(var_keys, axis=1)
    simple = ordered[:, 0] >= 0  # every pose free and distinct: the row is its own key list
    if k > 1:
        simple &= np.all(np.diff(ordered, axis=1) > 0, axis=1)
    counts = np.full(m, k, dtype=int)
    unique_rows = {}
    for r in np.nonzero(~simple)[0].tolist():
        u = list(dict.fromkeys(int(v) for v in var_keys[r] if v >= 0))
        unique_rows[r] = u
        counts[r] = len(u)
    groups = []
    for q in range(1, k + 1):
        rows = np.nonzero(counts == q)[0]
        if rows.size == 0:
            continue
        if q == k:
            row_keys = var_keys[rows]
        else:
            row_keys = np.array([unique_rows[r] for r in rows.tolist()], dtype=np.int64).reshape(rows.size, q)
        order = np.lexsort(row_keys.T[::-1]) if q else np.arange(rows.size)
        rows, row_keys = rows[order], row_keys[order]
        new = np.ones(rows.size, dtype=bool)
        new[1:] = np.any(row_keys[1:] != row_keys[:-1], axis=1)
        starts = np.nonzero(new)[0]
        bounds = np.append(starts, rows.size)
        keys = row_keys[starts]
        identity = q == k
        select = None if identity else (var_keys[rows][:, :, None] == row_keys[:, None, :]).astype(float)
        groups.append(_Group.build(rows, keys, select, bounds))
    return groups


def _chunks(m: int) -> list[slice]:
    """Consecutive slices of at most CHUNK rows covering range(m)."""
    return [slice(lo, min(lo + CHUNK, m)) for lo in range(0, m, CHUNK)]


def chunked_costs(factor_set: FactorSet, poses: np.ndarray) -> np.ndarray:
    """``factor_set.costs(poses)`` (m,), computed CHUNK factors at a time."""
    return _evaluate(factor_set, poses)[0]


def _evaluate(factor_set: FactorSet, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(costs (m,), unwhitened residuals (m, 6)) of a set at poses, CHUNK factors at a time."""
    m = len(factor_set)
    if m <= CHUNK:
        e = factor_set.residuals(poses)
        return factor_set.costs_of(e), e
    costs, e = np.empty(m), np.empty((m, 6))
    for part in _chunks(m):
        piece = factor_set.take(part)
        e[part] = piece.residuals(poses)
        costs[part] = piece.costs_of(e[part])
    return costs, e


def _columns(group: _Group, positions: slice | np.ndarray, h: np.ndarray) -> np.ndarray:
    """The A rows (g, 6, 6q) of the group's rows at ``positions``, whose Jacobians are h (g, k, 6, 6):
    slots to columns."""
    if group.select is None:
        return np.swapaxes(h, 1, 2).reshape(h.shape[0], 6, -1)
    return np.einsum("gsq,gsij->giqj", group.select[positions], h).reshape(h.shape[0], 6, -1)


def _write_a(group: _Group, f0: int, f1: int, a: np.ndarray) -> None:
    """Copy the A rows ``a`` (g, 6, w) of JacobianFactors f0 .. f1-1 (the group's rows from ``bounds[f0]``)
    into their buffers: those of one factor in bulk, those that stack several one by one."""
    bounds, views, lo = group.bounds, group.a_views, group.bounds[f0]
    s0, s1 = np.searchsorted(group.single, [f0, f1])
    single = group.single[s0:s1]
    for f, block in zip(single.tolist(), a[bounds[single] - lo]):
        views[f][...] = block
    t0, t1 = np.searchsorted(group.stacked, [f0, f1])
    for f in group.stacked[t0:t1].tolist():
        views[f][...] = a[bounds[f] - lo : bounds[f + 1] - lo].reshape(-1, a.shape[2])


def _covered(plan: list[_Group], m: int) -> np.ndarray:
    """(m,) True for the factors of a set that are in a JacobianFactor (False: on fixed poses only)."""
    covered = np.zeros(m, dtype=bool)
    for group in plan:
        covered[group.rows] = True
    return covered


def _write_jacobians(group: _Group, jacobians: np.ndarray) -> None:
    """Copy a group's rows of ``jacobians`` (m, k, 6, 6) into its JacobianFactors' A buffers, about CHUNK
    rows at a time."""
    for f0, f1, rows in group.chunks:
        _write_a(group, f0, f1, _columns(group, slice(group.bounds[f0], group.bounds[f1]), jacobians[rows]))


def _write_b(group: _Group, values: np.ndarray) -> None:
    """Copy a group's rows of ``values`` (m, 6) into its JacobianFactors' b buffers (stacked where they share one)."""
    views = group.b_views
    for f, row in zip(group.single.tolist(), values[group.rows[group.bounds[group.single]]]):
        views[f][...] = row
    for f in group.stacked.tolist():
        views[f][...] = values[group.rows[group.bounds[f] : group.bounds[f + 1]]].reshape(-1)


class LevenbergMarquardt:
    """Levenberg-Marquardt over poses (n, 4, 4) for a list of batched factor sets.

    ``run()`` optimises from the given poses.  The pieces of an iteration are
    public for callers that ask other questions of the same linear system (the
    smoother's risk estimate): ``linearize``, ``step``, ``jacobian_times``,
    ``retract``, ``cost`` and ``set_factors``.  Their poses are in the world
    frame; a step ``delta`` (n_free, 6) is in the solver's chart and working
    frame, to be handed back to ``retract`` or ``jacobian_times``.

    ``chart`` (left, right) is the Jacobians' chart; ``retraction`` (``RETRACTIONS``,
    default: the chart's own) how ``retract`` applies a step (see the module docstring).
    """

    def __init__(
        self,
        factor_sets: Sequence[FactorSet],
        poses: np.ndarray,
        fixed: Sequence[int] = (0,),
        params: LMParams = LMParams(),
        chart: str = "left",
        retraction: str | None = None,
    ) -> None:
        if chart not in CHARTS:
            raise ValueError(f"unknown chart {chart!r}: expected one of {', '.join(CHARTS)}")
        if retraction is not None and retraction not in RETRACTIONS:
            raise ValueError(f"unknown retraction {retraction!r}: expected one of {', '.join(RETRACTIONS)}")
        self.chart = chart
        self.retraction = retraction or chart
        self._step_left = self.retraction.startswith("left")
        self._step_swapped = self.retraction.endswith("-swapped")
        self.params = params
        self._given = np.array(poses, dtype=float)
        n = self._given.shape[0]
        # the working frame W at the centroid (see the module docstring): poses and absolute measurements in it
        self._frame = np.eye(4)
        self._frame[:3, 3] = self._given[:, :3, 3].mean(axis=0) if n else 0.0
        self._frame_inv = se3.inverse(self._frame)
        self._poses = self._frame_inv @ self._given
        self._factor_sets = [fs.reframed(self._frame_inv) for fs in factor_sets]
        self._free = np.ones(n, dtype=bool)
        self._free[list(fixed)] = False
        variable = np.full(n, -1, dtype=np.int64)
        variable[self._free] = np.arange(int(self._free.sum()))
        self.n_free = int(self._free.sum())
        self._plans = [_plan(fs, variable) if len(fs) else [] for fs in self._factor_sets]
        self._graph = gtsam.GaussianFactorGraph()
        self._undamped = gtsam.GaussianFactorGraph()  # the same factors without the damping: the linearised cost
        for plan in self._plans:
            for group in plan:
                for f in group.factors:
                    self._graph.push_back(f)  # shares the factor (add would copy it)
                    self._undamped.push_back(f)
        self._in_graph = [_covered(plan, len(fs)) for plan, fs in zip(self._plans, self._factor_sets)]
        self._damping = zero_jacobian_factors(np.arange(self.n_free)[:, None], 6)
        self._damping_views = [f.getA() for f in self._damping]
        for f in self._damping:
            self._graph.push_back(f)
        self._damping_lambda = None
        self._evaluated: tuple[np.ndarray, list[np.ndarray]] | None = None  # (poses, residuals) of the last _cost
        self._ordering = self._make_ordering()  # with the damping factors: every free pose is in it
        self._residuals: list[np.ndarray] = []  # the whitened residuals (m, 6) of the system in the buffers

    def _make_ordering(self) -> gtsam.Ordering:
        kind = self.params.ordering.lower()
        if kind not in ORDERINGS:
            raise ValueError(f"unknown ordering {self.params.ordering!r}: expected one of {', '.join(ORDERINGS)}")
        return getattr(gtsam.Ordering, ORDERINGS[kind])(self._graph)

    # -- the public pieces (world-frame poses) -------------------------------
    def cost(self, poses: np.ndarray) -> float:
        """Total cost of every factor set at poses (n, 4, 4)."""
        return self._cost(self._frame_inv @ poses)

    def linearize(self, poses: np.ndarray) -> list[Linearization]:
        """Linearise every factor set at poses (n, 4, 4), in the solver's chart and working frame;
        the system is kept for ``step``."""
        return self._linearize(self._frame_inv @ poses)

    def step(self, rhs: Sequence[np.ndarray] | None = None, damping: float = 0.0) -> np.ndarray | None:
        """The least-squares step (n_free, 6) of the last ``linearize``: ``rhs`` one whitened
        (m, 6) array per factor set (default ``-residual``, the Gauss-Newton step), ``damping``
        the LM lambda.  None when the system is indeterminate."""
        if rhs is not None:
            self._write_rhs(rhs)
        step = self._solve(damping)
        if rhs is not None:
            self._write_rhs([-r for r in self._residuals])
        return step

    def jacobian_times(self, lin: Linearization, delta: np.ndarray) -> np.ndarray:
        """H d (m, 6) of one linearised factor set for a step ``delta`` (n_free, 6)."""
        full = np.zeros((self._free.size, 6))
        full[self._free] = delta
        return np.einsum("mkij,mkj->mi", lin.jacobians, full[lin.keys])

    def retract(self, poses: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """The poses (n, 4, 4) moved by the step ``delta`` (n_free, 6)."""
        return self._frame @ self._retract(self._frame_inv @ poses, delta)

    def set_factors(self, index: int, factor_set: FactorSet) -> None:
        """Replace factor set ``index`` by one on the same poses (the same factors with other
        weights, say), keeping the solver's structure: no new JacobianFactors, no new ordering."""
        old = self._factor_sets[index]
        if factor_set.keys.shape != old.keys.shape or not np.array_equal(factor_set.keys, old.keys):
            raise ValueError("the new factor set must touch the same poses as the one it replaces")
        self._factor_sets[index] = factor_set.reframed(self._frame_inv)
        self._evaluated = None

    # -- the same in the working frame ---------------------------------------
    def _cost(self, poses: np.ndarray) -> float:
        """Per set ``float(np.sum(costs))`` (``FactorSet.cost``), the costs CHUNK factors at a time; the
        residuals are kept for a linearisation at the same ``poses`` (the same array: an accepted step)."""
        total, residuals = 0.0, []
        for fs in self._factor_sets:
            costs, e = _evaluate(fs, poses)
            total += float(np.sum(costs))
            residuals.append(e)
        self._evaluated = (poses, residuals)
        return float(total)

    def _known_residuals(self, poses: np.ndarray) -> list[np.ndarray | None]:
        """The residuals of the last cost evaluation when it was at ``poses`` (the same array), else Nones."""
        evaluated, self._evaluated = self._evaluated, None
        if evaluated is not None and evaluated[0] is poses:
            return evaluated[1]
        return [None] * len(self._factor_sets)

    def _linearize(self, poses: np.ndarray) -> list[Linearization]:
        """Write the whitened system at ``poses`` into the graph's buffers; return the linearisations."""
        self._residuals = []  # the last system's arrays go before the new ones are made
        lins = []
        for fs, plan, e in zip(self._factor_sets, self._plans, self._known_residuals(poses)):
            lin = self._linearize_set(fs, poses, e)
            for group in plan:
                _write_jacobians(group, lin.jacobians)
            lins.append(lin)
        self._residuals = [lin.residual for lin in lins]
        self._write_rhs([-r for r in self._residuals])
        return lins

    def _linearize_into(self, poses: np.ndarray) -> list[np.ndarray]:
        """``_linearize`` without the (m, k, 6, 6) Jacobians of any set: each chunk of a group's factors is
        linearised and copied into its JacobianFactors at once (the same numbers).  Returns the whitened
        residuals (m, 6) of each set."""
        self._residuals = []
        residuals = []
        for fs, plan, covered, e in zip(self._factor_sets, self._plans, self._in_graph, self._known_residuals(poses)):
            r = np.empty((len(fs), 6))
            for group in plan:
                for f0, f1, rows in group.chunks:
                    lin = self._linearize_rows(fs, rows, poses, e)
                    r[rows] = lin.residual
                    _write_a(group, f0, f1, _columns(group, slice(group.bounds[f0], group.bounds[f1]), lin.jacobians))
            rest = np.flatnonzero(~covered)  # factors on fixed poses only: constant
            if rest.size:
                r[rest] = fs.take(rest).linearize(poses, None if e is None else e[rest]).residual
            residuals.append(r)
        self._residuals = residuals
        self._write_rhs([-r for r in residuals])
        return residuals

    def _linearize_rows(self, fs: FactorSet, rows: slice | np.ndarray, poses: np.ndarray, e: np.ndarray | None):
        """The linearisation of the factors ``rows`` (a slice or indices) of a set (the solver's chart)."""
        lin = fs.take(rows).linearize(poses, None if e is None else e[rows])
        if self.chart == "right":  # H_right = H_left Ad(T) for each touched pose
            np.matmul(lin.jacobians, se3.adjoint(poses[lin.keys]), out=lin.jacobians)
        return lin

    def _linearize_set(self, fs: FactorSet, poses: np.ndarray, e: np.ndarray | None = None) -> Linearization:
        """One set's linearisation, the Jacobians (m, k, 6, 6) in the solver's chart, CHUNK factors at a time
        (every number of a factor depends on its own row only: the same bits as in one pass); ``e`` (m, 6):
        its residuals at ``poses`` when known."""
        m = len(fs)
        if m <= CHUNK:
            lin = fs.linearize(poses, e)
            if self.chart == "right":  # H_right = H_left Ad(T) for each touched pose
                lin = replace(lin, jacobians=lin.jacobians @ se3.adjoint(poses[lin.keys]))
            return lin
        keys = fs.keys
        residual, cost = np.empty((m, 6)), np.empty(m)
        jacobians = np.empty((m, keys.shape[1], 6, 6))
        for part in _chunks(m):
            lin = fs.take(part).linearize(poses, None if e is None else e[part])
            residual[part], cost[part] = lin.residual, lin.cost
            if self.chart == "right":
                np.matmul(lin.jacobians, se3.adjoint(poses[lin.keys]), out=jacobians[part])
            else:
                jacobians[part] = lin.jacobians
        return Linearization(keys, residual, jacobians, cost)

    def _write_rhs(self, rhs: Sequence[np.ndarray]) -> None:
        for values, plan in zip(rhs, self._plans):
            values = np.asarray(values, dtype=float)
            for group in plan:
                _write_b(group, values)

    def _set_damping(self, lam: float) -> None:
        if lam != self._damping_lambda:
            block = np.sqrt(lam) * np.eye(6)
            for view in self._damping_views:
                view[...] = block
            self._damping_lambda = lam

    def _solve(self, lam: float) -> np.ndarray | None:
        """The damped step (n_free, 6), or None when the system is indeterminate."""
        values = self._solve_values(lam)
        return None if values is None else values.vector().reshape(self.n_free, 6)

    def _solve_values(self, lam: float) -> gtsam.VectorValues | None:
        """The damped step as GTSAM's VectorValues, or None when the system is indeterminate."""
        self._set_damping(lam)
        try:
            return self._graph.optimize(self._ordering)
        except RuntimeError as exc:  # GTSAM's IndeterminantLinearSystemException
            if "ndetermina" in str(exc):
                return None
            raise

    def _linearized_decrease(self, delta: gtsam.VectorValues) -> tuple[float, float]:
        """(old, old - new) of the linearised cost 0.5 |r + H d|^2 over all factors, as GTSAM's LM takes
        it: the undamped system's error at the step (the factors on fixed poses only are constant)."""
        old = sum(0.5 * float(np.einsum("mi,mi->", r, r)) for r in self._residuals)
        inside = sum(0.5 * float(np.einsum("mi,mi->", r[c], r[c])) for r, c in zip(self._residuals, self._in_graph))
        return old, inside - self._undamped.error(delta)

    def _retract(self, poses: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """T <- exp(d^) T (left) or T exp(d^) (right) for every free pose; d read as P d when swapped."""
        out = poses.copy()
        step = se3.exp(swap_tangent(delta) if self._step_swapped else delta)
        if self._step_left:
            out[self._free] = step @ poses[self._free]
        else:
            out[self._free] = poses[self._free] @ step
        return out

    # -- the loop ------------------------------------------------------------
    def _trial(self, poses: np.ndarray, cost: float, lam: float) -> _Trial:
        """Solve for the step at damping ``lam`` (the system in the buffers) and judge it as GTSAM does
        (model fidelity)."""
        p = self.params
        values = self._solve_values(lam)
        if values is None:
            return _Trial(False, False, poses, cost, 0.0)
        old_lin, lin_decrease = self._linearized_decrease(values)
        if lin_decrease < 0:
            return _Trial(False, False, poses, cost, 0.0)
        delta = values.vector().reshape(self.n_free, 6)
        trial = self._retract(poses, delta)
        trial_cost = self._cost(trial)
        change = cost - trial_cost
        accepted = lin_decrease > np.finfo(float).eps * old_lin and change / lin_decrease > p.min_model_fidelity
        stop = abs(change) < p.relative_tol * cost
        if accepted:
            # not np.linalg.norm: its BLAS dot wakes OpenBLAS's threads, which then spin through the next solve
            return _Trial(True, stop, trial, trial_cost, float(np.sqrt(np.einsum("ij,ij->", delta, delta))))
        return _Trial(False, stop, poses, cost, 0.0)

    def _iterate(self, poses: np.ndarray, cost: float, lam: float, retry: float = 0.0) -> tuple[_Trial, float, bool]:
        """One outer iteration: linearise, then raise the damping (to at least ``retry`` at once) until a
        step is accepted, the cost stops changing, or lambda reaches its limit.  (trial, new lambda,
        limit reached)."""
        p = self.params
        self._linearize_into(poses)
        while True:
            trial = self._trial(poses, cost, lam)
            if trial.accepted:
                return trial, max(p.lambda_lower, lam / p.lambda_factor), False
            if trial.stop:
                return trial, lam, False
            lam = max(lam * p.lambda_factor, retry)
            if lam >= p.lambda_upper:
                return trial, lam, True

    def run(self, progress: ProgressCallback | None = None, start: np.ndarray | None = None) -> Result:
        """Optimise from the given poses, or from ``start`` (n, 4, 4, world frame; a restart after
        ``set_factors``, say); the fixed poses come back exactly as given."""
        p = self.params
        poses = self._poses if start is None else self._frame_inv @ np.asarray(start, dtype=float)
        began = time.perf_counter()
        cost = self._cost(poses)
        if not np.isfinite(cost):
            raise FloatingPointError(f"the cost at the start is not finite ({cost})")
        lam = p.initial_damping
        history = [Iteration(0, cost, lam, 0.0, 0.0)]
        if progress:
            progress(history[0])
        termination = None
        if self.n_free == 0:
            termination = "nothing to optimise"
        elif cost <= p.error_tol:
            termination = "converged: cost below tolerance"
        try:
            while termination is None and len(history) <= p.max_iters:
                retry = p.lambda_retry if len(history) == 1 and p.lambda_retry is not None else 0.0
                trial, lam, limit = self._iterate(poses, cost, lam, retry)
                previous, poses, cost = cost, trial.poses, trial.cost
                history.append(Iteration(len(history), cost, lam, trial.step_norm, time.perf_counter() - began))
                if progress:
                    progress(history[-1])
                termination = "lambda limit" if limit else converged(p, previous, cost)
        except KeyboardInterrupt:
            termination = "interrupted"
        out = self._frame @ poses
        out[~self._free] = self._given[~self._free]
        termination = termination or "max iterations"
        return Result.from_history(out, history, termination, time.perf_counter() - began, "posegraph")
