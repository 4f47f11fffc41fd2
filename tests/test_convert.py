"""posegraph convert, end to end in this process (see test_cli), and the library's convert: lossless
round trips between TUM, KITTI, EuRoC and g2o (2D and 3D), the warning line naming what a target cannot
hold, one-line errors that write nothing, and a light --help."""

from __future__ import annotations

import gzip
import subprocess
import sys
from decimal import Decimal

import numpy as np
import pytest

from posegraph.cli import app, convert_cmd
from posegraph.io import datasets
from posegraph.io.convert import convert
from posegraph.io.trajectory import Trajectory, read_trajectory, write_trajectory
from posegraph.lie import so3
from posegraph.trajectory.motions import add_noise, car, handheld

from helpers import Outcome, assert_one_line_error, quiet
from helpers import cli as posegraph_cli

T0 = 1305031102.175304  # a TUM RGB-D time


@pytest.fixture(autouse=True)
def _registered(monkeypatch):
    """The command as the command table lists it (a no-op once posegraph.cli.app registers it)."""
    monkeypatch.setitem(app.COMMANDS, "convert", convert_cmd)


def cli(*args: str) -> Outcome:
    return posegraph_cli("convert", *(str(a) for a in args))


def ok(*args) -> Outcome:
    proc = cli(*args)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return proc


def warning_lines(proc: Outcome) -> list[str]:
    return [line for line in proc.stderr.splitlines() if line.startswith("warning: convert:")]


def rows(path) -> list[list[str]]:
    """The fields of every data line (blank- or comma-separated), comments skipped."""
    text = path.read_text()
    sep = "," if str(path).endswith(".csv") else None
    return [line.split(sep) for line in text.splitlines() if line.strip() and not line.startswith("#")]


def write_short_decimals(path, t: np.ndarray, poses: np.ndarray) -> None:
    """A TUM file as real datasets write one: 4-decimal times and quaternions, 6-decimal positions
    (trailing zeros and all), a comment line."""
    q = so3.log(poses[:, :3, :3])  # any rotation vector: only its rounded quaternion is written
    half = np.linalg.norm(q, axis=1, keepdims=True) / 2
    quat = np.concatenate([np.sinc(half / np.pi) / 2 * q, np.cos(half)], axis=1)  # [x y z w]
    lines = ["# timestamp tx ty tz qx qy qz qw"]
    for ti, p, qi in zip(t, poses[:, :3, 3], quat):
        lines.append(f"{ti:.4f} " + " ".join(f"{v:.6f}" for v in p) + " " + " ".join(f"{v:.4f}" for v in qi))
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("convert")
    t, truth = handheld(duration=20, rate=50, seed=31)
    noisy = add_noise(truth, 0.01, np.radians(1.0), seed=32)
    write_trajectory(Trajectory(T0 + t, noisy, "tum"), d / "full.tum")  # every float at full precision
    t2, path2 = car(duration=30, rate=20, seed=33)
    write_short_decimals(d / "short.tum", 1305031102.1753 + t2, add_noise(path2, 0.02, 0.01, seed=34))
    return d


# ------------------------------------------------------------- round trips ---


