"""Mutated trajectory files (TUM, KITTI with and without a timestamps file, EuRoC CSV with extra columns,
g2o vertices): every one is either refused with one InputError naming the file (and the line at fault)
or read cleanly, and then written back losslessly: the same arrays, and in the format read the very
bytes read (line ends and a byte-order mark included).  Never another exception, never a numpy warning."""

from __future__ import annotations

import re
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from posegraph.errors import InputError, InputWarning
from posegraph.io.trajectory import Trajectory, read_trajectory, write_trajectory
from posegraph.trajectory.motions import add_noise, car, handheld

# (name, format, file name, with a timestamps file)
KINDS = [
    ("tum", "tum", "m.tum", False),
    ("kitti+times", "kitti", "m.kitti", True),
    ("kitti", "kitti", "m.kitti", False),
    ("euroc+columns", "euroc", "m.csv", False),
    ("g2o+times", "g2o", "m.g2o", True),
]

TOKENS = [
    "nan",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "1e308",
    "-1e308",
    "1e400",
    "9" * 30,
    "1e-320",
    "abc",
    "",
    "0",
    "-0",
    "-1",
    "1.5",
    "0x10",
    "1_0",
    "+.5",
    "1.",
    "#",
    ",",
    ";",
    "\t",
    "\r",
    "\x0b",
    "\xa0",
    "٣",
    "²",
    "VERTEX_SE3:QUAT",
    "EDGE_SE3:QUAT",
    "1403636579758555168.5",
    "1403636579758555168",
    "9223372036854775808",
    "1305031098.6659",
]
INSERTED = ["", "   ", "\t", "# a comment", "#", "  # indented comment", "x", "1 2 3", "1,2,3,4,5,6,7,8", "FIX 0"]
# reasons an error may give without a line: about the file as a whole, not one of its lines
FILE_LEVEL = re.compile(
    r"no poses: the file has no data lines|\d+ timestamps for the \d+ poses|no pose vertices or edges"
    r"|vertices have no VERTEX line|a 2D graph"
)


def _base(kind: str, seed: int) -> tuple[bytes, bytes | None]:
    """A valid file of ``kind`` from a synthetic motion, written by write_trajectory: (main, timestamps)."""
    _, fmt, fname, timed = next(k for k in KINDS if k[0] == kind)
    motion = handheld if seed % 2 else car
    t, truth = motion(duration=0.25, rate=30.0, seed=seed)
    poses = add_noise(truth, 0.01, 0.01, seed=seed + 1)
    t0 = [0.0, 1305031102.175304, 17.25][seed % 3]
    if fmt == "euroc":
        ns = 1403636579758555392 + np.round(t * 1e9).astype(np.int64)
        columns = np.random.default_rng(seed).normal(size=(t.size, 3))
        traj = Trajectory(ns / 1e9, poses, "euroc", stamps_ns=ns, columns=columns)
    else:
        traj = Trajectory(t + t0, poses, "tum")
    with tempfile.TemporaryDirectory() as tmp:
        main, side = Path(tmp) / fname, Path(tmp) / "times.txt"
        write_trajectory(traj, main, fmt, timestamps=side if timed else None)
        return main.read_bytes(), side.read_bytes() if timed else None


BASES = {(kind[0], seed): _base(kind[0], seed) for kind in KINDS for seed in range(3)}


