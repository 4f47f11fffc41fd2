"""How much do exact Jacobians matter? One graph, the posegraph backend, four linearisations.

- ``exact``: the sheet's left Jacobians (the default everywhere);
- ``J ~ 1``: ``J(e)^-1`` replaced by the identity;
- ``J ~ 1 + xi^/2``: the sheet's first-order approximation, ``J^-1 ~ 1 - e^curly/2``;
- ``right chart``: exact Jacobians moved to the right chart (``H Ad(T)``), steps ``T <- T exp(d^)``.

Residuals and costs are exact in every variant; only the steps differ.
"""

from __future__ import annotations

from dataclasses import replace

from posegraph.graph import PoseGraph

from ..optimizer import between_factors, initial_poses
from ..optimizer.lm import LevenbergMarquardt
from ..optimizer.params import LMParams
from ..optimizer.result import Result

__all__ = ["VARIANTS", "compare_jacobians"]

VARIANTS = (
    ("exact", "exact", "left"),
    ("J ~ 1", "identity", "left"),
    ("J ~ 1 + xi^/2", "first-order", "left"),
    ("right chart", "exact", "right"),
)


def compare_jacobians(
    graph: PoseGraph, init: str = "auto", params: LMParams = LMParams(), progress=None
) -> tuple[str, list[tuple[str, Result]]]:
    """(the initialisation used, [(variant, Result)]) for the variants above, from one start."""
    if graph.dim != 3:
        raise ValueError("the Jacobian comparison runs the posegraph backend (SE(3)): 3D graphs only")
    start, used, _ = initial_poses(graph, init)
    gauge = graph.gauge_vertices()
    out = []
    for name, mode, chart in VARIANTS:
        factors = replace(between_factors(graph), jacobian=mode)
        result = LevenbergMarquardt([factors], start, fixed=gauge, params=params, chart=chart).run(
            None if progress is None else (lambda it, name=name: progress(name, it))
        )
        if result.termination == "interrupted":
            raise KeyboardInterrupt  # Ctrl-C stops the whole comparison, not one variant
        out.append((name, replace(result, init=used)))
    return used, out
