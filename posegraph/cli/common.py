"""What the subcommands share: error reporting, progress lines, the checks of input and output files,
outputs written all or none.

Nothing here imports numpy or GTSAM: ``posegraph --help`` loads this module and argparse only.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import stat
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Protocol

from ..errors import InputError, InputWarning
from . import signals

if TYPE_CHECKING:
    from ..io.atomic import OutputSet

__all__ = [
    "EXIT_OK",
    "EXIT_FAILED",
    "EXIT_USAGE",
    "EXIT_INTERRUPTED",
    "EXIT_TERMINATED",
    "UsageError",
    "Step",
    "add_quiet",
    "add_information",
    "add_force",
    "choices_help",
    "say",
    "progress_text",
    "progress_printer",
    "run_command",
    "usage_errors",
    "flag_names",
    "check_files",
    "outputs",
    "show_outputs",
]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 130, 143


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


def add_force(parser: argparse.ArgumentParser) -> None:
    """The --force flag of every command that writes files."""
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace read-only output files too (never an input, a directory, a FIFO or a device)",
    )


def add_information(parser: argparse.ArgumentParser) -> None:
    """``--information MODE``: how a g2o file's matrices that are not positive definite are read."""
    from ..graph.information import FLOOR, MODES

    parser.add_argument(
        "--information",
        default=MODES[0],
        choices=MODES,
        help=f"information matrices that are not positive definite: clip (default: eigenvalues below {FLOOR:g} "
        "lambda_max raised to it), strict (refuse the file), block-diagonal (cross terms dropped, then clip), "
        "isotropic (SE-Sync's reading, every edge); the file's text is written back unchanged either way",
    )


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


def progress_printer(args: argparse.Namespace, label: str = "") -> Callable[[Step], None]:
    """The progress callback of an optimisation: a signal checkpoint, then its line (unless --quiet)."""

    def show(it: Step) -> None:
        signals.checkpoint()
        say(args, progress_text(it, label))

    return show


