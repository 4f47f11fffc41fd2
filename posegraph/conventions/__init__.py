"""Jacobian conventions of SE(3): charts, conversions between them (``charts``; Ceres' and g2o's in
``quaternion_charts``), the group operations with their Jacobians in any chart (``operations``),
the Jacobians checked against numerical derivatives (``checks``), which convention a user's Jacobian
is in (``jacobian_check``), the formulas table of seven libraries (``formulas``, against
``libraries``), all numpy only; and how much exact Jacobians matter on a graph (``variants``, which
runs the optimiser).

Every public name of ``charts``, ``checks`` and ``jacobian_check`` is re-exported here.
"""

from __future__ import annotations

import importlib
from typing import Any

from . import charts, checks, jacobian_check, operations, quaternion_charts
from .charts import *  # noqa: F403  (the names of charts.__all__)
from .checks import *  # noqa: F403  (the names of checks.__all__)
from .jacobian_check import *  # noqa: F403  (the names of jacobian_check.__all__)

__all__ = [
    *charts.__all__,
    *checks.__all__,
    *jacobian_check.__all__,
    "quaternion_charts",
    "operations",
    "formulas",  # noqa: F405  (on first use)
    "libraries",  # noqa: F405  (on first use)
    "variants",  # noqa: F405  (on first use)
]

_LAZY = ("formulas", "libraries", "variants")  # the table and its checks, and the optimiser (GTSAM): on first use


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