@pytest.mark.parametrize("name", ["full.tum", "short.tum"])
def test_tum_kitti_euroc_tum_is_bit_exact_where_the_formats_allow(files, tmp_path, name):
    src = files / name
    kitti, times, euroc, back = (tmp_path / f for f in ("p.kitti", "times.txt", "p.csv", "back.tum"))
    ok(src, kitti, "--out-timestamps", times)
    ok(kitti, euroc, "--timestamps", times)
    ok(euroc, back)
    a, k, e, b = (quiet(read_trajectory, p) for p in (src, kitti, euroc, back))
    k = read_trajectory(kitti, timestamps=times)
    tum_rows, kitti_rows, euroc_rows, back_rows = rows(src), rows(kitti), rows(euroc), rows(back)
    # times: the TUM text in the timestamps file, exact nanoseconds in EuRoC, the TUM text again at the end
    assert [line.strip() for line in times.read_text().splitlines()] == [r[0] for r in tum_rows]
    assert e.stamps_ns.tolist() == [int(Decimal(r[0]).scaleb(9)) for r in tum_rows]
    for x in (k, e, b):
        np.testing.assert_array_equal(x.timestamps, a.timestamps)
    assert [r[0] for r in back_rows] == [r[0] for r in tum_rows]
    # translations: the text read, through all four files
    assert [r[1:4] for r in back_rows] == [r[1:4] for r in tum_rows]
    assert [[r[3], r[7], r[11]] for r in kitti_rows] == [r[1:4] for r in tum_rows]
    assert [r[1:4] for r in euroc_rows] == [r[1:4] for r in tum_rows]
    # rotations: KITTI holds the very matrices; its quaternions (made from them, rounded once) go on exactly
    np.testing.assert_array_equal(k.poses, a.poses)
    assert [r[4:8] for r in back_rows] == [r[5:8] + r[4:5] for r in euroc_rows]
    np.testing.assert_array_equal(b.poses, e.poses)
    np.testing.assert_allclose(b.poses, a.poses, rtol=0, atol=1e-15)  # a few ulps: matrix to quaternion


@pytest.mark.parametrize("name", ["full.tum", "short.tum"])
def test_tum_euroc_tum_gives_the_very_lines_back(files, tmp_path, name):
    src, euroc, back = files / name, tmp_path / "p.csv", tmp_path / "back.tum"
    proc = ok(src, euroc)
    ok(euroc, back)
    lines = [line for line in src.read_text().splitlines(keepends=True) if not line.startswith("#")]
    assert back.read_text() == "".join(lines)  # every time and number as written, trailing zeros and all
    dropped = [] if name == "full.tum" else ["warning: convert: 1 comment line not carried to EuRoC: dropped"]
    assert warning_lines(proc) == dropped


def test_euroc_nanoseconds_survive_kitti_and_its_timestamps_file(tmp_path):
    """Times beyond a double's precision: exact through KITTI's timestamps file, both ways."""
    ns = 1403636579758555392 + np.arange(40, dtype=np.int64) * 5_000_123
    _, poses = handheld(duration=0.78, rate=50, seed=5)
    src = tmp_path / "gt.csv"
    write_trajectory(Trajectory(ns / 1e9, poses, "euroc", stamps_ns=ns), src)
    ok(src, tmp_path / "p.kitti", "--out-timestamps", tmp_path / "t.txt")
    assert (tmp_path / "t.txt").read_text().splitlines()[0] == "1403636579.758555392"
    ok(tmp_path / "p.kitti", tmp_path / "back.csv", "--timestamps", tmp_path / "t.txt")
    assert read_trajectory(tmp_path / "back.csv").stamps_ns.tolist() == ns.tolist()


def test_g2o_to_tum_and_back_keeps_every_vertex_to_the_last_digit(tmp_path):
    path = datasets.info("sphere2500").path
    graph = datasets.load("sphere2500")
    tum, back = tmp_path / "s.tum", tmp_path / "s.g2o"
    proc = ok(path, tum)
    assert warning_lines(proc) == [f"warning: convert: g2o edges are not in TUM: {graph.num_edges:,} edges dropped"]
    ok(tum, back)
    source = [line.split() for line in gzip.decompress(path.read_bytes()).decode().splitlines()]
    vertices = [f for f in source if f[0] == "VERTEX_SE3:QUAT"]
    assert len(vertices) == graph.num_vertices
    assert [f[2:] for f in vertices] == [r[1:] for r in rows(tum)]  # the text of every number
    assert [line.split() for line in back.read_text().splitlines()] == vertices
    np.testing.assert_array_equal(quiet(read_trajectory, back).poses, graph.poses)


