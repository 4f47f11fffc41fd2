"""GTSAM interop, in one place: pose graphs as GTSAM factor graphs, the sheet's factors as
``gtsam.CustomFactor``, robust losses as GTSAM m-estimators.

Depends on ``factors`` and ``posegraph.graph``; nothing in those depends on it.
"""

from .factors import custom_factors, noise_model, robust_estimator
from .graph import from_values, gtsam_cost, gtsam_information, to_gtsam, to_values

__all__ = [
    "custom_factors",
    "noise_model",
    "robust_estimator",
    "to_gtsam",
    "to_values",
    "from_values",
    "gtsam_information",
    "gtsam_cost",
]
