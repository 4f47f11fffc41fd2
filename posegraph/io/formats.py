"""The trajectory formats by name: which carry their own times, what they are called, how a file name tells one.

No numpy here: the command line's flags take their choices from this module.
"""

from __future__ import annotations

import os

__all__ = ["FORMATS", "TIMED_FORMATS", "TITLES", "EXTENSIONS", "format_from_name"]

FORMATS = ("tum", "kitti", "euroc", "g2o")
TIMED_FORMATS = ("tum", "euroc")  # formats whose lines carry their times (the others: a side file, or i / rate)
TITLES = {"tum": "TUM", "kitti": "KITTI", "euroc": "EuRoC", "g2o": "g2o"}  # as messages write them
EXTENSIONS = {".tum": "tum", ".kitti": "kitti", ".euroc": "euroc", ".csv": "euroc", ".g2o": "g2o"}


def format_from_name(name: str | os.PathLike) -> str | None:
    """The format a file name's extension names (a '.gz' after it ignored), or None (e.g. '.txt')."""
    low = os.fspath(name).lower()
    if low.endswith(".gz"):
        low = low[:-3]
    return next((fmt for ext, fmt in EXTENSIONS.items() if low.endswith(ext)), None)