def test_a_2d_g2o_file_goes_to_tum_kitti_and_euroc_in_the_plane(tmp_path):
    graph = datasets.load("intel")
    theta = np.arctan2(graph.poses[:, 1, 0], graph.poses[:, 0, 0])
    proc = ok("intel", tmp_path / "i.tum")
    assert "(2D: in the plane, z = 0)" in proc.stderr
    assert warning_lines(proc) == [f"warning: convert: g2o edges are not in TUM: {graph.num_edges:,} edges dropped"]
    tum = quiet(read_trajectory, tmp_path / "i.tum")
    source = [
        f
        for f in (
            line.split() for line in gzip.decompress(datasets.info("intel").path.read_bytes()).decode().splitlines()
        )
        if f[0] == "VERTEX_SE2"
    ]
    assert [r[1:3] for r in rows(tmp_path / "i.tum")] == [f[2:4] for f in source]  # x, y as written
    assert (tum.poses[:, 2, 3] == 0).all() and (tum.poses[:, :2, 2] == 0).all() and (tum.poses[:, 2, 2] == 1).all()
    q = np.array([r[4:8] for r in rows(tmp_path / "i.tum")], dtype=float)
    assert (q[:, :2] == 0).all()
    yaw = 2 * np.arctan2(q[:, 2], q[:, 3])
    np.testing.assert_allclose(np.angle(np.exp(1j * (yaw - theta))), 0, atol=1e-15)
    np.testing.assert_allclose(tum.poses[:, :2, 3], graph.poses[:, :2, 2], rtol=0, atol=0)
    # KITTI holds the very rotation about z (cos and sin of theta), EuRoC its quaternion
    ok("intel", tmp_path / "i.kitti", "-q")
    kitti = quiet(read_trajectory, tmp_path / "i.kitti")
    np.testing.assert_array_equal(kitti.poses[:, :2, :2], graph.poses[:, :2, :2])
    np.testing.assert_array_equal(kitti.poses[:, :2, 3], graph.poses[:, :2, 2])
    ok("intel", tmp_path / "i.csv", "-q")
    np.testing.assert_array_equal(quiet(read_trajectory, tmp_path / "i.csv").poses, tum.poses)


def test_the_same_format_in_and_out_is_the_file_as_read(tmp_path):
    proc = ok("intel", tmp_path / "i.g2o")  # a 2D graph, edges and all
    assert (tmp_path / "i.g2o").read_bytes() == gzip.decompress(datasets.info("intel").path.read_bytes())
    assert "g2o already: written as read" in proc.stderr and not warning_lines(proc)
    assert "no timestamps file" not in proc.stderr  # times made from the index are not written: not named
    ok(tmp_path / "i.g2o", tmp_path / "i.g2o.gz")
    assert gzip.decompress((tmp_path / "i.g2o.gz").read_bytes()) == (tmp_path / "i.g2o").read_bytes()


# ---------------------------------------------------------------- warnings ---


def test_what_the_target_cannot_hold_is_named_in_one_line(files, tmp_path):
    src = files / "full.tum"
    n = len(read_trajectory(src))
    proc = ok(src, tmp_path / "p.kitti")
    assert warning_lines(proc) == [
        f"warning: convert: KITTI holds no timestamps: {n:,} times dropped (give --out-timestamps FILE to keep them)"
    ]
    assert f"-> {tmp_path / 'p.kitti'} (KITTI): {n:,} poses" in proc.stdout
    quiet_run = ok(src, tmp_path / "q.g2o", "-q")
    assert quiet_run.stderr == "" and "(g2o)" in quiet_run.stdout
    assert not warning_lines(ok(src, tmp_path / "p.kitti", "--out-timestamps", tmp_path / "t.txt"))
    # EuRoC ground truth: velocity and biases after the quaternion; and a KITTI target: two losses, one line
    gt = tmp_path / "gt.csv"
    header = "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z,v_x,v_y,v_z,bw_x,bw_y,bw_z,ba_x,ba_y,ba_z"
    body = [
        "1403636579758555392,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,"
        + ",".join(["-0.027876"] * 9),
        "1403636579763555584,4.688177,-1.786770,0.787350,0.534640,-0.152990,-0.826976,-0.082863,"
        + ",".join(["0.033992"] * 9),
    ]
    gt.write_text("\n".join([header] + body) + "\n")
    proc = ok(gt, tmp_path / "gt.tum")
    columns = "warning: convert: EuRoC's velocity and bias columns (v, bw, ba) are not in TUM: dropped"
    assert warning_lines(proc) == [columns]
    assert [r[1:4] for r in rows(tmp_path / "gt.tum")] == [line.split(",")[1:4] for line in body]
    lines = warning_lines(ok(gt, tmp_path / "gt.kitti"))
    assert len(lines) == 1 and "KITTI holds no timestamps: 2 times dropped" in lines[0] and "(v, bw, ba)" in lines[0]


