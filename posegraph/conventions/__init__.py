"""Jacobian conventions of SE(3): charts, conversions between them (``charts``, numpy only),
their Jacobians checked against numerical derivatives (``checks``, numpy only), and how much exact
Jacobians matter on a graph (``variants``, which runs the optimiser).

Every public name of ``charts`` and ``checks`` is re-exported here.
"""

from __future__ import annotations

import importlib
from typing import Any

from . import charts, checks
from .charts import *  # noqa: F403  (the names of charts.__all__)
from .checks import *  # noqa: F403  (the names of checks.__all__)

__all__ = [*charts.__all__, *checks.__all__, "variants"]  # noqa: F405  (variants: on first use)


def __getattr__(name: str) -> Any:
    if name == "variants":  # imports the optimiser (GTSAM): on first use only
        return importlib.import_module(f"{__name__}.variants")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
