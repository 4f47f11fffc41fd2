"""Reading text input: from a path, standard input, bytes or a string; gzip; UTF-8; line ends; one-line errors.

Shared by the g2o and trajectory readers: every failure is an ``InputError``
naming the file (and the line, for bad bytes), and line ends of every kind
(LF, CRLF, CR) and a BOM are accepted.  A path is checked with ``os.stat``
before it is opened: a directory is refused as "is a directory", anything
else that is not a regular file (``/dev/null``, a FIFO, a socket, a device)
as "not a regular file", so that a reader never blocks on a FIFO.  The str
``"-"`` reads standard input (``sys.stdin.buffer``, labelled ``<stdin>``); a
file named ``-`` is read as ``./-`` (or as a ``Path``).
"""

from __future__ import annotations

import gzip
import os
import re
import stat
import sys
import zlib

import numpy as np

from ..errors import InputError

__all__ = ["Source", "STDIN", "load_text", "split_lines", "line_starts"]

Source = str | os.PathLike | bytes | bytearray
STDIN = "-"  # the name that reads standard input
_CR_END = re.compile(r"\r+(?:\n|\Z)")
_KINDS = ((stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a character device"), (stat.S_ISSOCK, "a socket"))


def load_text(source: Source, name: str | None = None, kind: str = "file") -> tuple[str, str]:
    """(text, label) of a path or of content given as bytes or as a str with a newline.

    ``kind`` names what the file should be ("g2o file", "trajectory file") in messages.
    """
    if isinstance(source, (bytes, bytearray)):
        data, label = bytes(source), name or "<bytes>"
    elif isinstance(source, str) and ("\n" in source or "\r" in source):
        return source, name or "<string>"
    elif isinstance(source, str) and source == STDIN:
        label = name or "<stdin>"
        try:
            data = sys.stdin.buffer.read()
        except (AttributeError, OSError, ValueError) as exc:  # no stdin, or a closed one
            raise InputError(label, None, f"cannot read standard input: {exc}") from None
    else:
        path = os.fspath(source)
        label = name or str(path)
        data = _read_regular_file(path, label, kind)
    if data[:2] == b"\x1f\x8b":
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as exc:
            raise InputError(label, None, f"corrupt gzip data ({exc})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputError(label, line, f"not UTF-8 text (byte 0x{data[exc.start]:02x}); not a {kind}?") from None
    return text, label


def _refuse_unless_regular(mode: int, label: str, kind: str) -> None:
    if stat.S_ISDIR(mode):
        raise InputError(label, None, f"is a directory, not a {kind}")
    if not stat.S_ISREG(mode):
        what = next((name for test, name in _KINDS if test(mode)), "a special file")
        raise InputError(label, None, f"not a regular file ({what}), not a {kind}")


def _read_regular_file(path: str | bytes, label: str, kind: str) -> bytes:
    """The bytes of a regular file; InputError for anything else (checked before opening, and again after)."""
    try:
        _refuse_unless_regular(os.stat(path).st_mode, label, kind)
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
        with os.fdopen(fd, "rb") as handle:
            _refuse_unless_regular(os.fstat(handle.fileno()).st_mode, label, kind)  # replaced meanwhile?
            return handle.read()
    except FileNotFoundError:
        raise InputError(label, None, "no such file") from None
    except IsADirectoryError:
        raise InputError(label, None, f"is a directory, not a {kind}") from None
    except PermissionError:
        raise InputError(label, None, "permission denied") from None
    except OSError as exc:
        raise InputError(label, None, f"cannot read: {exc.strerror or exc}") from None


def split_lines(text: str) -> tuple[list[str], list[str]]:
    """(lines as written, without line ends; a copy prepared for parsing: blanks for tabs etc.)."""
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\r" in text:
        if "\n" not in text:
            text = text.replace("\r", "\n")  # classic Mac line ends
        else:
            text = _CR_END.sub("\n", text)  # CRLF, and any CRs before a line end
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    ptext = text
    for ch in ("\t", "\r", "\v", "\f"):
        if ch in ptext:
            ptext = ptext.replace(ch, " ")
    return lines, (list(lines) if ptext is text else ptext.split("\n")[: len(lines)])


def line_starts(text: str, lines: list[str]) -> np.ndarray:
    """(L+1,) offsets into ``text`` of the L ``lines`` that ``split_lines(text)`` gave (as written).

    Line k as read, its line end included, is ``text[s[k]:s[k+1]]``; ``text[:s[0]]`` is the
    byte-order mark, if any, and ``s[L] == len(text)``.  The lines of a file with CRs are measured
    in ``text`` itself (their ends may be CRLF, CR, or CRs before an LF).
    """
    count = len(lines)
    bom = 1 if text.startswith("\ufeff") else 0
    # without CRs, split_lines' own lines are the text split at LF (the BOM already off line 0)
    parts = text[bom:].split("\n" if "\n" in text else "\r") if "\r" in text else lines
    lengths = np.fromiter(map(len, parts), dtype=np.int64, count=count) + 1
    starts = np.empty(count + 1, dtype=np.int64)
    starts[0] = bom
    np.cumsum(lengths, out=starts[1:])
    starts[1:] += bom
    starts[-1] = min(int(starts[-1]), len(text))
    return starts
