"""What an optimisation reports: poses, costs, iterations, time, why it stopped, history."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Iteration", "Rejection", "Result", "TERMINATIONS", "ProgressCallback"]


@dataclass(frozen=True)
class Iteration:
    """One accepted (or final, rejected) iteration: cost after it, damping, step norm, elapsed time."""

    iteration: int
    cost: float
    lambda_: float
    step_norm: float
    time_s: float

    def to_dict(self) -> dict:
        step = None if np.isnan(self.step_norm) else self.step_norm  # NaN: not reported by the backend
        return {
            "iteration": self.iteration,
            "cost": self.cost,
            "lambda": self.lambda_,
            "step_norm": step,
            "time_s": self.time_s,
        }


@dataclass(frozen=True)
class Rejection:
    """What graduated non-convexity (GNC, ``posegraph.optimizer.gnc``) decided about each edge.

    Attributes:
        weights: (m,) final TLS weight of each edge in [0, 1]; 1 for the known inliers.
        threshold: the inlier threshold ``c2`` on the squared whitened residual ``|R e|^2``.
        known_inliers: how the known inliers were chosen (``odometry`` or ``none``).
        known: (k,) indices of the known-inlier edges.
        mu: the GNC parameter of each reweighted solve, in order (empty: no reweighting was needed).
        inner_iterations: Levenberg-Marquardt iterations over all solves (None where GTSAM does not say).
        readmitted: edges GNC rejected and the consensus check gave back (``gnc.readmit``), in order.
        restarts: GNC runs restarted from the chordal guess over the kept edges (``restarts``); ``mu`` and
            ``readmitted`` are those of the run kept.
        variance_factor: the a posteriori variance factor of the kept edges at the result, ``sum r2 /
            redundancy`` (edges only, extra factors aside; NaN without redundancy): 1 when the information
            matches the residuals (``gnc.variance_factor``).
    """

    weights: np.ndarray
    threshold: float
    known_inliers: str
    known: np.ndarray
    mu: tuple[float, ...] = ()
    inner_iterations: int | None = None
    readmitted: tuple[int, ...] = ()
    restarts: int = 0
    variance_factor: float = float("nan")

    @property
    def rejected(self) -> np.ndarray:
        """(r,) indices of the rejected edges: final weight below 0.5."""
        return np.flatnonzero(self.weights < 0.5)

    def to_dict(self) -> dict:
        return {
            "method": "gnc-tls",
            "threshold": self.threshold,
            "known_inliers": self.known_inliers,
            "known_inlier_edges": len(self.known),
            "rejected": int(self.rejected.size),
            "rejected_edges": self.rejected.tolist(),
            "mu": list(self.mu),
            "inner_iterations": self.inner_iterations,
            "readmitted_edges": list(self.readmitted),
            "restarts": self.restarts,
            "variance_factor": self.variance_factor if np.isfinite(self.variance_factor) else None,
            "edge_weights": np.asarray(self.weights, dtype=float).tolist(),
        }


@dataclass(frozen=True)
class Result:
    """The outcome of ``posegraph.optimizer``.

    Attributes:
        poses: optimised poses, (n, 4, 4) or (n, 3, 3) for 2D.
        initial_cost, final_cost: GTSAM's cost convention (0.5 sum e^T Omega e, or the robust loss)
            at the start of the optimisation (after the initialisation) and at its end.
        file_cost: the cost at the graph's own poses (before any initialisation).
        iterations: outer iterations run.
        time_s: wall time of the whole run, initialisation included.
        init_time_s: of which the initialisation.
        termination: why it stopped (see ``TERMINATIONS``).
        history: per-iteration cost, lambda, step norm and time; entry 0 is the start.
        backend, init: what ran; ``init`` is the one ``auto`` picked, when it did.
        notes: facts worth telling the user (e.g. how ``auto`` chose).
        robust: the per-edge GNC weights and the rejected edges (:class:`Rejection`), None without GNC.
    """

    poses: np.ndarray
    initial_cost: float
    final_cost: float
    iterations: int
    time_s: float
    termination: str
    history: tuple[Iteration, ...]
    backend: str
    init: str
    init_time_s: float = 0.0
    file_cost: float | None = None
    notes: tuple[str, ...] = field(default=())
    robust: Rejection | None = None

    @classmethod
    def from_history(
        cls, poses: np.ndarray, history: Sequence[Iteration], termination: str, time_s: float, backend: str
    ) -> Result:
        """A backend's result: the costs and the iteration count read from the history."""
        return cls(
            poses=poses,
            initial_cost=history[0].cost,
            final_cost=history[-1].cost,
            iterations=history[-1].iteration,
            time_s=time_s,
            termination=termination,
            history=tuple(history),
            backend=backend,
            init="",
        )

    @classmethod
    def unchanged(cls, poses: np.ndarray, cost: float, termination: str) -> Result:
        """A run that did not move the poses (every pose fixed, say)."""
        return cls.from_history(poses, [Iteration(0, cost, 0.0, 0.0, 0.0)], termination, 0.0, "")

    @property
    def improved(self) -> bool:
        return self.final_cost < self.initial_cost

    def to_dict(self) -> dict:
        """The report written by ``--report``: everything but the poses."""
        out = {
            "backend": self.backend,
            "init": self.init,
            "file_cost": self.file_cost,
            "initial_cost": self.initial_cost,
            "final_cost": self.final_cost,
            "iterations": self.iterations,
            "time_s": self.time_s,
            "init_time_s": self.init_time_s,
            "termination": self.termination,
            "improved": self.improved,
            "notes": list(self.notes),
            "history": [h.to_dict() for h in self.history],
        }
        if self.robust is not None:
            out["gnc"] = self.robust.to_dict()
        return out


TERMINATIONS = {
    "converged: relative decrease": "the cost decreased by less than the relative tolerance",
    "converged: absolute decrease": "the cost decreased by less than the absolute tolerance",
    "converged: cost below tolerance": "the cost fell below the error tolerance",
    "max iterations": "the iteration limit was reached",
    "lambda limit": "no step decreased the cost, even with the largest damping",
    "diverged: cost increased": "a Gauss-Newton or Dogleg step raised the cost; the poses before it are returned",
    "converged: graduated non-convexity finished": "GTSAM's GNC ran its schedule to the end",
    "converged: GNC weights binary": "every GNC weight is within its tolerance of 0 or 1",
    "converged: GNC cost": "the weighted cost changed by less than GNC's relative tolerance",
    "converged: every residual below the GNC threshold": "no edge needs down-weighting: the least-squares result",
    "converged: every edge a known inlier": "GNC has no edge to decide about: the least-squares result",
    "nothing to optimise": "every pose is fixed",
    "interrupted": "stopped by the user (Ctrl-C); the best poses so far are returned",
}

ProgressCallback = Callable[[Iteration], None]
"""Called after every iteration (and once at the start, iteration 0)."""
