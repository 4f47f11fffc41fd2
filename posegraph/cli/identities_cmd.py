"""posegraph identities: every line of the identity sheet, checked numerically."""

from __future__ import annotations

import argparse

from .common import EXIT_FAILED, EXIT_OK

__all__ = ["HELP", "DESCRIPTION", "add_arguments", "run"]

HELP = "check every line of the SO(3)/SE(3) identity sheet numerically"
DESCRIPTION = (
    "Evaluate every line of Barfoot's SO(3)/SE(3) identity sheet on random samples (tiny, "
    "ordinary and near-pi angles, |rho| up to 10): max residual, pass/fail, and the true form of each "
    "misprinted line. Exit 1 if any line fails."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags."""
    p.add_argument("--seed", type=int, default=0, help="random seed of the samples (default 0)")
    p.add_argument("--failures", action="store_true", help="print only the lines that fail")


def run(args: argparse.Namespace) -> int:
    """Check every line; print the table (or the failures only)."""
    from ..identities import format_table, run_all

    results = run_all(seed=args.seed)
    shown = [r for r in results if not r.passed] if args.failures else results
    print(format_table(shown) if shown else f"all {len(results)} lines pass")
    return EXIT_FAILED if any(not r.passed for r in results) else EXIT_OK
