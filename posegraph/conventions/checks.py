"""Each chart's Jacobians at an example, and their errors against numerical derivatives (numpy only).

An ``Example`` fixes the poses: ``T = exp(xi)`` for a twist in the sheet's order ([rho, phi]), a
between measurement ``Z`` of ``T_i^-1 T_j`` (default ``T_i = T``, ``T_j = T T``, ``Z = exp(0.9 xi)``),
a point and an interpolation fraction alpha.  In each chart (``jacobians``): the exponential's and
the logarithm's Jacobians (at xi, at T), the between error's (H_i, H_j), the adjoint (at T), acting
on the point (T p), the inverse (of T), composing (T_i T_j), plus (T_i plus d with
d = minus(T_i, T_j), so plus lands on T_j), minus (T_i, T_j) and interpolation (T_i to T_j at alpha:
the sheet's A(alpha, xi) in that chart).

``check_jacobians`` judges every one by the numerical derivative of the operation itself in the
chart: the complex step (``posegraph.lie.complex_step``: no cancellation, resolves ~1e-16) where
the operation takes complex input, else five-point central differences (h = 1e-4, resolves
~1e-11); each entry says which judged it.  Five-point does not judge the entries that take a log
within ``LOG_NEAR_PI`` of pi (the log jumps there): they are ``None``, "n/a (near pi)".
Errors are ``max |H - N| / max(1, max |N|)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..lie import se3, so3
from ..lie.numerical import NUMERICAL_STEP, complex_step_jacobian, numerical_jacobian
from . import _ops
from . import operations as ops
from ._base import BaseChart
from .charts import Chart, tangent_map

__all__ = [
    "CHECK_TOL",
    "DEFAULT_TWIST",
    "DEFAULT_POINT",
    "DEFAULT_ALPHA",
    "JACOBIANS",
    "JUDGES",
    "LOG_NEAR_PI",
    "Example",
    "example",
    "JacobianChecks",
    "sample_twists",
    "between_example",
    "judge_jacobian",
    "jacobians",
    "check_jacobians",
]

CHECK_TOL = 1e-9
"""Largest error against the numerical derivative that passes."""
DEFAULT_TWIST = (0.5, -1.0, 2.0, 0.3, -0.6, 1.2)
DEFAULT_POINT = (1.0, -2.0, 0.5)
DEFAULT_ALPHA = 0.3
JACOBIANS = (
    "exp",
    "log",
    "H_i",
    "H_j",
    "adjoint",
    "act_T",
    "act_p",
    "inverse",
    "compose_1",
    "compose_2",
    "plus_T",
    "plus_d",
    "minus_1",
    "minus_2",
    "interp_1",
    "interp_2",
)
"""The checked Jacobians: exp, log, between (T_i, T_j), adjoint, act (T, p), inverse, compose (T_1, T_2),
plus (T, d), minus (T_1, T_2), interpolation (T_1, T_2)."""
JUDGES = ("complex-step", "five-point")
LOG_NEAR_PI = 1e-3
"""Five-point does not judge a log within this of pi: the log is not continuous at pi."""
_ZERO = np.zeros(6)


@dataclass(frozen=True)
class Example:
    """The poses (4, 4) and the point (3,) the Jacobians are taken at; ``xi``: T's twist [rho, phi]."""

    xi: np.ndarray
    t: np.ndarray
    ti: np.ndarray
    tj: np.ndarray
    z: np.ndarray
    point: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_POINT))
    alpha: float = DEFAULT_ALPHA


def between_example(xi_sheet: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T_i, T_j, Z) = (exp(xi), exp(xi) exp(xi), exp(0.9 xi)) for a twist in the sheet's order."""
    t = se3.exp(np.asarray(xi_sheet, dtype=float))
    return t, t @ t, se3.exp(0.9 * np.asarray(xi_sheet, dtype=float))


def example(
    xi_sheet: ArrayLike = DEFAULT_TWIST,
    ti: ArrayLike | None = None,
    tj: ArrayLike | None = None,
    z: ArrayLike | None = None,
    point: ArrayLike = DEFAULT_POINT,
    alpha: float = DEFAULT_ALPHA,
) -> Example:
    """An Example at T = exp(xi); T_i, T_j, Z default to ``between_example(xi)``."""
    xi = np.asarray(xi_sheet, dtype=float)
    if xi.shape != (6,):
        raise ValueError(f"xi must have 6 numbers, got shape {xi.shape}")
    defaults = between_example(xi)
    given = [defaults[k] if v is None else np.asarray(v, dtype=float) for k, v in enumerate((ti, tj, z))]
    for name, pose in zip(("ti", "tj", "z"), given):
        if pose.shape != (4, 4):
            raise ValueError(f"{name} must be a 4x4 pose, got shape {pose.shape}")
    p = np.asarray(point, dtype=float)
    if p.shape != (3,):
        raise ValueError(f"point must have 3 numbers, got shape {p.shape}")
    return Example(xi, se3.exp(xi), *given, point=p, alpha=float(alpha))


