"""Pose covariances to and from files: ``.npz`` (numpy) or ``.json``, written atomically.

Both hold the same three things:

- ``ids``: (n,) int64, the vertex ids as in the graph's file;
- ``cov``: (n, k, k) float64, each pose's marginal covariance (k = 6 in 3D, 3 in 2D);
- ``chart``: the chart they are in (``barfoot``, ``gtsam``, ``sophus``, ``left-rot``: see
  ``posegraph.conventions`` and docs/covariances.md).

``.npz``: arrays ``ids``, ``cov`` and a 0-d string array ``chart`` (``np.load(path)["chart"].item()``;
no pickles).  ``.json``: ``{"chart": ..., "ids": [...], "cov": [...]}``, one pose's matrix per line,
every number at full precision (``repr``, reads back bit for bit).
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from posegraph.errors import InputError

from .atomic import write_bytes
from .text import _read_regular_file, load_text

__all__ = [
    "COVARIANCE_FORMATS",
    "Covariances",
    "covariance_format",
    "encode_covariances",
    "write_covariances",
    "read_covariances",
]

COVARIANCE_FORMATS = {".npz": "npz", ".json": "json"}
"""File name ending -> format."""


class Covariances(NamedTuple):
    """What a covariance file holds: ids (n,), cov (n, k, k) and the chart's name."""

    ids: np.ndarray
    cov: np.ndarray
    chart: str


def covariance_format(path: str | os.PathLike) -> str:
    """'npz' or 'json' from the file name's ending; ValueError for any other."""
    suffix = Path(path).suffix.lower()
    if suffix not in COVARIANCE_FORMATS:
        raise ValueError(f"covariances file {os.fspath(path)!r} must end in {' or '.join(COVARIANCE_FORMATS)}")
    return COVARIANCE_FORMATS[suffix]


def _checked(ids: ArrayLike, cov: ArrayLike, chart: str) -> tuple[np.ndarray, np.ndarray]:
    ids, cov = np.asarray(ids), np.asarray(cov, dtype=float)
    if ids.ndim != 1 or (ids.size and not np.issubdtype(ids.dtype, np.integer)):
        raise ValueError("ids must be a 1-d array of integer vertex ids")
    if cov.ndim != 3 or cov.shape[0] != ids.shape[0] or cov.shape[1] != cov.shape[2] or cov.shape[1] not in (3, 6):
        raise ValueError(f"cov must have shape ({ids.shape[0]}, k, k) with k 3 or 6, got {cov.shape}")
    if not np.isfinite(cov).all():
        raise ValueError("cov holds a value that is not finite")
    if not isinstance(chart, str) or not chart:
        raise ValueError("chart must be a chart's name")
    return ids.astype(np.int64), cov


def _json(ids: np.ndarray, cov: np.ndarray, chart: str) -> bytes:
    rows = ",\n".join("    " + json.dumps(m.tolist()) for m in cov)
    text = f'{{\n  "chart": {json.dumps(chart)},\n  "ids": {json.dumps(ids.tolist())},\n  "cov": [\n{rows}\n  ]\n}}\n'
    return text.replace("[\n\n  ]", "[]").encode("utf-8")


def encode_covariances(path: str | os.PathLike, ids: ArrayLike, cov: ArrayLike, chart: str) -> bytes:
    """The bytes of a covariance file, in the format ``path``'s ending names (see the module docstring)."""
    kind = covariance_format(path)
    ids, cov = _checked(ids, cov, chart)
    if kind == "json":
        return _json(ids, cov, chart)
    buffer = io.BytesIO()
    np.savez(buffer, ids=ids, cov=cov, chart=np.array(chart))
    return buffer.getvalue()


def write_covariances(path: str | os.PathLike, ids: ArrayLike, cov: ArrayLike, chart: str) -> None:
    """Write ``ids`` (n,), ``cov`` (n, k, k) and the ``chart`` name to ``path`` (.npz or .json), atomically."""
    write_bytes(path, encode_covariances(path, ids, cov, chart))


def _read_npz(path: str) -> dict:
    data = _read_regular_file(path, path, "covariances file")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
            missing = [name for name in ("ids", "cov", "chart") if name not in arrays.files]
            if missing:
                raise InputError(path, None, f"no array named {', '.join(missing)} in the .npz file")
            chart = arrays["chart"]
            if chart.ndim != 0 or chart.dtype.kind != "U":
                raise InputError(path, None, "the array 'chart' must be a single string")
            return {"ids": arrays["ids"], "cov": arrays["cov"], "chart": str(chart.item())}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise InputError(path, None, f"not a readable .npz file ({exc})") from None


def _read_json(path: str) -> dict:
    text, _ = load_text(path, path, "covariances file")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(path, exc.lineno, f"not valid JSON: {exc.msg}") from None
    if not isinstance(data, dict) or any(name not in data for name in ("ids", "cov", "chart")):
        raise InputError(path, None, 'expected an object with "chart", "ids" and "cov"')
    if not isinstance(data["ids"], list) or not all(type(x) is int for x in data["ids"]):
        raise InputError(path, None, '"ids" must be a list of integers')
    cells = np.asarray(data["cov"], dtype=object) if data["cov"] else np.zeros((0, 6, 6), dtype=object)
    if cells.ndim != 3 or not all(type(x) in (int, float) for x in cells.ravel().tolist()):
        raise InputError(path, None, '"cov" must be a list of square matrices of numbers')
    try:
        ids, cov = np.asarray(data["ids"], dtype=np.int64), cells.astype(float)
    except OverflowError:
        raise InputError(path, None, "a number is too large") from None
    return {"ids": ids, "cov": cov, "chart": data["chart"]}


def read_covariances(path: str | os.PathLike) -> Covariances:
    """Read a file written by ``write_covariances``; InputError (file, line, reason) for a malformed one."""
    path = os.fspath(path)
    data = _read_npz(path) if covariance_format(path) == "npz" else _read_json(path)
    try:
        ids, cov = _checked(data["ids"], data["cov"], data["chart"])
    except ValueError as exc:
        raise InputError(path, None, str(exc)) from None
    return Covariances(ids, cov, data["chart"])
