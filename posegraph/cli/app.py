"""The parser and the command table of ``posegraph`` (loaded by ``posegraph.cli.main`` once its signal
handlers are in place)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .. import __version__
from . import (
    conventions_cmd,
    convert_cmd,
    datasets_cmd,
    evaluate_cmd,
    identities_cmd,
    info_cmd,
    optimize_cmd,
    smooth_cmd,
)
from .common import EXIT_USAGE, add_quiet, run_command

__all__ = ["COMMANDS", "build_parser", "run"]

COMMANDS = {
    "optimize": optimize_cmd,
    "info": info_cmd,
    "datasets": datasets_cmd,
    "identities": identities_cmd,
    "conventions": conventions_cmd,
    "smooth": smooth_cmd,
    "evaluate": evaluate_cmd,
    "convert": convert_cmd,
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser: every command by name and summary, and the flags of ``command`` (all: ``"*"``)."""
    parser = argparse.ArgumentParser(
        prog="posegraph",
        description="SE(3) pose graphs on GTSAM, with the Lie algebra of Barfoot's identity sheet.",
        epilog="Run 'posegraph COMMAND --help' for the flags of a command.",
    )
    parser.add_argument("--version", action="version", version=f"posegraph {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, module in COMMANDS.items():
        p = sub.add_parser(name, help=module.HELP, description=module.DESCRIPTION)
        if command in (name, "*"):
            module.add_arguments(p)
            add_quiet(p)
    return parser


def run(argv: Sequence[str], command: str | None) -> int:
    """Parse ``argv`` (naming ``command``) and run it; the exit code (argparse's own exits: SystemExit)."""
    parser = build_parser(command)  # imports the command's part of the library
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    return run_command(COMMANDS[args.command].run, args)
