"""posegraph datasets: the bundled benchmark graphs (and GTSAM's examples)."""

from __future__ import annotations

import argparse

from .common import EXIT_OK, add_quiet, table


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name,
        help="list the bundled datasets",
        description="List the bundled benchmark pose graphs (usable by name wherever a g2o file is asked for).",
    )
    p.add_argument("--gtsam", action="store_true", help="also list the pose graphs among GTSAM's example data")
    add_quiet(p)


def run(args: argparse.Namespace) -> int:
    from ..io import datasets

    rows = [
        [d.name, f"{d.dim}D" if d.dim else "", d.vertices if d.vertices is not None else "",
         d.edges if d.edges is not None else "", "" if d.reference_cost is None else f"{d.reference_cost:.9g}", d.source]
        for d in datasets.list_datasets(include_gtsam=args.gtsam)
    ]  # fmt: skip
    print(table(["name", "dim", "vertices", "edges", "reference cost", "source"], rows, align="<>>>><"))
    return EXIT_OK
