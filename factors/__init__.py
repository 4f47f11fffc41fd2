"""Custom SE(3) factors whose Jacobians come from the identity sheet (posegraph.lie).

Batched factor sets (all factors of one kind as arrays; residuals (m, 6) and
left-perturbation Jacobians (m, k, 6, 6) in one numpy pass).  They depend on
``posegraph.lie`` and numpy only; ``posegraph.bridge.custom_factors`` puts any
of them into a GTSAM graph as ``gtsam.CustomFactor``.
"""

from __future__ import annotations

import importlib
from typing import Any

from .base import FactorSet, Linearization
from .between import BetweenFactors, PriorFactors
from .loss import Cauchy, Huber, parse_loss

_LAZY = {  # the smoothing's factors, loaded on first use (a pose graph needs the between factors only)
    "InterpolationFactors": "interpolation",
    "InterpolatedBetweenFactors": "interpolation",
    "ConstantVelocityFactors": "motion",
    "motion_sqrt_information": "motion",
}

__all__ = [
    "FactorSet",
    "Linearization",
    "BetweenFactors",
    "PriorFactors",
    "InterpolationFactors",
    "InterpolatedBetweenFactors",
    "ConstantVelocityFactors",
    "motion_sqrt_information",
    "Huber",
    "Cauchy",
    "parse_loss",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_LAZY])