def run_command(fn: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run a subcommand: input, usage and output errors become one line on stderr and exit 2.

    An error after a signal is the interruption (``posegraph.cli.signals``); any other exception is a bug
    and keeps its traceback.
    """
    from ..io.atomic import OutputError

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
        except (InputError, UsageError, OutputError) as exc:
            signals.checkpoint()
            tail = "; nothing written" if isinstance(exc, OutputError) and exc.intact else ""
            print(f"posegraph {args.command}: error: {exc}{tail}", file=sys.stderr)
            return EXIT_USAGE


@contextlib.contextmanager
def usage_errors(flags: str | Mapping[str, str], source: str | None = None) -> Iterator[None]:
    """A library call's ValueError (a bad parameter) as a UsageError that names the flag.

    ``flags``: the flag the call depends on (put in front of the message), or a map from the library's
    parameter names to flags (a message starting with a parameter's name starts with its flag instead;
    the library's messages name the parameter first; another parameter named with its value, ``name
    'value'``, is named by its flag too).  ``source``: the input the call works on, put in
    front of a message that names neither a flag nor a file.
    """
    try:
        yield
    except ValueError as exc:
        text = " ".join(str(exc).split())
        if isinstance(flags, str):
            raise UsageError(f"{flags}: {text}") from None
        name, sep, rest = text.partition(" ")
        for other, flag in flags.items():  # another parameter named with its value: by its flag too
            rest = re.sub(rf"(?<![\w-]){re.escape(other)}(?= ')", flag, rest)
        if sep and name in flags:
            text = f"{flags[name]} {rest}"
        else:
            text = f"{name}{sep}{rest}"
            if source and not text.startswith(source):
                text = f"{source}: {text}"
        raise UsageError(text) from None


def flag_names(*names: str) -> dict[str, str]:
    """{parameter: --parameter} with '_' as '-': for options named as their flags."""
    return {name: "--" + name.replace("_", "-") for name in names}


# ------------------------------------------------------------------ files ---


_KINDS = ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"))


def _input_problem(path: str) -> str | None:
    """Why an existing input path is no file to read ("is a directory", "not a regular file"), or None."""
    if path == "-":
        return None
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None  # missing (or a dataset name): the reader says so
    if stat.S_ISDIR(mode):
        return "is a directory"
    if not stat.S_ISREG(mode):
        kind = next((name for test, name in _KINDS if test(mode)), "a special file")
        return f"not a regular file ({kind}); give a file, or - for standard input"
    return None


def _identity(path: str) -> tuple:
    """What makes two paths one file: device and inode when it exists (symbolic and hard links alike),
    else the path with every link resolved; '-' is standard input (the file behind it, if any)."""
    try:
        st = os.fstat(0) if path == "-" else os.stat(path)
    except OSError:
        return ("stdin",) if path == "-" else ("path", os.path.realpath(path))
    return ("inode", st.st_dev, st.st_ino)


def _input_name(flag: str, shown: str) -> str:
    name = "(standard input)" if shown == "-" else shown
    return f"{flag} {name}" if flag else name


def _check_outputs(outputs: list[tuple[str, str]], force: bool) -> None:
    from ..io.atomic import READ_ONLY, target_problem

    for flag, path in outputs:
        if path == "-":
            raise UsageError(f"{flag} -: standard output is not supported; give a file name (./- for a file named -)")
        reason = target_problem(path, force)
        if reason == READ_ONLY:
            reason += " (--force replaces it)"
        if reason:
            raise UsageError(f"{flag} {path}: {reason}")


def check_files(
    args: argparse.Namespace,
    inputs: Sequence[tuple[str, str | None, str | None]],
    outputs: Sequence[tuple[str, str | None]],
) -> None:
    """Before any work, refuse (exit 2): an input that is a directory or not a regular file; an output
    that cannot be written (``posegraph.io.atomic.target_problem``: a directory, a FIFO or a device, a
    missing directory; a read-only file unless --force); an output naming an input or another output (one
    file by device and inode, or by resolved path); standard input twice.

    ``inputs``: (flag or "", the path as given, the file it reads: the given path, a bundled dataset's
    file, or None if there is none); ``outputs``: (flag, path or None).
    """
    ins = [(flag, shown, real) for flag, shown, real in inputs if shown]
    outs = [(flag, path) for flag, path in outputs if path]
    for _, shown, real in ins:
        reason = _input_problem(real or shown)
        if reason:
            raise InputError(shown, None, reason)
    stdin = [flag or "INPUT" for flag, shown, _ in ins if shown == "-"]
    if len(stdin) > 1:
        raise UsageError(f"{stdin[0]} - and {stdin[1]} -: both read standard input; give files")
    _check_outputs(outs, getattr(args, "force", False))
    seen = {_identity(real): _input_name(flag, shown) for flag, shown, real in ins if real}
    inputs_seen = set(seen)
    for flag, path in outs:
        key = _identity(path)
        if key in inputs_seen:
            raise UsageError(f"{flag} {path}: is the input {seen[key]}; an output never replaces an input")
        if key in seen:
            raise UsageError(f"{flag} {path}: the same file as {seen[key]}; give each output a file of its own")
        seen[key] = f"{flag} {path}"


def outputs(args: argparse.Namespace, *named: tuple[str, str | None]) -> OutputSet:
    """The outputs of a command, (flag, path or None) pairs, written all or none: a signal or an error
    before the last rename leaves every target as it was (``posegraph.io.atomic.OutputSet``)."""
    from ..io.atomic import OutputSet

    return OutputSet(
        [path for _, path in named],
        [f"{flag} {path}" for flag, path in named],
        force=getattr(args, "force", False),
        before_commit=signals.checkpoint,
        after_commit=signals.committed,
    )


def show_outputs(args: argparse.Namespace, *outputs: tuple[str, str | None]) -> None:
    """'written: PATH' lines for the outputs given: (label, path or None) pairs."""
    for label, path in outputs:
        if path:
            say(args, f"{label}: {path}")
