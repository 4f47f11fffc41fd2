"""The names of the SE(3) exponential charts and the aliases of every chart, as plain data: what a parser
needs, without building the charts (``charts`` builds them under these names)."""

from __future__ import annotations

__all__ = ["EXPONENTIAL_CHARTS", "ALIASES"]

EXPONENTIAL_CHARTS = ("barfoot", "gtsam", "sophus", "left-rot")
ALIASES = {
    "manif": "sophus",
    "jaxlie": "sophus",
    "left": "barfoot",
    "right": "sophus",
    "posegraph": "barfoot",
    "ceres-eigen": "ceres",
}