def test_times_finer_than_a_nanosecond_are_rounded_with_a_warning(tmp_path):
    src = tmp_path / "fine.tum"
    src.write_text("1305031102.1753041234 1 2 3 0 0 0 1\n1305031102.1853 1 2 3 0 0 0 1\n")
    proc = ok(src, tmp_path / "fine.csv")
    assert warning_lines(proc) == [
        f"warning: convert: {src}: 1 times have digits beyond the nanosecond: EuRoC's integer nanoseconds "
        "hold them rounded to the nearest one"
    ]
    assert read_trajectory(tmp_path / "fine.csv").stamps_ns.tolist() == [1305031102175304123, 1305031102185300000]


def test_g2o_vertex_ids_and_other_lines_are_named(tmp_path):
    src = tmp_path / "ids.g2o"
    src.write_text(
        "VERTEX_SE3:QUAT 7 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 9 1 0 0 0 0 0 1\n"
        "EDGE_SE3:QUAT 7 9 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\nFIX 7\n"
    )
    (tmp_path / "t.txt").write_text("0.5\n0.75\n")
    proc = ok(src, tmp_path / "ids.tum", "--timestamps", tmp_path / "t.txt")
    assert warning_lines(proc) == [
        "warning: convert: g2o edges are not in TUM: 1 edge dropped; 1 other g2o line (FIX, comments, other tags) "
        "dropped; g2o vertex ids (7 .. 9) are not in TUM: dropped, the poses kept in the file's order"
    ]
    assert [r[0] for r in rows(tmp_path / "ids.tum")] == ["0.5", "0.75"]  # the timestamps file's text


def test_the_library_function(files):
    traj = read_trajectory(files / "full.tum")
    done = convert(traj, "kitti", timestamps=True)
    assert done.notes == () and done.timestamps.splitlines() == [r[0] for r in rows(files / "full.tum")]
    assert convert(traj, "tum").text == (files / "full.tum").read_text()
    assert convert(traj, "g2o").notes == (
        f"g2o holds no timestamps: {len(traj):,} times dropped (give --out-timestamps FILE to keep them)",
    )
    with pytest.raises(ValueError, match="out_format must be one of"):
        convert(traj, "bag")


# ------------------------------------------------------------ bad input ---


def test_a_bad_line_is_a_one_line_error_and_nothing_is_written(files, tmp_path):
    text = (files / "short.tum").read_text().splitlines(keepends=True)
    text[5] = text[5].replace(" ", ",", 1)
    bad = tmp_path / "bad.tum"
    bad.write_text("".join(text))
    out = tmp_path / "out.csv"
    out.write_text("old\n")
    assert_one_line_error(cli(bad, out), f"{bad}:6:", "comma-separated")
    assert out.read_text() == "old\n"  # a failed run replaces nothing
    assert_one_line_error(cli(bad, tmp_path / "new.kitti", "--out-timestamps", tmp_path / "t.txt"), f"{bad}:6:")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.tum", "out.csv"]


