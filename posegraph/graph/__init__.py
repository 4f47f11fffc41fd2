"""Pose graphs: the model (``PoseGraph``), graph algorithms, synthetic graphs with ground truth (``synthetic``,
loaded on first use)."""

from __future__ import annotations

import importlib
from typing import Any

from .algorithms import compose_from_edges, connected_components
from .model import PoseGraph

__all__ = ["PoseGraph", "connected_components", "compose_from_edges", "synthetic"]


def __getattr__(name: str) -> Any:
    if name == "synthetic":
        return importlib.import_module(f"{__name__}.synthetic")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