def _as_example(x: Example | ArrayLike) -> Example:
    return x if isinstance(x, Example) else example(x)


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


def _twist(c: BaseChart, ex: Example) -> np.ndarray:
    """T's coordinates in chart c: S^T xi (exponential charts, exact), else c.log(T)."""
    return c.from_sheet(ex.xi) if isinstance(c, Chart) else c.log(ex.t)


@dataclass(frozen=True)
class _Item:
    """One checked Jacobian: its value, the operation it differentiates (d -> chart coordinates), and
    the rotation whose log the operation takes (None: none near which five-point fails)."""

    analytic: np.ndarray
    f: Callable[[np.ndarray], np.ndarray]
    log_of: np.ndarray | None = None


def _items(c: BaseChart, ex: Example) -> dict[str, _Item]:
    t, ti, tj, z, p, alpha = ex.t, ex.ti, ex.tj, ex.z, ex.point, ex.alpha
    xi = _twist(c, ex)
    quaternion = not isinstance(c, Chart)
    _, hi, hj = c.between_jacobians(ti, tj, z)
    t_inv, h_inv = ops.inverse(c, t)
    t12, h1, h2 = ops.compose(c, ti, tj)
    d0, m1, m2 = ops.minus(c, ti, tj)
    x, p_t, p_d = ops.plus(c, ti, d0)
    ta, i1, i2 = ops.interpolate(c, ti, tj, alpha)
    _, a_t, a_p = ops.act(c, t, p)
    rel = c.relative(ti, tj)
    return {
        "exp": _Item(c.exp_jacobian(xi), lambda d: c.local(t, c.exp(xi + d)), t if quaternion else None),
        "log": _Item(c.log_jacobian(t), lambda d: c.log(c.perturb(t, d)), t),
        "H_i": _Item(hi, lambda d: c.between_error(c.perturb(ti, d), tj, z)),
        "H_j": _Item(hj, lambda d: c.between_error(ti, c.perturb(tj, d), z)),
        "adjoint": _Item(c.adjoint(t), lambda d: c.log(c.mul(c.mul(t, c.exp(d)), c.inv(t)))),
        "act_T": _Item(a_t, lambda d: ops.act_value(c.perturb(t, d), p)),
        "act_p": _Item(a_p, lambda d: ops.act_value(t, p + d)),
        "inverse": _Item(h_inv, lambda d: c.local(t_inv, _ops.inverse(c.perturb(t, d)))),
        "compose_1": _Item(h1, lambda d: c.local(t12, c.perturb(ti, d) @ tj)),
        "compose_2": _Item(h2, lambda d: c.local(t12, ti @ c.perturb(tj, d))),
        "plus_T": _Item(p_t, lambda d: c.local(x, c.perturb(c.perturb(ti, d), d0))),
        "plus_d": _Item(p_d, lambda d: c.local(x, c.perturb(ti, d0 + d)), rel),
        "minus_1": _Item(m1, lambda d: c.local(c.perturb(ti, d), tj), rel),
        "minus_2": _Item(m2, lambda d: c.local(ti, c.perturb(tj, d)), rel),
        "interp_1": _Item(i1, lambda d: c.local(ta, ops.interpolate_value(c.perturb(ti, d), tj, alpha)), rel),
        "interp_2": _Item(i2, lambda d: c.local(ta, ops.interpolate_value(ti, c.perturb(tj, d), alpha)), rel),
    }


def judge_jacobian(
    analytic: ArrayLike, f: Callable[[np.ndarray], np.ndarray], n: int = 6, judge: str = "complex-step"
) -> tuple[float, str]:
    """(error, judge used) of ``analytic`` (..., n) against f's derivative at 0 (f: (n,) -> (...)).

    ``judge`` complex-step (f evaluated at a batch of n complex points; five-point if f drops the
    imaginary part) or five-point.  Error: max |H - N| / max(1, max |N|)."""
    if judge not in JUDGES:
        raise ValueError(f"judge must be one of {', '.join(JUDGES)}, not {judge!r}")
    zero = np.zeros(n)
    numeric, used = None, "five-point"
    if judge == "complex-step":
        try:
            numeric, used = complex_step_jacobian(f, zero, batched=True), "complex-step"
        except TypeError:
            numeric = None
    if numeric is None:
        numeric = numerical_jacobian(f, zero)
    analytic = np.asarray(analytic, dtype=float)
    numeric = np.reshape(numeric, analytic.shape)
    return float(np.abs(analytic - numeric).max() / max(1.0, float(np.abs(numeric).max()))), used


def _near_pi(rotation_of: np.ndarray | None) -> bool:
    return rotation_of is not None and float(so3.angle(so3.log(rotation_of[:3, :3]))) >= np.pi - LOG_NEAR_PI


