"""Atomic file output: temporary files beside the targets, renamed over them, all or none.

- A temporary file is named ``.NAME.XXXXXXXX.tmp`` in the target's directory, registered before it is
  created (``O_CREAT | O_EXCL``, mode 0600) and removed on every way out: an error, Ctrl-C or SIGTERM
  leaves the old file (or none) and no partial or temporary one.
- ``OutputSet`` writes several outputs as one: every target is checked again before the first rename,
  a target about to be replaced is kept aside (a hard link, else a copy) until the last rename is done,
  and a rename that still fails puts back the ones done; ``OutputError`` says which target and why.
- While temporary files are created, renamed or removed, SIGINT and SIGTERM are held back
  (``signals_deferred``) and delivered when that step is over, so a signal never lands half-way.
- Only regular files are replaced: a directory, a FIFO or a device as a target is refused.  A path that
  is a symbolic link is resolved first, so the link's target is replaced, not the link.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import shutil
import signal
import stat
import threading
from collections.abc import Callable, Iterator, Sequence

__all__ = [
    "OutputError",
    "OutputSet",
    "READ_ONLY",
    "atomic_path",
    "atomic_outputs",
    "write_bytes",
    "json_bytes",
    "write_json",
    "target_problem",
    "check_writable",
    "describe_os_error",
    "signals_deferred",
    "remove_leftovers",
]

READ_ONLY = "is read-only"  # the reason target_problem gives for a file we may not write (unless forced)
_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM") if hasattr(signal, name))
_LIVE: set[str] = set()  # temporary files of this process not yet renamed into place or removed
_DEFERRING = [False]  # inside signals_deferred (one level: nested blocks join the outer one)
_KINDS = ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"))


class OutputError(OSError):
    """An output that cannot be written or put in place: ``name`` (what to call it), ``reason``;
    ``intact``: every target still holds what it held before (nothing was written)."""

    def __init__(self, name: str, reason: str, *, code: int | None = None, intact: bool = True) -> None:
        super().__init__(code or 0, reason)
        self.name, self.reason, self.intact = str(name), " ".join(str(reason).split()), intact

    def __str__(self) -> str:
        return f"{self.name}: {self.reason}"

    def __reduce__(self):
        return (type(self), (self.name, self.reason), {"intact": self.intact})


def describe_os_error(exc: OSError) -> str:
    """A short reason for a failed write: 'no space left writing it', 'permission denied', ..."""
    if exc.errno in (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)):
        return "no space left writing it"
    if exc.errno == errno.EROFS:
        return "read-only file system"
    if exc.errno == errno.EPERM:
        return "operation not permitted (an immutable or append-only file? see lsattr)"
    if exc.errno == errno.EACCES:
        return "permission denied"
    return exc.strerror or str(exc) or type(exc).__name__


# ------------------------------------------------------------------ signals ---


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back inside the block; deliver them (to the handlers of before) after it.

    A signal whose handler is SIG_IGN stays ignored.  Only the main thread runs Python signal handlers, so
    elsewhere (and inside an outer such block) this does nothing.
    """
    if _DEFERRING[0] or threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    saved: dict[int, object] = {}

    def hold(signum: int, frame: object) -> None:
        held.append(signum)

    _DEFERRING[0] = True
    try:
        for s in _SIGNALS:
            before = signal.getsignal(s)
            if before is None or before == signal.SIG_IGN:
                continue
            signal.signal(s, hold)  # a signal pending from before runs its old handler first (which may raise)
            saved[s] = before
        yield
    finally:
        error = _restore_handlers(saved)
        _DEFERRING[0] = False
        for s in dict.fromkeys(held):
            signal.raise_signal(s)  # the handler of before acts now: raises, records, or ends the process
        if error is not None:
            raise error


def _restore_handlers(saved: dict[int, object]) -> BaseException | None:
    """Put the saved handlers back; the first exception a pending signal's handler raised meanwhile."""
    error = None
    for s, before in saved.items():
        while True:
            try:
                signal.signal(s, before)
                break
            except BaseException as exc:  # a handler already restored ran for a pending signal: retry
                error = error or exc
    return error


