"""posegraph datasets: the bundled benchmark graphs (and GTSAM's examples)."""

from __future__ import annotations

import argparse

from .common import EXIT_OK

__all__ = ["HELP", "DESCRIPTION", "add_arguments", "run"]

HELP = "list the bundled datasets"
DESCRIPTION = "List the bundled benchmark pose graphs (usable by name wherever a g2o file is asked for)."


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags."""
    p.add_argument("--gtsam", action="store_true", help="also list the pose graphs among GTSAM's example data")


def _blank(value: object) -> object:
    return "" if value is None else value


def run(args: argparse.Namespace) -> int:
    """One row per dataset."""
    from ..io import datasets
    from ..io.tables import table

    rows = [
        [
            d.name,
            f"{d.dim}D" if d.dim else "",
            _blank(d.vertices),
            _blank(d.edges),
            "" if d.reference_cost is None else f"{d.reference_cost:.9g}",
            d.source,
        ]
        for d in datasets.list_datasets(include_gtsam=args.gtsam)
    ]
    print(table(["name", "dim", "vertices", "edges", "reference cost", "source"], rows, align="<>>>><"))
    return EXIT_OK
