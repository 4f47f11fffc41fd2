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

# every submodule loads on first use (a parser reads ``names`` alone: the charts are not built for it)
_SUBMODULES = (
    "charts",
    "checks",
    "jacobian_check",
    "operations",
    "quaternion_charts",
    "names",
    "formulas",
    "libraries",
    "variants",
)
_REEXPORTED = ("charts", "checks", "jacobian_check")  # their public names are this package's


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name == "__all__":
        return [n for module in _REEXPORTED for n in __getattr__(module).__all__] + [
            "quaternion_charts",
            "operations",
            "names",
            "formulas",
            "libraries",
            "variants",
        ]
    for module in _REEXPORTED:
        found = __getattr__(module)
        if name in found.__all__:
            value = getattr(found, name)
            globals()[name] = value
            return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