# ---------------------------------------------------------- temporary files ---


def _reserve(target: str, suffix: str, make: Callable[[str], None]) -> str:
    """A new file ``.NAME.XXXXXXXX<suffix>`` beside ``target``, made by ``make(path)`` (which must fail with
    FileExistsError, having made nothing, if the path exists); registered before it exists, and removed
    again if a signal held back meanwhile stops the caller from getting its name."""
    directory, base = os.path.split(target)
    made = None
    try:
        with signals_deferred():
            for _ in range(100):
                path = os.path.join(directory, f".{base}.{os.urandom(4).hex()}{suffix}")
                _LIVE.add(path)
                try:
                    make(path)
                except FileExistsError:  # someone else's file: not ours to remove
                    _LIVE.discard(path)
                    continue
                except BaseException:
                    _discard(path)
                    raise
                made = path
                break
    except BaseException:
        if made is not None:
            _discard(made)
        raise
    if made is None:
        raise FileExistsError(errno.EEXIST, "no free temporary file name", target)
    return made


def _create_empty(path: str) -> None:
    """Create an empty file of mode 0600 at ``path``; FileExistsError if anything is there."""
    os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o600))


def _new_temp(target: str) -> str:
    """A new, empty, registered temporary file beside ``target``."""
    return _reserve(target, ".tmp", _create_empty)


def _discard(path: str) -> None:
    """Remove a temporary file of ours (if it is still there) and forget it; nothing if it is not ours."""
    if path not in _LIVE:
        return
    with signals_deferred():
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
        _LIVE.discard(path)


def remove_leftovers() -> list[str]:
    """Remove every temporary file this process made and still holds (a last resort on the way out)."""
    left = sorted(_LIVE)
    for path in left:
        with contextlib.suppress(OSError):
            _discard(path)
    return left


