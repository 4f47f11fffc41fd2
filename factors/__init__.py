"""Custom SE(3) factors whose Jacobians come from the identity sheet (posegraph.lie).

Batched factor sets (all factors of one kind as arrays; residuals (m, 6) and
left-perturbation Jacobians (m, k, 6, 6) in one numpy pass).  They depend on
``posegraph.lie`` and numpy only; ``posegraph.bridge.custom_factors`` puts any
of them into a GTSAM graph as ``gtsam.CustomFactor``.
"""

from .base import FactorSet, Linearization
from .between import BetweenFactors, PriorFactors
from .interpolation import InterpolatedBetweenFactors, InterpolationFactors
from .loss import Cauchy, Huber, parse_loss
from .motion import ConstantVelocityFactors, motion_sqrt_information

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