def _mutate_line(draw, line: str, sep: str) -> str:
    kind = draw(st.sampled_from(["token", "chars", "drop field", "add field", "delimiter", "cut"]))
    parts = line.split(sep)
    k = draw(st.one_of(st.just(0), st.integers(0, len(parts) - 1)))  # the time field half the time
    if kind == "token":
        parts[k] = draw(st.sampled_from(TOKENS))
    elif kind == "chars":
        pos = draw(st.integers(0, len(parts[k])))
        parts[k] = parts[k][:pos] + draw(st.text(" \t\r,.;-+e0123456789nax#", max_size=3)) + parts[k][pos:]
    elif kind == "drop field" and len(parts) > 1:
        del parts[k]
    elif kind == "add field":
        parts.insert(k, draw(st.sampled_from(["0", "1.5", "-2e-3", "nan"])))
    elif kind == "delimiter" and len(parts) > 1:
        other = draw(st.sampled_from([s for s in (" ", "\t", ",", ";", "  ") if s != sep]))
        return sep.join(parts[:k]) + other + sep.join(parts[k:])
    elif kind == "cut":
        return line[: draw(st.integers(0, len(line)))]
    return sep.join(parts)


def _mutate_text(draw, text: str, sep: str) -> str:
    lines = text.split("\n")
    kind = draw(st.sampled_from(["line", "line", "delete", "duplicate", "swap", "insert", "crlf"]))
    k = draw(st.integers(0, len(lines) - 1))
    if kind == "line":
        lines[k] = _mutate_line(draw, lines[k], sep)
    elif kind == "delete":
        del lines[k]
    elif kind == "duplicate":
        lines.insert(k, lines[k])
    elif kind == "swap":  # reorders the times
        j = draw(st.integers(0, len(lines) - 1))
        lines[k], lines[j] = lines[j], lines[k]
    elif kind == "insert":
        lines.insert(k, draw(st.sampled_from(INSERTED)))
    else:
        lines[k] += "\r"
    return "\n".join(lines)


def _mutate_bytes(draw, data: bytes) -> bytes:
    kind = draw(st.sampled_from(["truncate", "bad utf-8", "bom", "all crlf", "all cr", "no final newline"]))
    if kind == "truncate":
        return data[: draw(st.integers(0, len(data)))]
    if kind == "bad utf-8":
        pos = draw(st.integers(0, len(data)))
        return data[:pos] + draw(st.sampled_from([b"\xff", b"\xc3", b"\xe9", b"\x00"])) + data[pos:]
    if kind == "bom":
        return "\ufeff".encode() + data
    if kind == "all crlf":
        return data.replace(b"\n", b"\r\n")
    if kind == "all cr":
        return data.replace(b"\n", b"\r")
    return data.rstrip(b"\n")


@st.composite
def mutated(draw) -> tuple[str, bytes, bytes | None]:
    """(kind, main file, timestamps file or None), mutated one to three times."""
    kind, fmt, _, _ = draw(st.sampled_from(KINDS))
    main, side = BASES[(kind, draw(st.integers(0, 2)))]
    files = {"main": main, "side": side}
    for _ in range(draw(st.integers(1, 3))):
        which = "side" if side is not None and draw(st.integers(0, 3)) == 0 else "main"
        data = files[which]
        if draw(st.integers(0, 4)) == 0:
            files[which] = _mutate_bytes(draw, data)
        else:
            sep = "," if fmt == "euroc" and which == "main" else " "
            files[which] = _mutate_text(draw, data.decode("utf-8", "surrogateescape"), sep).encode(
                "utf-8", "surrogateescape"
            )
    return kind, files["main"], files["side"]


def reader_lines(text: str) -> list[str]:
    """The lines as the reader sees them (BOM dropped; CRLF, CR and CRs before a line end as one line end)."""
    text = text.removeprefix("\ufeff")
    if "\r" in text:
        text = text.replace("\r", "\n") if "\n" not in text else re.sub(r"\r+(?:\n|\Z)", "\n", text)
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def _count_lines(data: bytes) -> int:
    try:
        return len(reader_lines(data.decode("utf-8")))
    except UnicodeDecodeError:
        return data.count(b"\n") + 1


def _check_refusal(err: InputError, files: dict[Path, bytes]) -> None:
    message = str(err)
    assert "\n" not in message and err.reason, message
    path = Path(err.path)
    assert path in files, message  # names the file at fault
    assert message.startswith(err.path), message
    if err.line is None:
        assert FILE_LEVEL.search(err.reason), f"a line-level fault reported without its line? {message}"
    else:
        assert 1 <= err.line <= _count_lines(files[path]), message


