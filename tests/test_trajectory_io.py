"""Trajectory files: every format's reader and writer (exact round trips, kept lines and columns),
format detection, and every kind of bad input refused with file, line and reason."""

from __future__ import annotations

import gzip
import warnings
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from posegraph.errors import InputError, InputWarning
from posegraph.io.trajectory import (
    FORMATS,
    Trajectory,
    detect_format,
    format_timestamps,
    format_trajectory,
    parse_trajectory,
    read_trajectory,
    write_trajectory,
)
from posegraph.lie import se3

from helpers import quiet


def random_poses(rng, n, scale=50.0):
    xi = np.concatenate(
        [
            rng.normal(scale=scale, size=(n, 3)),
            rng.uniform(-np.pi, np.pi, (n, 1)) * rng.normal(size=(n, 3)) / np.sqrt(3),
        ],
        axis=1,
    )
    return se3.exp(xi)


def parse(text, fmt, times=None, **kw):
    return quiet(parse_trajectory, text, fmt, times=times, **kw)


def side(t):
    return ("times.txt", np.asarray(t, dtype=float), np.arange(1, len(t) + 1))


def round_trip(traj: Trajectory, fmt: str) -> tuple[Trajectory, Trajectory, str, str]:
    """text1 = write(traj); a = read(text1); text2 = write(a); b = read(text2)."""
    times = side(traj.timestamps) if fmt in ("kitti", "g2o") else None
    text1 = format_trajectory(traj, fmt)
    a = parse(text1, fmt, times)
    text2 = format_trajectory(a, fmt)
    b = parse(text2, fmt, times)
    return a, b, text1, text2


# ---------------------------------------------------------------- round trips ---


@pytest.mark.parametrize("fmt", FORMATS)
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 40), t0=st.sampled_from([0.0, 1305031102.175304, 17.25]))
def test_write_read_write_is_bit_exact(fmt, seed, n, t0):
    rng = np.random.default_rng(seed)
    t = t0 + np.cumsum(rng.uniform(0.001, 0.2, n))
    traj = Trajectory(t, random_poses(rng, n), "tum")
    a, b, text1, text2 = round_trip(traj, fmt)
    assert text1 == text2
    np.testing.assert_array_equal(a.poses, b.poses)
    np.testing.assert_array_equal(a.timestamps, b.timestamps)
    np.testing.assert_allclose(a.poses, traj.poses, atol=1e-12 * 60)  # full precision: only the conversion rounds
    if fmt == "tum":
        np.testing.assert_array_equal(a.timestamps, traj.timestamps)


TUM_TEXT = (
    "# ground truth trajectory\n"
    "# timestamp tx ty tz qx qy qz qw\n"
    "\n"
    "1305031102.175304 1.2334 -0.0113 1.6941 0.7907 0.4393 -0.1770 -0.3879\n"
    "1305031102.211214\t1.2323 -0.0120 1.6930 0.7908 0.4392 -0.1772 -0.3878  \n"
    "   \n"
    "# a comment between poses\n"
    "1305031102.275326 1.2291 -0.0140 1.6896 0.7911 0.4390 -0.1775 -0.3874\n"
    "\n"
)


def test_tum_read_write_keeps_every_line_byte_for_byte():
    traj = parse(TUM_TEXT, "tum")
    assert len(traj) == 3 and traj.lines.tolist() == [4, 5, 8]
    assert format_trajectory(traj) == TUM_TEXT  # blank lines, tabs, trailing blanks, "-0.1770": as read
    # one pose moved: only its line is re-printed, single-spaced, the moved number as repr and every other
    # number (its time, y, z, the unchanged rotation's quaternion) as read; every other line as read
    poses = traj.poses.copy()
    poses[1, :3, 3] += [0.5, 0.0, 0.0]
    out = format_trajectory(traj.with_poses(poses)).splitlines(keepends=True)
    before = TUM_TEXT.splitlines(keepends=True)
    assert [k for k in range(len(before)) if out[k] != before[k]] == [4]
    assert out[4] == "1305031102.211214 1.7323 -0.0120 1.6930 0.7908 0.4392 -0.1772 -0.3878\n"
    again = parse("".join(out), "tum")
    np.testing.assert_array_equal(again.poses[[0, 2]], traj.poses[[0, 2]])
    np.testing.assert_array_equal(again.poses[1], poses[1])
    # a turned pose: its quaternion made from the matrix, on the side of the one read (q and -q: one rotation)
    poses[1] = poses[1] @ se3.exp(np.array([0, 0, 0, 0, 0, 0.25]))
    line = format_trajectory(traj.with_poses(poses)).splitlines()[4]
    assert line.startswith("1305031102.211214 1.7323 -0.0120 1.6930 ") and float(line.split()[-1]) < 0
    np.testing.assert_allclose(parse(line + "\n", "tum").poses[0], poses[1], atol=1e-15)


