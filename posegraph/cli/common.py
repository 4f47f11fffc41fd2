"""What the subcommands share: error reporting, progress lines, output checks, tables."""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Callable

from ..errors import InputError, InputWarning
from ..io.atomic import check_writable
from ..io.tables import table  # noqa: F401  (re-exported for the commands)

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class UsageError(Exception):
    """A bad flag value or combination: one line, exit 2."""


def add_quiet(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors and the final summary")


def say(args: argparse.Namespace, message: str) -> None:
    """A progress or warning line on stderr, unless --quiet."""
    if not getattr(args, "quiet", False):
        print(message, file=sys.stderr, flush=True)


def run_command(fn: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run a subcommand: input and usage errors become one line on stderr and exit 2."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", InputWarning)
        default = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, InputWarning):
                say(args, f"warning: {message}")
            else:
                default(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        try:
            return fn(args)
        except (InputError, UsageError) as exc:
            print(f"posegraph {args.command}: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        except KeyboardInterrupt:
            print(f"posegraph {args.command}: interrupted; nothing written", file=sys.stderr)
            return EXIT_INTERRUPTED


def require_writable(flag: str, path: str | None) -> None:
    """Refuse, before any long work, an output path that cannot be written."""
    if path is None:
        return
    reason = check_writable(path)
    if reason:
        raise UsageError(f"{flag} {path}: {reason}")
