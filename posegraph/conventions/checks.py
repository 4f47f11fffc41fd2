"""Each chart's Jacobians at a twist, and their errors against numerical derivatives (numpy only).

What ``posegraph conventions`` prints: for a twist ``xi`` in the sheet's order ([rho, phi]) the pose
``T = exp(xi)`` and a between example ``T_i = T``, ``T_j = T T``, ``Z = exp(0.9 xi)``; in each chart
the exponential's and the logarithm's Jacobians, the between factor's error and Jacobians, and the
adjoint (``jacobians``); over a set of twists, the largest error of each against five-point central
differences (``check_jacobians``), and of the conversion between two charts.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..lie import se3
from ..lie.numerical import NUMERICAL_STEP, numerical_jacobian
from .charts import Chart, between_jacobians, tangent_map

__all__ = [
    "CHECK_TOL",
    "DEFAULT_TWIST",
    "JACOBIANS",
    "JacobianChecks",
    "sample_twists",
    "between_example",
    "jacobians",
    "check_jacobians",
]

CHECK_TOL = 1e-9
"""Largest error against central differences that passes (``NUMERICAL_STEP`` makes theirs far smaller)."""
DEFAULT_TWIST = (0.5, -1.0, 2.0, 0.3, -0.6, 1.2)
JACOBIANS = ("exp", "log", "H_i", "H_j")
"""The checked Jacobians: exp, log, and the between factor's with respect to T_i and T_j."""
LOG_NEAR_PI = 1e-3
"""The log Jacobian is not checked within this of pi: the log is not differentiable at pi."""
_ZERO = np.zeros(6)


def sample_twists(n: int, seed: int = 0) -> np.ndarray:
    """n twists (n, 6) in the sheet's order: angles 0, 1e-9, 1e-5, pi - 1e-4 first, then uniform up to
    pi - 1e-4; random axes; translations N(0, 2^2) per axis."""
    if n < 1:
        raise ValueError(f"n must be at least 1, not {n}")
    rng = np.random.default_rng(seed)
    angles = np.concatenate([[0.0, 1e-9, 1e-5, np.pi - 1e-4], rng.uniform(0, np.pi - 1e-4, max(0, n - 4))])[:n]
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return np.concatenate([rng.normal(scale=2.0, size=(n, 3)), angles[:, None] * axis], axis=1)


def between_example(xi_sheet: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T_i, T_j, Z) = (exp(xi), exp(xi) exp(xi), exp(0.9 xi)) for a twist in the sheet's order."""
    t = se3.exp(np.asarray(xi_sheet, dtype=float))
    return t, t @ t, se3.exp(0.9 * np.asarray(xi_sheet, dtype=float))


def jacobians(c: Chart, xi_sheet: ArrayLike) -> dict[str, np.ndarray]:
    """In chart c at T = exp(xi): the twist, exp and log Jacobians, the between example's error and
    Jacobians, and the adjoint, all in c's coordinates."""
    t, tj, z = between_example(xi_sheet)
    xi = c.from_sheet(xi_sheet)
    e, hi, hj = between_jacobians(c, t, tj, z)
    return {
        "xi": xi,
        "exp_jacobian": c.exp_jacobian(xi),
        "log_jacobian": c.log_jacobian(t),
        "between_error": e,
        "between_H_i": hi,
        "between_H_j": hj,
        "adjoint": c.adjoint(t),
    }


@dataclass(frozen=True)
class JacobianChecks:
    """Largest absolute errors against central differences over ``twists`` twists.

    Attributes:
        charts: per chart name, per entry of ``JACOBIANS``, the largest error.
        conversion_from, conversion_to: the pair of charts whose tangent map was checked.
        conversion_error: its largest error.
        twists: how many twists were checked.
        step: the step of the central differences.
    """

    charts: dict[str, dict[str, float]]
    conversion_from: str
    conversion_to: str
    conversion_error: float
    twists: int
    step: float = NUMERICAL_STEP

    @property
    def worst(self) -> float:
        """The largest error of all."""
        return max([max(e.values()) for e in self.charts.values()] + [self.conversion_error])

    @property
    def passed(self) -> bool:
        """Every error below ``CHECK_TOL``."""
        return self.worst < CHECK_TOL

    def to_dict(self) -> dict:
        conversion = {"from": self.conversion_from, "to": self.conversion_to, "max_abs_error": self.conversion_error}
        return {"charts": {name: dict(e) for name, e in self.charts.items()}, "conversion": conversion}


def _error(analytic: np.ndarray, f: Callable[[np.ndarray], np.ndarray]) -> float:
    """max |analytic - df/dd (0)|, the derivative by central differences."""
    return float(np.abs(analytic - numerical_jacobian(f, _ZERO)).max())


def _chart_errors(c: Chart, xi_sheet: np.ndarray) -> dict[str, float]:
    """The errors of c's Jacobians at one twist (log: 0.0 near pi, where it is not checked)."""
    t, tj, z = between_example(xi_sheet)
    xi = c.from_sheet(xi_sheet)

    def between(ti: np.ndarray, tjj: np.ndarray) -> np.ndarray:
        return c.from_sheet(se3.log(se3.inverse(ti @ z) @ tjj))

    _, hi, hj = between_jacobians(c, t, tj, z)
    out = {
        "exp": _error(c.exp_jacobian(xi), lambda d: c.local(t, c.exp(xi + d))),
        "log": 0.0,
        "H_i": _error(hi, lambda d: between(c.perturb(t, d), tj)),
        "H_j": _error(hj, lambda d: between(t, c.perturb(tj, d))),
    }
    if np.linalg.norm(xi_sheet[3:]) < np.pi - LOG_NEAR_PI:
        out["log"] = _error(c.log_jacobian(t), lambda d: c.log(c.perturb(t, d)))
    return out


def check_jacobians(charts: Sequence[Chart], twists: ArrayLike) -> JacobianChecks:
    """The largest error of each chart's Jacobians over the twists (m, 6) (sheet's order), and of the
    tangent map from the first chart to the last, against five-point central differences
    (step ``NUMERICAL_STEP``)."""
    xis = np.atleast_2d(np.asarray(twists, dtype=float))
    if not charts:
        raise ValueError("charts must name at least one chart")
    a, b = charts[0], charts[-1]
    errors = {c.name: dict.fromkeys(JACOBIANS, 0.0) for c in charts}
    conversion = 0.0
    for xi_sheet in xis:
        for c in charts:
            for key, value in _chart_errors(c, xi_sheet).items():
                errors[c.name][key] = max(errors[c.name][key], value)
        t = se3.exp(xi_sheet)
        conversion = max(conversion, _error(tangent_map(a, b, t), lambda d, t=t: b.local(t, a.perturb(t, d))))
    return JacobianChecks(errors, a.name, b.name, conversion, len(xis))
