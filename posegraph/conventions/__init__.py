"""Jacobian conventions of SE(3): charts, conversions between them (``charts``, numpy only),
their Jacobians checked against numerical derivatives (``checks``, numpy only), and how much exact
Jacobians matter on a graph (``variants``, which runs the optimiser).
"""

from __future__ import annotations

import importlib
from typing import Any

from .charts import (
    ALIASES,
    CHARTS,
    G2O_ROTATION_SCALE,
    Chart,
    between_jacobians,
    chart,
    convert_covariance,
    convert_information,
    convert_jacobian,
    convert_vector,
    information_g2o_to_phi,
    information_phi_to_g2o,
    tangent_map,
)
from .checks import CHECK_TOL, DEFAULT_TWIST, JACOBIANS, JacobianChecks, check_jacobians, jacobians, sample_twists

__all__ = [
    "Chart",
    "CHARTS",
    "ALIASES",
    "chart",
    "tangent_map",
    "convert_vector",
    "convert_covariance",
    "convert_information",
    "convert_jacobian",
    "between_jacobians",
    "G2O_ROTATION_SCALE",
    "information_g2o_to_phi",
    "information_phi_to_g2o",
    "CHECK_TOL",
    "DEFAULT_TWIST",
    "JACOBIANS",
    "JacobianChecks",
    "check_jacobians",
    "jacobians",
    "sample_twists",
    "variants",
]


def __getattr__(name: str) -> Any:
    if name == "variants":  # imports the optimiser (GTSAM): on first use only
        return importlib.import_module(f"{__name__}.variants")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
