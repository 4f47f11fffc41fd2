"""Which convention is a Jacobian in?  ``check_jacobian`` differentiates the user's function in every
chart and says which one the user's Jacobian matches (numpy only).

    check_jacobian(f, jacobian, *poses, wrt=0, output=None, charts=None, judge="five-point")

- ``f(*poses)``: poses (4, 4) in, a vector (m,) (an error, a point) or a pose (4, 4) out;
- ``jacobian``: the analytic Jacobian (m, 6) of f with respect to ``poses[wrt]`` (or a callable of
  the poses that returns it); for a pose output m = 6;
- ``output``: for a pose output, the chart its perturbation is read in (default: the same chart as
  the input's, as GTSAM, Sophus and the sheet do); ignored for vector outputs;
- ``charts``: a chart name or names (default every chart of ``ALL_CHARTS``);
- ``judge``: five-point (any f) or complex-step (an f written with complex-safe numpy only).

It returns a ``JacobianReport``: ``errors`` per chart (max |H - N| / max(1, max |N|)), ``best``,
``matches`` (best below ``MATCH_TOL``) and, per chart, the first-order map that relates it to the
best one (``H_c = H_best M``); ``str(report)`` says it in words.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._base import BaseChart
from .charts import ALL_CHARTS, Chart, chart
from .checks import judge_jacobian

__all__ = ["MATCH_TOL", "JacobianReport", "relation", "check_jacobian"]

MATCH_TOL = 1e-6
"""A Jacobian matches a chart below this (five-point differences resolve ~1e-10 for unit-scale f)."""


def relation(a: BaseChart, b: BaseChart) -> str:
    """M_ab in words: d_b = M_ab d_a (so H_a = H_b M_ab), e.g. 'P Ad(T)^-1' from the sheet to GTSAM."""
    if a.name == b.name:
        return "1"
    if not (isinstance(a, Chart) and isinstance(b, Chart)):
        return f"from_left_{b.name}(T) to_left_{a.name}(T)"
    power = (a.side == "right") - (b.side == "right")
    parts = ["P"] if b.order != "rho-phi" else []
    parts += [] if power == 0 else ["Ad(T)" if power > 0 else "Ad(T)^-1"]
    parts += ["P"] if a.order != "rho-phi" else []
    if parts[:1] == ["P"] and parts[-1:] == ["P"] and len(parts) == 2:
        return "1"
    return " ".join(parts) if parts else "1"


@dataclass(frozen=True)
class JacobianReport:
    """``errors``: per chart name, the error of the Jacobian against f's derivative in that chart;
    ``best``: the chart of least error; ``judge``: the numerical derivative used."""

    errors: dict[str, float]
    best: str
    judge: str

    @property
    def matches(self) -> bool:
        """The best chart is below MATCH_TOL."""
        return self.errors[self.best] < MATCH_TOL

    @property
    def tied(self) -> list[str]:
        """Every chart below MATCH_TOL (several: this Jacobian is the same in all of them)."""
        return [n for n, e in self.errors.items() if e < MATCH_TOL]

    def __str__(self) -> str:
        best = chart(self.best)
        verb = "matches" if self.matches else "matches no chart; closest:"
        lines = [f"{verb} {best.name} ({best.label}) to {self.errors[self.best]:.1e} ({self.judge} derivative)"]
        ties = [n for n in self.tied if n != self.best]
        if ties:
            lines.append(f"  equally (the Jacobian does not tell them apart here): {', '.join(ties)}")
        for name, err in sorted(self.errors.items(), key=lambda kv: kv[1]):
            if name != self.best and name not in ties:
                c = chart(name)
                lines.append(
                    f"  {name} ({c.label}): off by {err:.1e}; H_{name} = H_{best.name} M, M = {relation(c, best)}"
                )
        return "\n".join(lines)


def _charts(charts: str | Sequence[str] | None) -> list[BaseChart]:
    if charts is None:
        return list(ALL_CHARTS.values())
    names = [charts] if isinstance(charts, str) else list(charts)
    return [chart(n) for n in names]


def check_jacobian(
    f: Callable[..., ArrayLike],
    jacobian: ArrayLike | Callable[..., ArrayLike],
    *poses: ArrayLike,
    wrt: int = 0,
    output: str | None = None,
    charts: str | Sequence[str] | None = None,
    judge: str = "five-point",
) -> JacobianReport:
    """The error of ``jacobian`` against f's derivative with respect to ``poses[wrt]`` in each chart;
    see the module docstring."""
    poses_ = [np.asarray(p, dtype=float) for p in poses]
    if not poses_ or not 0 <= wrt < len(poses_):
        raise ValueError(f"wrt must index one of the {len(poses_)} poses given, got {wrt}")
    if any(p.shape != (4, 4) for p in poses_):
        raise ValueError("every pose must be a 4x4 matrix")
    h = np.asarray(jacobian(*poses_) if callable(jacobian) else jacobian, dtype=float)
    value = np.asarray(f(*poses_))
    pose_out = value.shape == (4, 4)

    def moved(c: BaseChart, d: np.ndarray) -> list[np.ndarray]:
        args = list(poses_)
        args[wrt] = c.perturb(poses_[wrt], d)
        return args

    errors = {}
    for c in _charts(charts):
        out_chart = chart(output) if (pose_out and output) else c
        if pose_out:

            def g(d, c=c, out_chart=out_chart):
                return out_chart.local(value, np.asarray(f(*moved(c, d))))

        else:

            def g(d, c=c):
                return np.asarray(f(*moved(c, d)))

        errors[c.name], used = _judge(h, g, judge)
    best = min(errors, key=errors.get)
    return JacobianReport(errors, best, used)


def _judge(h: np.ndarray, g: Callable, judge: str) -> tuple[float, str]:
    """judge_jacobian, one direction at a time (a user's f need not take a batch)."""
    if judge == "complex-step":
        from ..lie.numerical import complex_step_jacobian

        try:
            n = complex_step_jacobian(g, np.zeros(6))
            return float(np.abs(h - n.reshape(h.shape)).max() / max(1.0, float(np.abs(n).max()))), "complex-step"
        except TypeError:
            pass
    return judge_jacobian(h, g, 6, "five-point")
