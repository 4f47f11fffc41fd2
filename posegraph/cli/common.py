"""What the subcommands share: error reporting, progress lines, output checks.

Nothing here imports numpy or GTSAM: ``posegraph --help`` loads this module and argparse only.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Protocol

from ..errors import InputError, InputWarning

__all__ = [
    "EXIT_OK",
    "EXIT_FAILED",
    "EXIT_USAGE",
    "EXIT_INTERRUPTED",
    "UsageError",
    "Step",
    "add_quiet",
    "choices_help",
    "say",
    "progress_text",
    "run_command",
    "interrupted",
    "usage_errors",
    "flag_names",
    "require_writable",
    "show_outputs",
]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class UsageError(Exception):
    """A bad flag value or combination: one line, exit 2."""


class Step(Protocol):
    """What a progress line shows of an iteration (``posegraph.optimizer.Iteration``)."""

    iteration: int
    cost: float
    lambda_: float
    time_s: float


def add_quiet(parser: argparse.ArgumentParser) -> None:
    """The -q / --quiet flag every command has."""
    parser.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors and the final summary")


def choices_help(names: Iterable[str]) -> str:
    """'{a,b,c}': a metavar listing the primary names of a choice that also takes aliases."""
    return "{" + ",".join(names) + "}"


def say(args: argparse.Namespace, message: str) -> None:
    """A progress or warning line on stderr, unless --quiet."""
    if not getattr(args, "quiet", False):
        print(message, file=sys.stderr, flush=True)


def progress_text(it: Step, label: str = "") -> str:
    """The progress line of an iteration (iter, cost, lambda, time), ``label`` in front of it; at iteration 0
    the column header comes first, the label in front of it and the line indented to match."""
    line = f"{' ' * len(label)}{it.iteration:>5} {it.cost:18.10g} {it.lambda_:9.1e} {it.time_s:8.2f}"
    if it.iteration == 0:
        return f"{label}{'iter':>5} {'cost':>18} {'lambda':>9} {'time s':>8}\n{line}"
    return line


def run_command(fn: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run a subcommand: input and usage errors become one line on stderr and exit 2; Ctrl-C exits 130."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", InputWarning)
        default = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None) -> None:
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
            return interrupted(args.command)


def interrupted(command: str | None = None) -> int:
    """The one line of an interrupted run; its exit code."""
    print(f"posegraph{' ' + command if command else ''}: interrupted; nothing written", file=sys.stderr)
    return EXIT_INTERRUPTED


@contextlib.contextmanager
def usage_errors(flags: str | Mapping[str, str]) -> Iterator[None]:
    """A library call's ValueError (a bad parameter) as a UsageError that names the flag.

    ``flags``: the flag the call depends on (put in front of the message), or a map from the library's
    parameter names to flags (a message starting with a parameter's name starts with its flag instead;
    the library's messages name the parameter first).
    """
    try:
        yield
    except ValueError as exc:
        text = str(exc)
        if isinstance(flags, str):
            raise UsageError(f"{flags}: {text}") from None
        name, sep, rest = text.partition(" ")
        if sep and name in flags:
            text = f"{flags[name]} {rest}"
        raise UsageError(text) from None


def flag_names(*names: str) -> dict[str, str]:
    """{parameter: --parameter} with '_' as '-': for options named as their flags."""
    return {name: "--" + name.replace("_", "-") for name in names}


def require_writable(*outputs: tuple[str, str | None]) -> None:
    """Refuse, before any long work, an output path that cannot be written: (flag, path or None) pairs."""
    from ..io.atomic import check_writable

    for flag, path in outputs:
        reason = None if path is None else check_writable(path)
        if reason:
            raise UsageError(f"{flag} {path}: {reason}")


def show_outputs(args: argparse.Namespace, *outputs: tuple[str, str | None]) -> None:
    """'written: PATH' lines for the outputs given: (label, path or None) pairs."""
    for label, path in outputs:
        if path:
            say(args, f"{label}: {path}")
