"""How much do the conventions matter? One graph, one start, the posegraph backend, seven linearisations.

Consistent (the step is applied in the chart its Jacobians were computed in):

- ``exact``: the sheet's left Jacobians, steps ``T <- exp(d^) T`` (the default everywhere);
- ``J ~ 1``: ``J(e)^-1`` replaced by the identity;
- ``J ~ 1 + xi^/2``: the sheet's first-order approximation, ``J^-1 ~ 1 - e^curly/2``;
- ``right chart``: exact Jacobians moved to the right chart (``H Ad(T)``), steps ``T <- T exp(d^)``.

Mismatched (what goes wrong in practice; exact Jacobians, the step applied elsewhere):

- ``left J, right step``: left Jacobians, steps ``T <- T exp(d^)``;
- ``right J, left step``: right-chart Jacobians ``H Ad(T)``, steps ``T <- exp(d^) T``;
- ``swapped order``: left Jacobians, the step ``d = [rho, phi]`` read as ``[phi, rho]``
  (``T <- exp((P d)^) T``, ``P = lie.charts.SWAP``).

Residuals and costs are exact in every variant; only the steps differ.  Every variant
holds the graph's gauge poses fixed at the same values, so its final poses are compared
with the exact variant's without alignment: per free pose the rotation angle
``|log(C_exact^T C)|`` (rad) and the translation distance ``|r - r_exact|`` (m), as RMSEs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from posegraph.graph import PoseGraph

from ..lie import so3
from ..optimizer import between_factors, initial_poses
from ..optimizer.lm import LevenbergMarquardt
from ..optimizer.params import LMParams
from ..optimizer.result import Iteration, Result

__all__ = ["Variant", "VARIANTS", "REFERENCE", "VariantResult", "Comparison", "pose_rmse", "compare_jacobians"]


class Variant(NamedTuple):
    """A linearisation: the factors' Jacobian mode (``FactorSet.jacobian``), the Jacobians' chart and
    the retraction (``LevenbergMarquardt``'s ``chart`` and ``retraction``)."""

    name: str
    jacobian: str  # exact, identity, first-order
    chart: str  # left (H) or right (H Ad(T))
    step: str  # left exp(d^) T, right T exp(d^), left-swapped exp((P d)^) T

    @property
    def consistent(self) -> bool:
        """True when the step is applied in the Jacobians' chart, in their order."""
        return self.step == self.chart


VARIANTS = (
    Variant("exact", "exact", "left", "left"),
    Variant("J ~ 1", "identity", "left", "left"),
    Variant("J ~ 1 + xi^/2", "first-order", "left", "left"),
    Variant("right chart", "exact", "right", "right"),
    Variant("left J, right step", "exact", "left", "right"),
    Variant("right J, left step", "exact", "right", "left"),
    Variant("swapped order", "exact", "left", "left-swapped"),
)
REFERENCE = "exact"
"""The variant whose final poses the others are measured against."""

_STEPS = {"left": "exp(d^) T", "right": "T exp(d^)", "left-swapped": "exp((P d)^) T", "right-swapped": "T exp((P d)^)"}
_JACOBIANS = {"left": "H", "right": "H Ad(T)"}
_HEADERS = (
    "variant",
    "Jacobians",
    "step",
    "iterations",
    "final cost",
    "above exact",
    "rot RMSE rad",
    "trans RMSE m",
    "time s",
    "termination",
)


def pose_rmse(reference: np.ndarray, poses: np.ndarray) -> tuple[float, float]:
    """(rotation RMSE in rad, translation RMSE in m) of poses (n, 4, 4) against reference (n, 4, 4):
    the angle of ``C_ref^T C`` and the distance between the positions, per pose; (0, 0) for n = 0."""
    if len(poses) == 0:
        return 0.0, 0.0
    c = np.swapaxes(reference[:, :3, :3], 1, 2) @ poses[:, :3, :3]
    angles = so3.angle(so3.log(c))
    distances = np.linalg.norm(poses[:, :3, 3] - reference[:, :3, 3], axis=1)
    return float(np.sqrt(np.mean(angles**2))), float(np.sqrt(np.mean(distances**2)))


@dataclass(frozen=True)
class VariantResult:
    """One variant's run (``result``) and the RMSE of its free poses from the reference's."""

    name: str
    jacobian: str
    chart: str
    step: str
    result: Result
    rot_rmse: float
    trans_rmse: float

    def to_dict(self) -> dict:
        """The report entry: the variant, the RMSEs and ``Result.to_dict()`` (history included)."""
        return {
            "jacobian": self.jacobian,
            "chart": self.chart,
            "step": self.step,
            "rot_rmse_rad": self.rot_rmse,
            "trans_rmse_m": self.trans_rmse,
            **self.result.to_dict(),
        }


@dataclass(frozen=True)
class Comparison:
    """Every variant from one start: ``init`` the initialisation used, ``initial_cost`` its cost.

    ``comparison[name]`` is one variant; ``init, pairs = comparison`` unpacks to the initialisation
    and ``[(name, Result), ...]``, the plain shape for callers that need no RMSEs.
    """

    init: str
    initial_cost: float
    variants: tuple[VariantResult, ...]

    def __iter__(self) -> Iterator:
        return iter((self.init, [(v.name, v.result) for v in self.variants]))

    def __getitem__(self, name: str) -> VariantResult:
        for v in self.variants:
            if v.name == name:
                return v
        raise KeyError(name)

    def table_rows(self) -> tuple[list[str], list[list[object]], str]:
        """(headers, rows, align) for ``posegraph.io.tables.table``: one row per variant; "above exact"
        is the final cost relative to the exact variant's (absolute when that is zero)."""
        ref = self[REFERENCE].result.final_cost
        scale = ref if ref > 0 else 1.0
        rows = [
            [
                v.name,
                f"{_JACOBIANS[v.chart]}, {v.jacobian}",
                _STEPS[v.step],
                v.result.iterations,
                f"{v.result.final_cost:.10g}",
                f"{(v.result.final_cost - ref) / scale:.1e}",
                f"{v.rot_rmse:.2e}",
                f"{v.trans_rmse:.2e}",
                f"{v.result.time_s:.3f}",
                v.result.termination,
            ]
            for v in self.variants
        ]
        return list(_HEADERS), rows, "<<<>>>>>><"

    def to_dict(self) -> dict:
        """The report: the start, the reference variant and every variant's ``to_dict()`` by name."""
        return {
            "init": self.init,
            "initial_cost": self.initial_cost,
            "reference": REFERENCE,
            "variants": {v.name: v.to_dict() for v in self.variants},
        }


def compare_jacobians(
    graph: PoseGraph,
    init: str = "auto",
    params: LMParams = LMParams(),
    progress: Callable[[str, Iteration], None] | None = None,
    variants: tuple[Variant, ...] = VARIANTS,
) -> Comparison:
    """Every variant (default ``VARIANTS``, which must hold ``REFERENCE``) from the start ``init``
    (``optimizer.INITS``); ``progress(variant name, iteration)`` after each iteration."""
    if graph.dim != 3:
        raise ValueError("the Jacobian comparison runs the posegraph backend (SE(3)): 3D graphs only")
    if not any(v.name == REFERENCE for v in variants):
        raise ValueError(f"the variants must include the reference {REFERENCE!r}")
    start, used, _ = initial_poses(graph, init)
    gauge = graph.gauge_vertices()
    runs = []
    for v in variants:
        factors = replace(between_factors(graph), jacobian=v.jacobian)
        lm = LevenbergMarquardt([factors], start, fixed=gauge, params=params, chart=v.chart, retraction=v.step)
        result = lm.run(None if progress is None else (lambda it, name=v.name: progress(name, it)))
        if result.termination == "interrupted":
            raise KeyboardInterrupt  # Ctrl-C stops the whole comparison, not one variant
        runs.append(replace(result, init=used))
    free = np.ones(graph.num_vertices, dtype=bool)
    free[gauge] = False
    ref = next(r for v, r in zip(variants, runs) if v.name == REFERENCE).poses[free]
    out = tuple(
        VariantResult(v.name, v.jacobian, v.chart, v.step, r, *pose_rmse(ref, r.poses[free]))
        for v, r in zip(variants, runs)
    )
    return Comparison(used, runs[0].initial_cost, out)
