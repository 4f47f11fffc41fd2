"""The ``posegraph`` command line: one entry point, a subcommand per job.

Exit codes: 0 success; 1 the optimisation failed or did not reduce the cost (or an identity of the sheet
failed), nothing written; 2 bad usage, bad input or an output that cannot be written (one line on
stderr: file, line, reason; no traceback), nothing written; 130 interrupted by SIGINT (Ctrl-C), 143 by
SIGTERM, nothing written (see ``posegraph.cli.signals``).

Startup stays light: this module imports ``signals`` only, and ``main`` installs the signal handlers
before anything else loads; the parser and the command table are in ``posegraph.cli.app``.  A
command's flags take their choices from the library (backends, formats, charts, ...), so they are added
only for the command being run; its heavy modules load then, and in its ``run``.
"""

from __future__ import annotations

import sys

from . import signals

__all__ = ["COMMANDS", "build_parser", "main"]


def _command(argv: list[str]) -> str | None:
    """The command named in argv: its first word that is not an option (the top level's take no value)."""
    return next((a for a in argv if a != "--" and not a.startswith("-")), None)


def main(argv: list[str] | None = None) -> int:
    """Run ``posegraph`` with ``argv``; the exit code.

    Without ``argv`` this is the process's entry point: it reads ``sys.argv``, and once the run is over
    SIGINT and SIGTERM are ignored to the end of the process (see ``signals.leave``); with ``argv`` (a
    call from Python) the handlers of before are put back on return.
    """
    try:
        try:
            signals.install()  # first: a signal from here on gives one line and exit 130 / 143
            if argv is None:
                _one_blas_thread()
            from .app import run

            args = list(sys.argv[1:] if argv is None else argv)
            code = run(args, _command(args))
        finally:
            signals.finish(restore=False)  # from here on a signal is recorded only (or has disarmed it)
    except BaseException as exc:
        code = signals.ending(exc, _command(list(sys.argv[1:] if argv is None else argv)))
        if code is None and isinstance(exc, BrokenPipeError):
            code = _reader_gone(owner=argv is None)
        if code is None:
            raise
    finally:
        _clean_up(restore=argv is not None)
    return signals.leave(code) if argv is None else code


def _one_blas_thread() -> None:
    """BLAS on one thread in this process unless the environment says otherwise (before numpy loads):
    posegraph's numpy work is batches of small matrices, where a pool of BLAS threads only spins
    (``optimize sphere2500``: 14% more CPU time with two threads, and no faster)."""
    import os

    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")


def _reader_gone(owner: bool) -> int:
    """stdout's reader went away (``posegraph datasets | head -1``): no traceback; exit 0 if the outputs are
    in place (the summary comes after them), else 141 (128 + SIGPIPE, as a shell shows it).  ``owner``: the
    process is ours, so its standard streams may be pointed at /dev/null for the flush at exit."""
    import os

    if not owner:
        return 0 if signals.committed_outputs() else 141
    with open(os.devnull, "w") as devnull:
        for stream in (sys.stdout, sys.stderr):
            try:
                os.dup2(devnull.fileno(), stream.fileno())  # so that the flush at exit does not fail again
            except (OSError, ValueError):
                pass
    return 0 if signals.committed_outputs() else 141


def _clean_up(restore: bool) -> None:
    """Remove any temporary file still held (a last resort); the signal handlers of before, if asked."""
    atomic = sys.modules.get("posegraph.io.atomic")
    if atomic is not None:
        atomic.remove_leftovers()
    signals.finish(restore)


def __getattr__(name: str):
    if name in ("COMMANDS", "build_parser"):
        from . import app

        return getattr(app, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
