"""evo result archives (``evo_ape/evo_rpe --save_results``) of posegraph's errors, for ``evo_res``.

A zip (stored entries, fixed dates: the same errors give the same bytes) holding, as evo 1.38's
command line writes them:

- ``info.json``: ``title`` (evo's, e.g. ``"APE w.r.t. translation part (m)\\n(with SE(3) Umeyama
  alignment)"``; an RPE in seconds, which evo lacks, reads ``"for delta = 1.0 (s) from every pose"``
  or ``"... using all pairs"``), ``ref_name``, ``est_name``, ``label`` (``"APE (m)"``);
- ``stats.json``: rmse, mean, median, std, min, max, sse;
- ``error_array.npy`` (k,): the errors (per matched pose for APE, per kept pair for RPE);
- ``timestamps.npy``, ``seconds_from_start.npy`` (k,): the estimate's times (RPE: of each pair's
  second pose) and the same from the first matched one;
- ``distances_from_start.npy``, ``distances.npy`` (k,): path length along the reference and along
  the aligned estimate (RPE: along pose 0 then each pair's second pose, as evo);
- ``alignment_transformation_sim3.npy`` (4, 4) ``[[s R, t], [0, 1]]``, when aligned.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
from typing import BinaryIO

import numpy as np

from ..trajectory.metrics import Errors
from ..trajectory.pairs import accumulated_distances
from .atomic import write_bytes

__all__ = ["METRICS", "PARTS", "evo_title", "evo_result_bytes", "write_evo_result"]

METRICS = ("ape", "rpe")
PARTS = ("trans", "rot")
_RELATION = {"trans": ("translation part", "m"), "rot": ("rotation angle in degrees", "deg")}
_DELTA_UNIT = {"frames": "frames", "seconds": "s", "meters": "m"}
_DATE = (1980, 1, 1, 0, 0, 0)


def _alignment_note(settings: dict) -> str:
    """evo's lines about the alignment, after the metric's title."""
    align, origin, n = settings.get("align", "none"), settings.get("align_origin", False), settings.get("n_to_align")
    note = {"se3": "\n(with SE(3) Umeyama alignment)", "sim3": "\n(with Sim(3) Umeyama alignment)"}.get(align, "")
    if align == "none" and not origin:
        note = "\n(not aligned)"
    if align != "none" and n is not None:
        note += f" (aligned poses: {n})"
    return note + ("\n(with origin alignment)" if origin else "")


def evo_title(errors: Errors, metric: str = "ape", part: str = "trans") -> str:
    """The title evo gives the same metric with the same settings."""
    relation, unit = _RELATION[part]
    title = f"{metric.upper()} w.r.t. {relation} ({unit})"
    if metric == "rpe":
        s = errors.settings
        delta = int(s["rpe_delta"]) if s["rpe_unit"] == "frames" else float(s["rpe_delta"])
        title += f"\nfor delta = {delta} ({_DELTA_UNIT[s['rpe_unit']]})"
        if s["rpe_unit"] == "seconds" and not s["all_pairs"]:
            title += " from every pose"  # posegraph's rule: each pose with the first at least delta later
        else:
            title += " using all pairs" if s["all_pairs"] else " using consecutive pairs"
    return title + _alignment_note(errors.settings)


def _arrays(errors: Errors, metric: str, part: str) -> dict[str, np.ndarray]:
    """The archive's arrays, in evo's order."""
    if metric == "ape":
        k = np.arange(errors.times.size)
        error = errors.ape_trans_each if part == "trans" else errors.ape_rot_each
    else:
        k = np.concatenate([np.zeros(1, dtype=np.intp), errors.rpe_pairs[:, 1]])  # pose 0, then each j
        error = errors.rpe_trans_each if part == "trans" else errors.rpe_rot_each
    first = 0 if metric == "ape" else 1
    times = errors.times[k]
    out = {
        "error_array": np.asarray(error, dtype=float),
        "seconds_from_start": (times - times[0])[first:],
        "timestamps": times[first:],
        "distances_from_start": accumulated_distances(errors.reference[k, :3, 3])[first:],
        "distances": accumulated_distances(errors.aligned[k, :3, 3])[first:],
    }
    s = errors.settings
    if s.get("align", "none") != "none" or s.get("align_origin", False):
        out["alignment_transformation_sim3"] = np.asarray(errors.alignment, dtype=float)
    return out


def _entry(zf: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, date_time=_DATE)
    info.external_attr = 0o644 << 16
    zf.writestr(info, data)


def evo_result_bytes(
    errors: Errors,
    metric: str = "ape",
    *,
    part: str = "trans",
    est_name: str = "estimate",
    ref_name: str = "reference",
) -> bytes:
    """The zip of one metric (``ape`` or ``rpe``), translation (m) or rotation (deg) ``part``, as bytes.

    Raises ValueError for an unknown metric or part, or an RPE without pairs (evo refuses those too).
    """
    if metric not in METRICS:
        raise ValueError(f"metric {metric!r} is unknown: expected one of {', '.join(METRICS)}")
    if part not in PARTS:
        raise ValueError(f"part {part!r} is unknown: expected one of {', '.join(PARTS)}")
    stats = {
        ("ape", "trans"): errors.ape_trans,
        ("ape", "rot"): errors.ape_rot,
        ("rpe", "trans"): errors.rpe_trans,
        ("rpe", "rot"): errors.rpe_rot,
    }[metric, part]
    if stats.count == 0:
        raise ValueError(f"metric {metric!r} has no errors to write (no RPE pair: a smaller rpe_delta?)")
    info = {
        "title": evo_title(errors, metric, part),
        "ref_name": ref_name,
        "est_name": est_name,
        "label": f"{metric.upper()} ({_RELATION[part][1]})",
    }
    numbers = {k: v for k, v in stats.to_dict().items() if k != "count"}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_STORED) as zf:
        _entry(zf, "info.json", json.dumps(info).encode("utf-8"))
        _entry(zf, "stats.json", json.dumps(numbers).encode("utf-8"))
        for name, array in _arrays(errors, metric, part).items():
            npy = io.BytesIO()
            np.save(npy, array)
            _entry(zf, f"{name}.npy", npy.getvalue())
    return buf.getvalue()


def write_evo_result(
    path_or_file: str | os.PathLike | BinaryIO,
    errors: Errors,
    metric: str = "ape",
    *,
    part: str = "trans",
    est_name: str = "estimate",
    ref_name: str = "reference",
) -> None:
    """Write ``evo_result_bytes(...)`` to a path (atomically) or to a binary file object."""
    data = evo_result_bytes(errors, metric, part=part, est_name=est_name, ref_name=ref_name)
    if hasattr(path_or_file, "write"):
        path_or_file.write(data)
    else:
        write_bytes(path_or_file, data)
