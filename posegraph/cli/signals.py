"""SIGINT and SIGTERM on the command line: one line, exit 130 / 143, nothing left on disk.

``posegraph.cli.main`` calls ``install`` first (this module imports ``signal`` and ``sys`` only, so that
the handlers are in place before numpy or GTSAM start loading).  The handler records the signal and
raises ``Interrupted`` (a ``KeyboardInterrupt``, so the optimisers' own Ctrl-C handling applies to
SIGTERM too) once; later signals are recorded only, so that clean-up code runs to its end.  Code in
normal flow calls ``checkpoint`` (progress lines, just before outputs are committed), which raises
again if a signal came, so an interruption swallowed somewhere (a finaliser, an import that turns it
into ``ImportError: initialization failed``) still stops the run before anything is written.

``ending`` turns the exception a run ended with into its exit code: any exception after a signal is the
interruption (130 for SIGINT, 143 for SIGTERM, "interrupted; nothing written"), unless the outputs were
already committed: then they are complete and the exit code is 0 ("interrupted after the outputs were
written; they are complete").  A signal ignored by whoever started the process (SIG_IGN, as ``nohup`` or
a background job of a script leaves SIGINT) stays ignored.
"""

from __future__ import annotations

import signal
import sys

__all__ = [
    "SIGNALS",
    "Interrupted",
    "install",
    "received",
    "checkpoint",
    "committed",
    "committed_outputs",
    "finish",
    "ending",
    "leave",
]

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """The run was interrupted by signal ``signum``."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class _State:
    """What the handler saw and may do (one run at a time)."""

    def __init__(self) -> None:
        self.received: list[int] = []  # signal numbers, in order of arrival
        self.armed = False  # the handler raises (once: it disarms itself)
        self.committed = False  # the outputs were renamed into place
        self.saved: dict[int, object] = {}  # the handlers before install
        self.unraisable = None


_state = _State()


def _handle(signum: int, frame: object) -> None:
    _state.received.append(signum)
    if _state.armed:
        _state.armed = False
        raise Interrupted(signum)


def _unraisable(info) -> None:
    """No traceback for an exception Python cannot propagate (a finaliser) once a signal has come: the
    Interrupted itself, or the fallout of an object left half made by it; the next signal raises again."""
    if _state.received:
        _state.armed = _state.armed or isinstance(info.exc_value, KeyboardInterrupt)
        return
    (_state.unraisable or sys.__unraisablehook__)(info)


def install() -> None:
    """Handle SIGINT and SIGTERM from now on (main thread only; an inherited SIG_IGN is kept)."""
    _state.received.clear()
    _state.committed = False
    _state.saved.clear()
    _state.armed = True
    for s in SIGNALS:
        before = signal.getsignal(s)
        if before == signal.SIG_IGN:
            continue
        _state.saved[s] = before
        try:
            signal.signal(s, _handle)
        except ValueError:  # not the main thread: Python runs no signal handlers here anyway
            _state.saved.pop(s)
            _state.armed = False
            return
    if sys.unraisablehook is not _unraisable:
        _state.unraisable = sys.unraisablehook
        sys.unraisablehook = _unraisable


def received() -> int | None:
    """The first signal that arrived, or None."""
    return _state.received[0] if _state.received else None


def checkpoint() -> None:
    """Raise Interrupted if a signal has arrived (for code in normal flow)."""
    if _state.received:
        _state.armed = False
        raise Interrupted(_state.received[0])


def committed() -> None:
    """Note that the outputs are in place (called as the last step of the commit)."""
    _state.committed = True


def committed_outputs() -> bool:
    """Whether the outputs of this run are in place."""
    return _state.committed


def finish(restore: bool) -> None:
    """Stop raising (signals are recorded only); with ``restore`` put the handlers of before back."""
    _state.armed = False
    if not restore:
        return
    for s, before in _state.saved.items():
        if before is not None:
            signal.signal(s, before)
    _state.saved.clear()
    if sys.unraisablehook is _unraisable:
        sys.unraisablehook = _state.unraisable or sys.__unraisablehook__


def leave(code: int) -> int:
    """The end of the process's entry point: from now on SIGINT and SIGTERM are ignored (the run is over;
    its exit code stands), and after an interruption the process ends at once (``os._exit``, streams
    flushed), without running the finalisers of modules a signal may have left half imported."""
    for s in _state.saved:
        signal.signal(s, signal.SIG_IGN)
    if _state.received:
        import os

        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:  # a closed or broken stream: nothing more can be said on it
                pass
        os._exit(code)
    return code


def ending(exc: BaseException, command: str | None) -> int | None:
    """The exit code of a run that ended with ``exc`` if that is an interruption (after printing its one
    line), else None (the caller re-raises: a real error keeps its traceback)."""
    signum = received()
    if signum is None and not isinstance(exc, KeyboardInterrupt):
        return None
    prog = f"posegraph {command}" if command else "posegraph"
    if _state.committed:
        print(f"{prog}: interrupted after the outputs were written; they are complete", file=sys.stderr)
        return 0
    how = "" if signum in (None, signal.SIGINT) else f" by {signal.Signals(signum).name}"
    print(f"{prog}: interrupted{how}; nothing written", file=sys.stderr)
    return 128 + (signum or signal.SIGINT)