@pytest.mark.parametrize(
    "text",
    [
        TUM_TEXT.replace("\n", "\r\n"),
        TUM_TEXT.replace("\n", "\r"),
        "\ufeff" + TUM_TEXT,
        TUM_TEXT.rstrip("\n"),
        TUM_TEXT.replace("\n", "\r\n", 3) + "# last, no line end",
        TUM_TEXT.replace("-0.3878  \n", "-0.3878  \r\r\n"),
    ],
    ids=["crlf", "cr", "bom", "no final line end", "mixed", "crs before lf"],
)
def test_line_ends_and_byte_order_mark_are_kept(text):
    traj = parse(text, "tum")
    assert format_trajectory(traj) == text
    poses = traj.poses.copy()
    poses[:, 2, 3] += 1.0
    out = format_trajectory(traj.with_poses(poses))  # re-printed lines keep the line end of the line they replace
    assert [line[len(line.rstrip("\r\n")) :] for line in out.splitlines(keepends=True)] == [
        line[len(line.rstrip("\r\n")) :] for line in text.splitlines(keepends=True)
    ]
    assert out.startswith("\ufeff") == text.startswith("\ufeff")


def test_a_line_that_no_longer_reads_as_the_trajectory_is_re_printed():
    """The kept line of a pose is written only while it still gives the trajectory's numbers."""
    traj = parse(TUM_TEXT, "tum")
    later = replace(traj, timestamps=traj.timestamps + 1.0)
    np.testing.assert_array_equal(parse(format_trajectory(later), "tum").timestamps, traj.timestamps + 1.0)
    rows = [line for line in format_trajectory(later).splitlines() if line[:1].isdigit()]
    assert (
        rows[0] == f"{float(traj.timestamps[0]) + 1.0!r} 1.2334 -0.0113 1.6941 0.7907 0.4393 -0.1770 -0.3879"
    )  # the new time; the numbers as read, their text included
    text = "#t,x,y,z,qw,qx,qy,qz,v\n1403636579758555392,1,2,3,1,0,0,0,0.50\n1403636579763555584,1,2,3,1,0,0,0,0.25\n"
    eu = parse(text, "euroc")
    assert format_trajectory(eu) == text
    moved = replace(eu, columns=eu.columns * 2)
    assert format_trajectory(moved).splitlines()[1] == "1403636579758555392,1,2,3,1,0,0,0,1.0"
    shifted = replace(eu, stamps_ns=eu.stamps_ns + 1)
    assert format_trajectory(shifted).splitlines()[2].startswith("1403636579763555585,")