def _write_all(fd: int, data: bytes) -> None:
    """Every byte of ``data`` to ``fd`` (os.write may write fewer)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _fill(path: str, data: bytes) -> None:
    """Write ``data`` into the (temporary) file ``path``, replacing its content."""
    fd = os.open(path, os.O_WRONLY | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0))
    try:
        _write_all(fd, data)
    finally:
        os.close(fd)


def _default_mode() -> int:
    """The permissions a new file gets here: 0666 less the umask."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def _settle(tmp: str, target: str) -> None:
    """Flush the temporary file to disk and give it the target's permissions (or the umask's)."""
    fd = os.open(tmp, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = _default_mode()
    os.chmod(tmp, mode)


# ---------------------------------------------------------------- targets ---


def _kind(mode: int) -> str:
    """What a file that is not a regular one is ("a FIFO", ...)."""
    return next((name for test, name in _KINDS if test(mode)), "a special file")


def _not_regular(real: str) -> str | None:
    """Why the existing file at ``real`` may not be replaced by a regular one, or None."""
    try:
        mode = os.stat(real).st_mode
    except FileNotFoundError:
        return None
    except OSError as exc:
        return describe_os_error(exc)
    if stat.S_ISDIR(mode):
        return "is a directory"
    if not stat.S_ISREG(mode):
        return f"not a regular file ({_kind(mode)}); only regular files are replaced"
    return None


def target_problem(path: str | os.PathLike, force: bool = False, probe: bool = True) -> str | None:
    """None if ``path`` can be written (created, or a regular file replaced), else the reason.

    Refused: a directory, anything else that is not a regular file, a read-only file (``READ_ONLY``;
    not with ``force``), a missing directory, and (``probe``) a directory we cannot create a file in.
    """
    real = os.path.realpath(os.fspath(path))
    problem = _not_regular(real)
    if problem is not None:
        return problem
    if not force and os.path.exists(real) and (not os.access(real, os.W_OK) or not os.stat(real).st_mode & 0o222):
        return READ_ONLY
    directory = os.path.dirname(real)
    if not os.path.isdir(directory):
        return f"directory {directory} does not exist"
    if probe:
        try:
            with signals_deferred():
                _discard(_new_temp(real))
        except OSError as exc:
            return f"cannot write in {directory}: {describe_os_error(exc)}"
    return None


def check_writable(path: str | os.PathLike) -> str | None:
    """None if a file can be written at ``path`` (a read-only one is replaced), else the reason."""
    return target_problem(path, force=True)


# ------------------------------------------------------------- one output ---


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[str]:
    """A temporary path beside ``path``; renamed over ``path`` if the block succeeds, removed if not.

    For one file written by the library: OSErrors pass through as they are, a target that is not a
    regular file is refused (OutputError), a read-only one is replaced (its permissions kept).
    """
    target = os.path.realpath(os.fspath(path))
    made: list[str] = []
    try:
        with signals_deferred():
            made.append(_new_temp(target))  # the name is held before a signal can act
        tmp = made[0]
        yield tmp
        _settle(tmp, target)
        with signals_deferred():
            problem = _not_regular(target)
            if problem:
                raise OutputError(os.fspath(path), problem)
            os.replace(tmp, target)
            _LIVE.discard(tmp)
    finally:
        for tmp in made:
            _discard(tmp)


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        _fill(tmp, data)


def json_bytes(obj) -> bytes:
    """Indented JSON, floats at full precision; NaN and infinities become null (JSON has none)."""
    import json  # only reports are JSON: a run without one never loads it

    def clean(x):
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        return x

    return (json.dumps(clean(obj), indent=2, allow_nan=False) + "\n").encode("utf-8")


def write_json(path: str | os.PathLike, obj) -> None:
    """Write ``obj`` as JSON (see ``json_bytes``) atomically."""
    write_bytes(path, json_bytes(obj))


# -------------------------------------------------------- several outputs ---


class OutputSet:
    """Several outputs written as one: all renamed into place when the ``with`` block succeeds, none if not.

    ``paths``: the targets (None: not asked for); ``names``: how messages call them (default the paths);
    ``force``: replace read-only files too; ``before_commit``: called (signals held back) just before the
    first rename, may raise to call it off; ``after_commit``: called right after the last.  ``temps`` are
    the temporary paths (None for None) to write into, best through ``write`` or ``writing``.
    Raises OutputError (nothing replaced) when a target cannot be written or put in place.
    """

    def __init__(
        self,
        paths: Sequence[str | os.PathLike | None],
        names: Sequence[str] | None = None,
        *,
        force: bool = False,
        before_commit: Callable[[], None] | None = None,
        after_commit: Callable[[], None] | None = None,
    ) -> None:
        self.targets = [None if p is None else os.path.realpath(os.fspath(p)) for p in paths]
        given = [None if p is None else os.fspath(p) for p in paths]
        self.names = list(names) if names is not None else given
        self.force, self.before_commit, self.after_commit = force, before_commit, after_commit
        self.temps: list[str | None] = [None] * len(self.targets)
        self.committed = False
        real = [t for t in self.targets if t is not None]
        if len(set(real)) < len(real):
            raise ValueError("two outputs name the same file")

    def __enter__(self) -> OutputSet:
        try:
            with signals_deferred():  # every name is held before a signal can act
                for k, target in enumerate(self.targets):
                    if target is not None:
                        self.temps[k] = self._temp(k, target)
        except BaseException:
            self._clean()
            raise
        return self

    def __exit__(self, kind, exc, tb) -> None:
        try:
            if kind is None:
                self._commit()
        finally:
            self._clean()

    def _temp(self, k: int, target: str) -> str:
        try:
            return _new_temp(target)
        except OSError as exc:
            raise OutputError(self.names[k], f"cannot create a file beside it: {describe_os_error(exc)}") from exc

    def _clean(self) -> None:
        for tmp in self.temps:
            if tmp is not None:
                _discard(tmp)

    def index(self, which: int | str) -> int:
        """The position of an output, given as a position or as its path or name."""
        if isinstance(which, int):
            return which
        for k, (name, target) in enumerate(zip(self.names, self.targets)):
            if which in (name, target) or (target is not None and os.path.realpath(which) == target):
                return k
        raise KeyError(which)

    @contextlib.contextmanager
    def writing(self, which: int | str) -> Iterator[str]:
        """The temporary path of an output to write into; an OSError inside becomes an OutputError naming it."""
        k = self.index(which)
        tmp = self.temps[k]
        if tmp is None:
            raise ValueError(f"output {which!r} was not asked for")
        try:
            yield tmp
        except OSError as exc:
            if isinstance(exc, OutputError):
                raise
            raise OutputError(self.names[k], describe_os_error(exc), code=exc.errno) from exc

    def write(self, which: int | str, data: bytes) -> None:
        """Write the bytes of an output (into its temporary file)."""
        with self.writing(which) as tmp:
            _fill(tmp, data)

    def _commit(self) -> None:
        """Flush the temporary files; then, signals held back: check every target, rename every temporary
        file over its target (the old ones kept aside until the last is done), undo them all on failure."""
        jobs = [(k, t) for k, t in enumerate(self.targets) if t is not None]
        for k, target in jobs:
            with self.writing(k) as tmp:
                _settle(tmp, target)
        with signals_deferred():
            if self.before_commit is not None:
                self.before_commit()
            for k, target in jobs:
                problem = target_problem(target, self.force, probe=False)
                if problem is not None:
                    raise OutputError(self.names[k], problem)
            self._rename_all(jobs)
            self.committed = True
            if self.after_commit is not None:
                self.after_commit()

    def _rename_all(self, jobs: list[tuple[int, str]]) -> None:
        done: list[tuple[str, str | None]] = []  # (target, its old content aside, or None if it was new)
        backups: list[str] = []
        k = jobs[0][0] if jobs else 0
        try:
            for k, target in jobs:
                backup = _keep_aside(target)
                if backup is not None:
                    backups.append(backup)
                os.replace(self.temps[k], target)
                _LIVE.discard(self.temps[k])
                done.append((target, backup))
        except BaseException as exc:
            kept = _roll_back(done)
            if not isinstance(exc, OSError):
                raise
            reason = f"cannot be replaced: {describe_os_error(exc)}"
            if kept:
                reason += "; could not put back " + ", ".join(f"{t} (its old content is in {b})" for t, b in kept)
            raise OutputError(self.names[k], reason, code=exc.errno, intact=not kept) from exc
        finally:
            for backup in backups:
                _discard(backup)


def _keep_aside(target: str) -> str | None:
    """A second name for the file at ``target`` (a hard link, else a copy), or None if there is none."""
    if not os.path.lexists(target):
        return None

    def make(path: str) -> None:
        try:
            os.link(target, path)
        except FileExistsError:
            raise
        except OSError:  # no hard links here (or not allowed): a copy, which must not exist yet either
            _create_empty(path)
            shutil.copy2(target, path)

    return _reserve(target, ".old", make)


def _roll_back(done: list[tuple[str, str | None]]) -> list[tuple[str, str]]:
    """Undo renames (newest first): the old file back, or the new one removed.  (target, backup) of those
    that could not be put back: their backups are left on disk."""
    kept = []
    for target, backup in reversed(done):
        try:
            if backup is None:
                os.unlink(target)
            else:
                os.replace(backup, target)
                _LIVE.discard(backup)
        except OSError:
            if backup is not None:
                _LIVE.discard(backup)
                kept.append((target, backup))
    return kept


@contextlib.contextmanager
def atomic_outputs(*paths: str | os.PathLike | None, force: bool = False) -> Iterator[list[str | None]]:
    """Temporary paths for several outputs (None passes through); all are renamed into place together
    when the block succeeds, none if it fails (see ``OutputSet``)."""
    with OutputSet(paths, force=force) as out:
        yield list(out.temps)
