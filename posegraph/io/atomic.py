"""Atomic file output: write to a temporary file beside the target, then rename over it.

A crash, an error or Ctrl-C while writing leaves the old file (or none) and no
partial one; the temporary file is removed.  A path that is a symbolic link
is resolved first, so the link's target is replaced, not the link.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator

__all__ = ["atomic_path", "write_bytes", "json_bytes", "write_json", "atomic_outputs", "check_writable"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[str]:
    """A temporary path in the target's directory; renamed over ``path`` if the block succeeds."""
    path = os.path.realpath(os.fspath(path))
    directory = os.path.dirname(path)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    os.close(fd)
    try:
        yield tmp
        with open(tmp, "rb+") as handle:
            os.fsync(handle.fileno())
        try:
            mode = os.stat(path).st_mode & 0o777
        except FileNotFoundError:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(data)


def json_bytes(obj) -> bytes:
    """Indented JSON, floats at full precision; NaN and infinities become null (JSON has none)."""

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


@contextlib.contextmanager
def atomic_outputs(*paths: str | os.PathLike | None) -> Iterator[list[str | None]]:
    """Temporary paths for several outputs (None passes through); all are renamed into place
    together when the block succeeds, none if it fails, so no output is ever half made."""
    with contextlib.ExitStack() as stack:
        yield [None if p is None else stack.enter_context(atomic_path(p)) for p in paths]


def check_writable(path: str | os.PathLike) -> str | None:
    """None if a file can be created at ``path``, else the reason (for a message before long work)."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path)) or "."
    if os.path.isdir(path):
        return "is a directory"
    if not os.path.isdir(directory):
        return f"directory {directory} does not exist"
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".probe", dir=directory)
    except OSError as exc:
        return f"cannot write in {directory}: {exc.strerror or exc}"
    os.close(fd)
    os.unlink(tmp)
    return None