def jacobians(c: BaseChart, x: Example | ArrayLike) -> dict[str, np.ndarray]:
    """In chart c at an Example (or a twist: ``example(xi)``): T's coordinates, the between error, and
    every Jacobian of ``JACOBIANS`` (the between ones as ``between_H_i``/``between_H_j``, the exp and log
    ones as ``exp_jacobian``/``log_jacobian``), all in c's coordinates."""
    ex = _as_example(x)
    items = _items(c, ex)
    out = {"xi": _twist(c, ex), "between_error": c.between_error(ex.ti, ex.tj, ex.z)}
    names = {"exp": "exp_jacobian", "log": "log_jacobian", "H_i": "between_H_i", "H_j": "between_H_j"}
    out.update({names.get(k, k): v.analytic for k, v in items.items()})
    return out


@dataclass(frozen=True)
class JacobianChecks:
    """Largest errors against the numerical derivatives over ``twists`` examples.

    Attributes:
        charts: per chart name, per entry of ``JACOBIANS``, the largest error (None: not judged, near pi).
        judges: per chart name, per entry, the judge used ("complex-step", "five-point").
        conversion_from, conversion_to: the pair of charts whose tangent map was checked.
        conversion_error: its largest error; conversion_judge: its judge.
        twists: how many examples were checked.
        step: the step of the central differences (where they judged).
    """

    charts: dict[str, dict[str, float | None]]
    conversion_from: str
    conversion_to: str
    conversion_error: float
    twists: int
    step: float = NUMERICAL_STEP
    judges: dict[str, dict[str, str]] = field(default_factory=dict)
    conversion_judge: str = "complex-step"

    @property
    def worst(self) -> float:
        """The largest error of all (entries not judged left out)."""
        values = [v for e in self.charts.values() for v in e.values() if v is not None]
        return max(values + [self.conversion_error])

    @property
    def passed(self) -> bool:
        """Every error below ``CHECK_TOL``."""
        return self.worst < CHECK_TOL

    def to_dict(self) -> dict:
        conversion = {
            "from": self.conversion_from,
            "to": self.conversion_to,
            "max_error": self.conversion_error,
            "judge": self.conversion_judge,
        }
        charts = {
            name: {k: {"max_error": v, "judge": self.judges.get(name, {}).get(k)} for k, v in e.items()}
            for name, e in self.charts.items()
        }
        return {"charts": charts, "conversion": conversion, "examples": self.twists}


def _merge(old: tuple[float | None, str] | None, new: tuple[float | None, str]) -> tuple[float | None, str]:
    """The larger error of two (None: not judged), and the weaker judge of the two."""
    if old is None:
        return new
    values = [v for v in (old[0], new[0]) if v is not None]
    judge = "five-point" if "five-point" in (old[1], new[1]) else old[1]
    return (max(values) if values else None), judge


def _chart_errors(c: BaseChart, ex: Example, judge: str) -> dict[str, tuple[float | None, str]]:
    out = {}
    for key, item in _items(c, ex).items():
        if judge == "five-point" and _near_pi(item.log_of):
            out[key] = (None, "n/a (near pi)")
        else:
            n = 3 if key == "act_p" else 6
            out[key] = judge_jacobian(item.analytic, item.f, n, judge)
    return out


def check_jacobians(
    charts: Sequence[BaseChart], examples: ArrayLike | Sequence[Example], judge: str = "complex-step"
) -> JacobianChecks:
    """The largest error of each chart's Jacobians over the examples (or twists (m, 6), the sheet's
    order, each ``example(xi)``), and of the tangent map from the first chart to the last, against
    the numerical derivative: ``judge`` complex-step (five-point where it does not apply) or five-point."""
    if not charts:
        raise ValueError("charts must name at least one chart")
    if judge not in JUDGES:
        raise ValueError(f"judge must be one of {', '.join(JUDGES)}, not {judge!r}")
    if isinstance(examples, Sequence) and examples and isinstance(examples[0], Example):
        exs = list(examples)
    else:
        exs = [example(x) for x in np.atleast_2d(np.asarray(examples, dtype=float))]
    a, b = charts[0], charts[-1]
    merged: dict[str, dict[str, tuple[float | None, str]]] = {c.name: {} for c in charts}
    conversion: tuple[float | None, str] | None = None
    for ex in exs:
        for c in charts:
            for key, value in _chart_errors(c, ex, judge).items():
                merged[c.name][key] = _merge(merged[c.name].get(key), value)
        t = ex.t
        value = judge_jacobian(tangent_map(a, b, t), lambda d, t=t: b.local(t, a.perturb(t, d)), 6, judge)
        conversion = _merge(conversion, value)
    errors = {name: {k: v[0] for k, v in e.items()} for name, e in merged.items()}
    judges = {name: {k: v[1] for k, v in e.items()} for name, e in merged.items()}
    return JacobianChecks(errors, a.name, b.name, float(conversion[0]), len(exs), NUMERICAL_STEP, judges, conversion[1])
