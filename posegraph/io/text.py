"""Reading text input: from a path, bytes or a string; gzip; UTF-8; line ends; one-line errors.

Shared by the g2o and trajectory readers: every failure is an ``InputError``
naming the file (and the line, for bad bytes), and line ends of every kind
(LF, CRLF, CR) and a BOM are accepted.
"""

from __future__ import annotations

import gzip
import os
import re
import zlib
from pathlib import Path

from ..errors import InputError

__all__ = ["Source", "load_text", "split_lines"]

Source = str | os.PathLike | bytes | bytearray
_CR_END = re.compile(r"\r+(?:\n|\Z)")


def load_text(source: Source, name: str | None = None, kind: str = "file") -> tuple[str, str]:
    """(text, label) of a path or of content given as bytes or as a str with a newline.

    ``kind`` names what the file should be ("g2o file", "trajectory file") in messages.
    """
    if isinstance(source, (bytes, bytearray)):
        data, label = bytes(source), name or "<bytes>"
    elif isinstance(source, str) and ("\n" in source or "\r" in source):
        return source, name or "<string>"
    else:
        path = os.fspath(source)
        label = name or str(path)
        try:
            data = Path(path).read_bytes()
        except FileNotFoundError:
            raise InputError(label, None, "no such file") from None
        except IsADirectoryError:
            raise InputError(label, None, f"is a directory, not a {kind}") from None
        except PermissionError:
            raise InputError(label, None, "permission denied") from None
        except OSError as exc:
            raise InputError(label, None, f"cannot read: {exc.strerror or exc}") from None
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
