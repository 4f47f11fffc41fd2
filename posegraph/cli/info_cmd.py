"""posegraph info INPUT: what a pose graph holds."""

from __future__ import annotations

import argparse
from collections import Counter

from .common import EXIT_OK, add_information

__all__ = ["HELP", "DESCRIPTION", "add_arguments", "run"]

HELP = "vertices, edges, components, initial cost, kept lines of a graph"
DESCRIPTION = (
    "Describe a g2o pose graph: size, dimension, connected components, fixed vertices, "
    "the cost at its poses (GTSAM's convention), its information matrices as the file gives them, and the "
    "lines kept verbatim."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags."""
    p.add_argument("input", help="a g2o file, - for standard input, a bundled dataset name or gtsam:NAME")
    add_information(p)


def run(args: argparse.Namespace) -> int:
    """Load the graph and print one line per fact."""
    import numpy as np

    from ..graph.information import describe
    from ..io import datasets
    from ..io.g2o import file_information
    from ..optimizer import graph_cost

    graph = datasets.load(args.input, information=args.information)
    repaired = 0 if graph.repaired is None else graph.repaired.size
    read_as = f"; {repaired} read by {graph.information_mode}" if repaired else ""
    labels = graph.components()
    sizes = np.bincount(labels) if labels.size else np.array([], dtype=int)
    kept = Counter(text.split(None, 1)[0] if text.strip() else "(blank)" for _, text in graph.extra)
    kept_text = ", ".join(f"{tag} x{count}" for tag, count in kept.most_common()) or "none"
    shown = ", ".join(map(str, sizes[:10].tolist())) + (", ..." if len(sizes) > 10 else "")
    rows = [
        ("source", graph.source),
        ("dimension", f"{graph.dim}D"),
        ("vertices", graph.num_vertices),
        ("edges", graph.num_edges),
        ("loop closures (edges beyond a spanning tree)", graph.num_edges - (graph.num_vertices - len(sizes))),
        ("connected components", f"{len(sizes)} (sizes {shown})"),
        ("fixed vertices (FIX)", ", ".join(str(graph.ids[v]) for v in graph.fixed) or "none (the first is the gauge)"),
        ("poses composed from edges", len(graph.initialised_from_edges)),
        ("information matrices", describe(file_information(graph)) + read_as),
        ("cost at the file's poses", graph_cost(graph)),
        ("lines kept verbatim", kept_text),
    ]
    width = max(len(key) for key, _ in rows)
    for key, value in rows:
        print(f"{key:<{width}}  {value:.10g}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    return EXIT_OK
