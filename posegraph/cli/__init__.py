"""The ``posegraph`` command line: one entry point, a subcommand per job.

Exit codes: 0 success; 1 the optimisation failed or did not reduce the cost
(or an identity of the sheet failed); 2 bad usage or bad input (one line on
stderr: file, line, reason; no traceback); 130 interrupted (Ctrl-C), with no
output file written.

Startup stays light: the command modules import argparse-level things only.
A command's flags take their choices from the library (backends, formats,
charts, ...), so they are added only for the command being run; its heavy
modules load then, and in its ``run``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .. import __version__
from . import conventions_cmd, datasets_cmd, identities_cmd, info_cmd, optimize_cmd, smooth_cmd
from .common import EXIT_USAGE, add_quiet, interrupted, run_command

__all__ = ["COMMANDS", "build_parser", "main"]

COMMANDS = {
    "optimize": optimize_cmd,
    "info": info_cmd,
    "datasets": datasets_cmd,
    "identities": identities_cmd,
    "conventions": conventions_cmd,
    "smooth": smooth_cmd,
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


def _command(argv: Sequence[str]) -> str | None:
    """The command named in argv: its first word that is not an option (the top level's take no value)."""
    return next((a for a in argv if a != "--" and not a.startswith("-")), None)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``posegraph`` with ``argv`` (default: the process's); the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser(_command(argv))  # imports the command's part of the library
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        return interrupted()
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    return run_command(COMMANDS[args.command].run, args)