def _same(a: Trajectory, b: Trajectory) -> None:
    assert len(a) == len(b)
    np.testing.assert_array_equal(a.timestamps, b.timestamps)
    np.testing.assert_array_equal(a.poses, b.poses)
    for field in ("stamps_ns", "columns"):
        x, y = getattr(a, field), getattr(b, field)
        assert (x is None) == (y is None), field
        if x is not None:
            np.testing.assert_array_equal(x, y)


def _read(path: Path, side: Path | None) -> Trajectory:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InputWarning)
        warnings.simplefilter("error", RuntimeWarning)  # numpy arithmetic on bad numbers: a bug, not an answer
        return read_trajectory(path, timestamps=side)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("mutations")


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_mutated_trajectory_files_are_refused_clearly_or_read_losslessly(workdir: Path, case) -> None:
    kind, main_bytes, side_bytes = case
    _, fmt, fname, _ = next(k for k in KINDS if k[0] == kind)
    main, side = workdir / fname, workdir / "times.txt"
    main.write_bytes(main_bytes)
    if side_bytes is not None:
        side.write_bytes(side_bytes)
    try:
        traj = _read(main, side if side_bytes is not None else None)
    except InputError as err:
        _check_refusal(err, {main: main_bytes, side: side_bytes or b""})
        return
    assert traj.format == fmt
    out, out_side = workdir / ("out_" + fname), workdir / "out_times.txt"
    write_trajectory(traj, out, timestamps=out_side if side_bytes is not None else None)
    again = _read(out, out_side if side_bytes is not None else None)
    _same(traj, again)
    assert out.read_bytes() == main_bytes  # nothing changed: the very bytes read (g2o: posegraph.io.g2o's writer)
    if fmt != "g2o":
        np.testing.assert_array_equal(again.lines, traj.lines)
        _one_pose_changed(traj, workdir / ("moved_" + fname), out_side if side_bytes is not None else None)


def _first_fields(line: str) -> str:
    """A CSV line cut to its first 8 fields, its line end kept."""
    body = line.rstrip("\r\n")
    return ",".join(body.split(",")[:8]) + line[len(body) :]


def _one_pose_changed(traj: Trajectory, path: Path, side: Path | None) -> None:
    """Move one pose: its line alone is re-printed, every other line stays byte for byte (EuRoC's columns,
    read with the pose moved, are dropped with a warning: every other pose line keeps its first 8 fields)."""
    k = len(traj) // 2
    poses = traj.poses.copy()
    poses[k, 0, 3] += 0.125
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InputWarning)
        write_trajectory(traj.with_poses(poses), path)
    stale = [w for w in caught if "columns after the quaternion" in str(w.message)]
    assert len(stale) == (traj.columns is not None), [str(w.message) for w in caught]
    moved = _read(path, side)
    assert moved.columns is None
    np.testing.assert_array_equal(np.delete(moved.poses, k, axis=0), np.delete(traj.poses, k, axis=0))
    np.testing.assert_allclose(moved.poses[k], poses[k], rtol=0, atol=1e-12 * (1 + np.abs(poses[k]).max()))
    before, after = traj.text_lines, moved.text_lines
    assert before.bom == after.bom and before.num_lines == after.num_lines
    changed = int(traj.lines[k]) - 1
    others = [j for j in range(before.num_lines) if j != changed]
    expected = before.lines(others)
    if traj.columns is not None:
        poses_at = set((traj.lines - 1).tolist())
        expected = [_first_fields(line) if j in poses_at else line for j, line in zip(others, expected)]
    assert after.lines(others) == expected
    assert after.end(changed) == before.end(changed)  # the re-printed line keeps its line end