def test_euroc_keeps_nanoseconds_header_and_extra_columns():
    header = "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],v_x,v_y,v_z"
    rows = [
        "1403636579758555392,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,-0.027876,0.033207,0.800006",
        "1403636579763555584,4.688177,-1.786770,0.787350,0.534640,-0.152990,-0.826976,-0.082863,-0.029272,0.033992,0.804771",
    ]
    traj = parse("\n".join([header] + rows) + "\n", "euroc")
    assert traj.stamps_ns.dtype == np.int64
    assert traj.stamps_ns.tolist() == [1403636579758555392, 1403636579763555584]  # exact, beyond float precision
    assert traj.columns.shape == (2, 3)
    out = format_trajectory(traj)
    assert out.splitlines()[0] == header
    assert out.splitlines()[1].startswith("1403636579758555392,4.688319,-1.786938,0.783338,0.534108,")
    assert out.splitlines()[1].endswith(",-0.027876,0.033207,0.800006")
    again = parse(out, "euroc")
    np.testing.assert_array_equal(again.poses, traj.poses)
    np.testing.assert_array_equal(again.columns, traj.columns)
    # changed (smoothed) poses: written from the poses; the columns, read with the old poses, dropped with
    # a warning rather than written stale; the header names the 8 columns left
    moved = traj.with_poses(se3.exp(np.array([0.1, 0, 0, 0, 0, 0.01])) @ traj.poses)
    with pytest.warns(InputWarning, match=r"EuRoC's 3 columns .* poses that have changed \(2 of 2\): dropped"):
        text = format_trajectory(moved)
    assert text.splitlines()[0] == header.rsplit(",v_x", 1)[0]
    back = parse(text, "euroc")
    assert back.columns is None
    np.testing.assert_allclose(back.poses, moved.poses, atol=1e-15)
    np.testing.assert_array_equal(back.stamps_ns, traj.stamps_ns)
    # one pose moved: the other keeps its line's first 8 fields as written
    poses = traj.poses.copy()
    poses[1, 0, 3] += 1.0
    with pytest.warns(InputWarning, match=r"\(1 of 2\)"):
        lines = format_trajectory(traj.with_poses(poses)).splitlines()
    assert lines[1] == rows[0].rsplit(",", 3)[0]
    # columns the caller set for the moved poses are theirs: written
    fresh = replace(moved, columns=traj.columns + 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(parse(format_trajectory(fresh), "euroc").columns, traj.columns + 1.0)


def test_kitti_with_and_without_timestamps_file(tmp_path):
    rng = np.random.default_rng(3)
    poses = random_poses(rng, 5, scale=3.0)
    traj = Trajectory(np.arange(5) * 0.1, poses, "kitti")
    path, times = tmp_path / "00.txt", tmp_path / "times.txt"
    write_trajectory(traj, path, "kitti", timestamps=times)
    assert times.read_text().splitlines()[1] == "0.1"
    a = read_trajectory(path, timestamps=times)
    assert a.format == "kitti" and a.timed
    np.testing.assert_array_equal(a.timestamps, traj.timestamps)
    np.testing.assert_allclose(a.poses, poses, atol=1e-14)
    with pytest.warns(InputWarning, match="no timestamps file"):
        b = read_trajectory(path, rate=20.0)
    assert not b.timed
    np.testing.assert_allclose(b.timestamps, np.arange(5) / 20.0)


def test_kitti_rotations_off_orthonormal_are_projected_and_reflections_refused():
    good = "1 0 0 1 0 1 0 2 0 0 1 3\n"
    off = "1.002 0 0 1 0 1 0 2 0 0 1 3\n"  # 2e-3 off: projected, with a warning
    with pytest.warns(InputWarning, match="projected onto SO"):
        traj = parse_trajectory(good + off, "kitti", times=side([0, 1]))
    c = traj.poses[1, :3, :3]
    np.testing.assert_allclose(c.T @ c, np.eye(3), atol=1e-14)
    assert format_trajectory(traj).splitlines()[1] == "1.002 0 0 1 0 1 0 2 0 0 1 3"  # the line as read
    moved = traj.with_poses(traj.poses @ se3.exp(np.array([0.0, 0, 1, 0, 0, 0])))
    assert format_trajectory(moved).splitlines()[0] == "1 0 0 1 0 1 0 2 0 0 1 4.0"  # the moved number alone anew
    with pytest.raises(InputError, match=r":2: the 3x3 block is not a rotation: a reflection"):
        parse(good + "-1 0 0 1 0 1 0 2 0 0 1 3\n", "kitti", side([0, 1]))
    with pytest.raises(InputError, match=r":1: .*far from orthonormal"):
        parse("2 0 0 1 0 1 0 2 0 0 1 3\n", "kitti", side([0]))


def test_g2o_trajectory_keeps_edges_and_other_lines():
    text = (
        "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"
        "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n"
        "VERTEX_SE3:QUAT 2 2 0.1 0 0 0 0.0998334 0.9950042\n"
        "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n"
        "FIX 0\n"
    )
    traj = parse(text, "g2o", side([0.0, 0.5, 1.0]))
    assert traj.format == "g2o" and traj.lines.tolist() == [1, 2, 3]
    np.testing.assert_array_equal(traj.timestamps, [0.0, 0.5, 1.0])
    out = format_trajectory(traj)
    assert out == text  # the g2o writer's: every line not changed as read
    moved = traj.with_poses(traj.poses @ se3.exp(np.array([0, 0, 0.5, 0, 0, 0])))
    again = parse(format_trajectory(moved), "g2o", side([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(again.poses, moved.poses, atol=1e-15)
    assert again.graph.num_edges == 1


def test_a_2d_g2o_trajectory_is_planar_se3_and_writes_back_as_read():
    text = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1.5 -2 0.5\nEDGE_SE2 0 1 1.5 -2 0.5 1 0 0 1 0 1\n"
    traj = parse(text, "g2o", side([0.0, 1.0]))
    assert traj.poses.shape == (2, 4, 4) and traj.graph.dim == 2
    c, s = np.cos(0.5), np.sin(0.5)
    np.testing.assert_array_equal(traj.poses[1], [[c, -s, 0, 1.5], [s, c, 0, -2], [0, 0, 1, 0], [0, 0, 0, 1]])
    assert format_trajectory(traj) == text
    moved = traj.with_poses(traj.poses @ se3.exp(np.array([0.25, 0, 0, 0, 0, 0.125])))
    again = parse(format_trajectory(moved), "g2o", side([0.0, 1.0]))
    np.testing.assert_allclose(again.poses, moved.poses, atol=1e-15)
    tilted = traj.with_poses(traj.poses @ se3.exp(np.array([0, 0, 0.5, 0.1, 0, 0])))
    with pytest.warns(InputWarning, match="2 poses are not in the plane .* x, y and yaw"):
        flat = parse(format_trajectory(tilted), "g2o", side([0.0, 1.0]))
    np.testing.assert_allclose(flat.poses[:, :2, 3], tilted.poses[:, :2, 3], atol=1e-15)
    assert (flat.poses[:, 2, 3] == 0).all()


def test_cross_format_conversion_keeps_times():
    rng = np.random.default_rng(5)
    t = 1403636579.758555 + np.arange(4) * 0.005
    traj = Trajectory(t, random_poses(rng, 4, 2.0), "tum")
    eu = parse(format_trajectory(traj, "euroc"), "euroc")
    assert eu.stamps_ns[0] == 1403636579758555000  # the decimal seconds, exactly, in nanoseconds
    back = parse(format_trajectory(eu, "tum"), "tum")
    np.testing.assert_array_equal(back.timestamps, t)
    np.testing.assert_allclose(back.poses, traj.poses, atol=1e-14)
    assert format_timestamps(eu).splitlines()[0] == "1403636579.758555"  # exact decimals of the nanoseconds


def test_gzip_crlf_tabs_bom(tmp_path):
    text = "\ufeff# c\r\n0.0\t1 2 3 0 0 0 1\r\n0.1 1 2 3 0 0 0 1\r\n"
    path = tmp_path / "t.tum.gz"
    path.write_bytes(gzip.compress(text.encode()))
    traj = read_trajectory(path)
    assert traj.format == "tum" and len(traj) == 2
    np.testing.assert_array_equal(traj.poses[0, :3, 3], [1, 2, 3])


# ----------------------------------------------------------------- detection ---


@pytest.mark.parametrize(
    "name, text, fmt",
    [
        ("a.g2o", "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n", "g2o"),
        ("a.csv", "#t,x\n1,0,0,0,1,0,0,0\n", "euroc"),
        ("a.txt", "# tum\n0 0 0 0 0 0 0 1\n", "tum"),
        ("a.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n", "kitti"),
        ("a.txt", "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n", "g2o"),
        ("data", "1,0,0,0,1,0,0,0\n", "euroc"),
        ("x.kitti", "0 0 0 0 0 0 0 1\n", "kitti"),
    ],
)
def test_detect_format(name, text, fmt):
    assert detect_format(name, text) == fmt


def test_undetectable_format_is_a_one_line_error():
    with pytest.raises(InputError, match=r"a.txt:2: cannot tell the format: .* 5 fields .*--format"):
        detect_format("a.txt", "# x\n1 2 3 4 5\n")
    with pytest.raises(InputError, match="no data lines"):
        detect_format("a.txt", "# only a comment\n\n")


# ----------------------------------------------------------------- bad input ---


@pytest.mark.parametrize(
    "fmt, text, where, reason",
    [
        ("tum", "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 1\n", ":2:", "TUM needs 8 fields"),
        ("tum", "0 0 0 0 0 0 0 1\n1 0 0 x 0 0 0 1\n", ":2:", "field 4 ('x') is not a number"),
        ("tum", "0 0 0 0 0 0 0 1\n1 0 0 nan 0 0 0 1\n", ":2:", "not finite"),
        ("tum", "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 0\n", ":2:", "quaternion norm 0 is far from 1"),
        ("tum", "0 0 0 0 0 0 0 1\n1 0 0 0 0.5 0 0 1\n", ":2:", "quaternion norm 1.11803 is far from 1"),
        ("kitti", "1 0 0 0 0 1 0 0 0 0 1\n", ":1:", "KITTI needs 12 fields"),
        ("euroc", "1,0,0,0,1,0,0\n", ":1:", "at least 8 comma-separated fields"),
        ("euroc", "1,0,0,0,1,0,0,0\n2,0,0,0,1,0,0,0,5\n", ":2:", "the 8 fields of the first"),
        ("euroc", "1,0,0,0,1,0,0,0\n1.5,0,0,0,1,0,0,0\n", ":2:", "EuRoC timestamps are integer nanoseconds; got 1.5"),
    ],
)
def test_malformed_lines_name_file_line_and_reason(fmt, text, where, reason):
    times = side(np.arange(text.count("\n"))) if fmt == "kitti" else None
    with pytest.raises(InputError) as info:
        parse(text, fmt, times, name="f.txt")
    message = str(info.value)
    assert message.startswith("f.txt" + where), message
    assert reason in message, message
    assert "\n" not in message


@pytest.mark.parametrize(
    "stamp, reason",
    [
        ("1403636579758555168.5", "EuRoC timestamps are integer nanoseconds; got 1403636579758555168.5"),
        ("1403636579758555168.0", "integer nanoseconds; got 1403636579758555168.0"),
        ("1.403636579758555e18", "integer nanoseconds; got 1.403636579758555e18"),
        ("1403636580e9", "integer nanoseconds; got 1403636580e9"),
        ("1403636579.758555", "integer nanoseconds; got 1403636579.758555 (seconds? TUM files"),
        ("9223372036854775808", "EuRoC timestamp 9223372036854775808 ns is out of the int64 range"),
    ],
)
def test_euroc_timestamps_are_integer_nanoseconds(stamp, reason):
    """One rule: an integer (digits, a sign) within int64, kept exactly; anything else refused at its line."""
    text = f"#t,x,y,z,qw,qx,qy,qz\n1403636579758555167,0,0,0,1,0,0,0\n{stamp},1,0,0,1,0,0,0\n"
    with pytest.raises(InputError) as info:
        parse(text, "euroc", name="gt.csv")
    assert str(info.value).startswith("gt.csv:3: ") and reason in str(info.value), str(info.value)
    ok = "#t\n1403636579758555167,0,0,0,1,0,0,0\n+1403636579758555168,1,0,0,1,0,0,0\n"
    traj = parse(ok, "euroc")
    assert traj.stamps_ns.tolist() == [1403636579758555167, 1403636579758555168]  # exact beyond float precision
    assert format_trajectory(traj) == ok
    moved = traj.with_poses(se3.exp(np.array([0.25, 0, 0, 0, 0, 0])) @ traj.poses)
    out = format_trajectory(moved)  # re-printed poses: the nanoseconds as integers, exactly
    assert [line.split(",")[0] for line in out.splitlines()] == ["#t", "1403636579758555167", "1403636579758555168"]
    assert parse(out, "euroc").stamps_ns.tolist() == traj.stamps_ns.tolist()


@pytest.mark.parametrize(
    "name, text, fmt, where, hints",
    [
        (
            "gt.tum",
            "#t,x,y,z,qw,qx,qy,qz\n1403636579758555392,4.68,-1.78,0.78,0.53,-0.15,-0.82,-0.08\n",
            None,
            ":2:",
            ["comma-separated (8 fields)", "TUM is blank-separated", "EuRoC CSV", ".csv", "--format euroc"],
        ),
        ("gt.tum", "0.0,1,2,3,0,0,0,1\n", None, ":1:", ["comma-separated", "EuRoC CSV", ".csv"]),
        ("poses.kitti", "1,0,0,0,0,1,0,0,0,0,1,0\n", None, ":1:", ["comma-separated", "KITTI is blank-separated"]),
        ("00.tum", "1 0 0 0 0 1 0 0 0 0 1 0\n", None, ":1:", ["found 12", "KITTI pose", ".kitti", "--format kitti"]),
        ("a.kitti", "0.0 1 2 3 0 0 0 1\n", None, ":1:", ["found 8", "TUM pose", ".tum", "--format tum"]),
        ("a.kitti", " ".join(["1", "0", "0", "0"] * 4) + "\n", None, ":1:", ["16 numbers: a 4x4 matrix?"]),
        ("a.csv", "0.0 1 2 3 0 0 0 1\n", None, ":1:", ["found 1", "blank-separated, 8 fields: a TUM file"]),
        ("a.tum", "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n", None, ":1:", ["a g2o line", ".g2o"]),
        ("a.csv", "timestamp,x,y,z,qw,qx,qy,qz\n1,0,0,0,1,0,0,0\n", None, ":1:", ["a header line?", "'#'"]),
        ("a.csv", "1305031098.6659,1,2,3,1,0,0,0\n", None, ":1:", ["integer nanoseconds", "seconds? TUM"]),
        ("a.tum", "1 2 3 0 0 0 1\n", None, ":1:", ["found 7", "a pose without its time?"]),
    ],
)
def test_a_file_of_another_formats_shape_says_which_format_it_looks_like(tmp_path, name, text, fmt, where, hints):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError) as info:
        quiet(read_trajectory, path, fmt, timestamps=None)
    message = str(info.value)
    assert message.startswith(str(path) + where) and "\n" not in message, message
    for hint in hints:
        assert hint in message, message


def test_quaternions_off_unit_are_normalised_with_a_warning_past_the_threshold():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parse_trajectory("0 0 0 0 0 0 0 1.0001\n", "tum")  # 4-digit files: silent
    with pytest.warns(InputWarning, match=r"1 quaternions were off unit norm .*first at line 2\); normalised"):
        traj = parse_trajectory("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1.05\n", "tum")
    np.testing.assert_allclose(traj.poses[1, :3, :3], np.eye(3), atol=1e-15)


def test_timestamps_must_increase():
    with pytest.raises(InputError, match=r"f:3: timestamp 0.5 is earlier than the one before it \(1.0, line 2\)"):
        parse_trajectory("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n0.5 0 0 0 0 0 0 1\n", "tum", name="f")


def test_duplicate_timestamps_refused_merged_or_dropped():
    text = "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n1 2 0 0 0 0 0 1\n2 3 0 0 0 0 0 1\n"
    with pytest.raises(InputError, match=r"f:3: duplicate timestamp 1.0 \(also at line 2\).*--duplicates"):
        parse_trajectory(text, "tum", name="f")
    with pytest.warns(InputWarning, match="merged"):
        merged = parse_trajectory(text, "tum", duplicates="merge")
    assert len(merged) == 3 and merged.poses[1, 0, 3] == pytest.approx(1.0)
    with pytest.warns(InputWarning, match="dropped"):
        dropped = parse_trajectory(text, "tum", duplicates="drop-later")
    assert len(dropped) == 3 and dropped.poses[1, 0, 3] == 0.0 and dropped.lines.tolist() == [1, 2, 4]
    assert format_trajectory(dropped) == "0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n2 3 0 0 0 0 0 1\n"  # kept lines as read
    # a made pose: re-printed, the numbers of its first line that it shares as read
    assert format_trajectory(merged).splitlines()[1] == "1 1.0 0 0 0 0 0 1"
    ns = "1,0,0,0,1,0,0,0\n1,1,0,0,1,0,0,0\n"
    with pytest.raises(InputError, match=r":2: duplicate timestamp 1 ns"):
        parse_trajectory(ns, "euroc")


KITTI_TWO_POSES = "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1 0 1 0 0 0 0 1 0\n"


@pytest.mark.parametrize(
    "poses_name, poses_text, fmt, times_text, message",
    [
        ("p.txt", KITTI_TWO_POSES, "kitti", "0.0\n", r"t.txt: 1 timestamps for the 2 poses"),
        ("p.txt", KITTI_TWO_POSES, "kitti", "0.5\n0.5\n", r"t.txt:2: timestamp 0.5 is the same as the one before it"),
        ("p.txt", KITTI_TWO_POSES, "kitti", "0.0\nzero\n", r"t.txt:2: field 1 \('zero'\) is not a number"),
        ("a.tum", "0 0 0 0 0 0 0 1\n", None, "0.0\n", "carries its own timestamps"),
    ],
    ids=["too few", "not increasing", "not a number", "format with its own"],
)
def test_timestamps_file_checks(tmp_path, poses_name, poses_text, fmt, times_text, message):
    poses, times = tmp_path / poses_name, tmp_path / "t.txt"
    poses.write_text(poses_text)
    times.write_text(times_text)
    with pytest.raises(InputError, match=message):
        read_trajectory(poses, fmt, timestamps=times)


def test_unreadable_files(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_trajectory(tmp_path / "missing.tum")
    (tmp_path / "bin.tum").write_bytes(b"0 0 0\x00\x01")
    with pytest.raises(InputError, match="NUL byte"):
        read_trajectory(tmp_path / "bin.tum", "tum")
    (tmp_path / "latin.tum").write_bytes("0 0 0 0 0 0 0 1 # caf\xe9\n".encode("latin-1"))
    with pytest.raises(InputError, match=r"latin.tum:1: not UTF-8"):
        read_trajectory(tmp_path / "latin.tum", "tum")
    (tmp_path / "empty.tum").write_text("# nothing\n")
    with pytest.raises(InputError, match="no poses"):
        read_trajectory(tmp_path / "empty.tum", "tum")


def test_write_is_atomic_and_refuses_non_finite(tmp_path):
    traj = Trajectory(np.array([0.0, 1.0]), np.stack([np.eye(4)] * 2), "tum")
    target = tmp_path / "o.tum"
    target.write_text("old\n")
    bad = traj.with_poses(np.stack([np.eye(4), np.full((4, 4), np.nan)]))
    with pytest.raises(ValueError, match="non-finite"):
        write_trajectory(bad, target)
    assert target.read_text() == "old\n"
    write_trajectory(traj, target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.tum"]


@pytest.mark.parametrize("fmt", FORMATS)
def test_lines_made_in_chunks_are_the_lines_made_at_once(monkeypatch, fmt):
    """Canonical lines are made a chunk at a time: any chunk size writes the same text (kept lines, changed
    poses, EuRoC's columns, times from the source text)."""
    from posegraph.io import trajectory_write

    rng = np.random.default_rng(11)
    n = 23
    traj = Trajectory(1305031102.175304 + np.cumsum(rng.uniform(0.01, 0.2, n)), random_poses(rng, n), "tum")
    times = side(traj.timestamps) if fmt in ("kitti", "g2o") else None
    read = parse(format_trajectory(traj, fmt), fmt, times)
    poses = read.poses.copy()
    poses[::3, :3, 3] += 0.25  # every third pose moved: lines kept and lines made, interleaved
    moved = read.with_poses(poses)
    cases = [(moved, None), (traj, fmt)]
    if fmt == "euroc":
        cases.append((replace(moved, columns=rng.normal(size=(n, 2))), None))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        whole = [format_trajectory(t, f) for t, f in cases]
        monkeypatch.setattr(trajectory_write, "LINES_AT_ONCE", 4)
        assert [format_trajectory(t, f) for t, f in cases] == whole