def test_the_input_is_never_overwritten_and_flags_are_checked(files, tmp_path):
    src = tmp_path / "in.tum"
    src.write_bytes((files / "short.tum").read_bytes())
    before = src.read_bytes()
    assert_one_line_error(cli(src, src, "--out-format", "tum"), "is the input", "never replaces an input")
    (tmp_path / "link.tum").symlink_to(src)
    assert_one_line_error(cli(src, tmp_path / "link.tum", "--force"), "is the input")
    assert_one_line_error(cli(src, tmp_path / "o.txt"), "cannot tell the format", "--out-format")
    assert_one_line_error(cli(src, tmp_path / "o.kitti", "--rate", "20"), "--rate is for KITTI and g2o input")
    assert_one_line_error(cli(src, tmp_path / "o.csv", "--out-timestamps", tmp_path / "t"), "--out-timestamps is for")
    (tmp_path / "t.txt").write_text("".join(f"{k}\n" for k in range(len(rows(src)))))
    assert_one_line_error(cli(src, tmp_path / "o.kitti", "--timestamps", tmp_path / "t.txt"), "carries its own")
    (tmp_path / "t.txt").unlink()
    assert_one_line_error(cli(tmp_path / "missing.tum", tmp_path / "o.kitti"), "missing.tum: no such file")
    kitti = tmp_path / "k.kitti"
    ok(src, kitti, "--out-timestamps", tmp_path / "t.txt", "-q")
    assert_one_line_error(
        cli(kitti, tmp_path / "o.g2o", "--timestamps", tmp_path / "t.txt", "--out-timestamps", tmp_path / "t.txt"),
        "is the input --timestamps",
    )
    (tmp_path / "far.tum").write_text("1e10 0 0 0 0 0 0 1\n")
    assert_one_line_error(cli(tmp_path / "far.tum", tmp_path / "o.csv"), "as int64 nanoseconds")
    for made in (kitti, tmp_path / "t.txt", tmp_path / "far.tum"):
        made.unlink()
    assert src.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.tum", "link.tum"]


def test_kitti_without_times_takes_the_rate(tmp_path):
    rng = np.random.default_rng(3)
    poses = np.stack([np.eye(4)] * 5)
    poses[:, :3, 3] = rng.normal(size=(5, 3))
    write_trajectory(Trajectory(np.arange(5) * 0.1, poses, "kitti"), tmp_path / "p.kitti")
    proc = ok(tmp_path / "p.kitti", tmp_path / "p.tum", "--rate", "4")
    assert "no timestamps file: times are the pose index / 4 Hz" in proc.stderr
    assert [r[0] for r in rows(tmp_path / "p.tum")] == ["0.0", "0.25", "0.5", "0.75", "1.0"]
    assert_one_line_error(cli(tmp_path / "p.kitti", tmp_path / "q.tum", "--rate", "0"), "--rate must be a positive")


def test_help_is_light():
    """--help loads the formats and numpy, not GTSAM nor matplotlib; it lists every flag."""
    code = (
        "import sys\n"
        "from posegraph.cli import app, convert_cmd, main\n"
        "app.COMMANDS.setdefault('convert', convert_cmd)\n"
        "try:\n"
        "    main(['convert', '--help'])\n"
        "except SystemExit as exc:\n"
        "    assert exc.code == 0\n"
        "heavy = sorted(m for m in ('gtsam', 'matplotlib', 'posegraph.smoothing') if m in sys.modules)\n"
        "assert not heavy, heavy\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False, timeout=60)
    assert proc.returncode == 0, proc.stderr
    for flag in "--format --out-format --timestamps --out-timestamps --rate --duplicates --force --quiet".split():
        assert flag in proc.stdout, flag


def test_merging_duplicates_changes_only_the_merged_poses(tmp_path):
    """--duplicates merge: a time given twice with the same pose, or alone, is carried as read; two different
    poses at one time become their SE(3) mean (the midpoint, for two)."""
    t, poses = car(duration=1.0, rate=20, seed=2)
    src = tmp_path / "a.tum"
    write_trajectory(Trajectory(t, poses, "tum"), src)
    lines = src.read_text().splitlines(keepends=True)
    other = lines[6].split()
    other[1] = repr(float(other[1]) + 0.2)  # line 6's time again, 20 cm further along x
    dup = tmp_path / "dup.tum"
    dup.write_text("".join(lines[:3] + lines[2:3] + lines[3:6] + [" ".join(other) + "\n"] + lines[6:]))
    proc = ok(dup, tmp_path / "out.tum", "--duplicates", "merge")
    assert "2 poses share a timestamp" in proc.stderr
    out = (tmp_path / "out.tum").read_text().splitlines(keepends=True)
    assert len(out) == len(lines)
    assert out[:6] == lines[:6] and out[7:] == lines[7:]  # every pose alone at its time (or repeated) as read
    merged = [float(v) for v in out[6].split()]
    assert merged[1] == pytest.approx(float(lines[6].split()[1]) + 0.1, abs=1e-12)
