"""Levenberg-Marquardt settings, shared by every backend (GTSAM's names and meanings)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

__all__ = ["CHORDAL_LAMBDA_INITIAL", "GTSAM_LAMBDA_INITIAL", "LMParams", "converged"]

GTSAM_LAMBDA_INITIAL = 1e-5  # GTSAM's LevenbergMarquardtParams default
CHORDAL_LAMBDA_INITIAL = 1e-9  # least-squares runs from a chordal guess (see LMParams)


@dataclass(frozen=True)
class LMParams:
    """Levenberg-Marquardt settings, as GTSAM's ``LevenbergMarquardtParams``.

    The damping starts at ``lambda_initial`` (None: see below) and is divided (multiplied) by
    ``lambda_factor`` after an accepted (rejected) step; a step is accepted when
    the ratio of actual to predicted cost decrease exceeds ``min_model_fidelity``.
    The run stops when the cost decreases by less than ``relative_tol`` times
    the cost or less than ``absolute_tol``, falls below ``error_tol``, after
    ``max_iters`` iterations, or when lambda reaches ``lambda_upper``.

    GTSAM's Python wrapper cannot set the model-fidelity threshold, so
    ``min_model_fidelity`` applies to the posegraph backend only (GTSAM's is 1e-3,
    the default here too).

    The defaults differ from GTSAM's in the tolerances (1e-8 relative and 1e-12
    absolute instead of 1e-5 and 1e-5), so that runs end at the optimum to many
    more digits, at the price of an iteration or two; and in the first damping
    of least squares in posegraph's own LM from a chordal guess
    (``lambda_initial=None``, resolved by ``for_start``, which ``solve``
    calls): the first step is tried at 1e-9, nearly Gauss-Newton, and if it
    fails the run goes on from GTSAM's 1e-5 (``lambda_retry``: the first
    iteration's damping is raised to at least it after a failed step; posegraph
    backend only).  The chordal guess lies in the optimum's basin, where
    damping only holds back the steps along weakly constrained directions (on
    parking-garage, a long trajectory, 1e-5 damps directions of curvature 1e-8
    and costs three iterations).
    """

    max_iters: int = 100
    relative_tol: float = 1e-8
    absolute_tol: float = 1e-12
    error_tol: float = 0.0
    lambda_initial: float | None = None
    lambda_factor: float = 10.0
    lambda_upper: float = 1e5
    lambda_lower: float = 0.0
    min_model_fidelity: float = 1e-3
    ordering: str = "colamd"
    lambda_retry: float | None = None  # last: the fields before it keep their positions

    def __post_init__(self) -> None:
        """Refuse settings no optimiser can run with (ValueError naming the field first)."""
        if self.max_iters < 1:
            raise ValueError("max_iters must be at least 1")
        for name in ("relative_tol", "absolute_tol", "error_tol"):
            if not getattr(self, name) >= 0:  # NaN too
                raise ValueError(f"{name} must be a number >= 0")
        for name in ("lambda_initial", "lambda_retry"):
            value = getattr(self, name)
            if value is not None and not 0 < value < math.inf:  # NaN too
                raise ValueError(f"{name} must be None or a finite number > 0")

    @property
    def initial_damping(self) -> float:
        """The damping the first step is tried at: ``lambda_initial``, or GTSAM's 1e-5 when None."""
        return GTSAM_LAMBDA_INITIAL if self.lambda_initial is None else self.lambda_initial

    def for_start(self, init: str) -> LMParams:
        """These settings for a least-squares run in posegraph's LM from the ``init`` guess: from a chordal
        guess, ``lambda_initial`` None becomes 1e-9 with a retry at 1e-5; otherwise unchanged."""
        if self.lambda_initial is not None or init != "chordal":
            return self
        retry = GTSAM_LAMBDA_INITIAL if self.lambda_retry is None else self.lambda_retry
        return replace(self, lambda_initial=CHORDAL_LAMBDA_INITIAL, lambda_retry=retry)

    def to_gtsam(self):
        """The same settings as ``gtsam.LevenbergMarquardtParams``."""
        import gtsam

        p = gtsam.LevenbergMarquardtParams()
        p.setMaxIterations(self.max_iters)
        p.setRelativeErrorTol(self.relative_tol)
        p.setAbsoluteErrorTol(self.absolute_tol)
        p.setErrorTol(self.error_tol)
        p.setlambdaInitial(self.initial_damping)
        p.setlambdaFactor(self.lambda_factor)
        p.setlambdaUpperBound(self.lambda_upper)
        p.setlambdaLowerBound(self.lambda_lower)
        p.setOrderingType(self.ordering.upper())
        return p


def converged(params: LMParams, current: float, new: float) -> str | None:
    """GTSAM's ``checkConvergence``: the reason to stop after a step from ``current`` to ``new``, or None."""
    if new <= params.error_tol:
        return "converged: cost below tolerance"
    decrease = current - new
    if current > 0 and decrease / current <= params.relative_tol:
        return "converged: relative decrease"
    if decrease <= params.absolute_tol:
        return "converged: absolute decrease"
    return None
