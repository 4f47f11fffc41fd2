"""posegraph smooth end to end, as a user runs it, in this process (see test_cli); signals: test_signals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from posegraph.io.trajectory import Trajectory, read_trajectory, write_trajectory
from posegraph.trajectory.motions import add_noise, handheld

from helpers import Outcome, assert_one_line_error
from helpers import cli as posegraph_cli


def cli(*args: str) -> Outcome:
    return posegraph_cli("smooth", *args)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("smooth")
    t, truth = handheld(duration=15, rate=60, seed=21)
    noisy = add_noise(truth, 0.01, np.radians(1.0), seed=22)
    t = 1305031102.175304 + t
    write_trajectory(Trajectory(t, noisy, "tum"), d / "in.tum")
    write_trajectory(Trajectory(t, truth, "tum"), d / "gt.tum")
    return d


def test_help_lists_every_flag():
    proc = posegraph_cli("--help")
    assert proc.returncode == 0 and "smooth" in proc.stdout
    proc = cli("--help")
    assert proc.returncode == 0
    flags = (
        "--format --out-format --timestamps --keyframe-dt --keyframe-every --relative --sigma-rot --sigma-trans "
        "--smoothness --max-gap --duplicates --resample-dt --gt --align --t-max-diff --plot --report --quiet"
    )
    for flag in flags.split():
        assert flag in proc.stdout, flag


def test_smooth_with_ground_truth_report_and_plot(files, tmp_path):
    out, report, plot = tmp_path / "out.tum", tmp_path / "r.json", tmp_path / "p.png"
    flags = ["--gt", str(files / "gt.tum"), "--align", "se3", "--report", str(report), "--plot", str(plot)]
    proc = cli(str(files / "in.tum"), "-o", str(out), *flags)
    assert proc.returncode == 0, proc.stderr
    assert "noise per pose: sigma_trans" in proc.stderr and "(estimated)" in proc.stderr  # the values used
    assert "iter" in proc.stderr and "keyframes:" in proc.stderr  # progress
    assert "APE trans [cm]" in proc.stdout and "final cost" in proc.stdout
    r = json.loads(report.read_text())
    m = r["metrics"]
    assert m["align"] == "se3" and m["input"]["ape_trans_m"]["count"] == 901
    for key in ("ape_trans_m", "ape_rot_deg", "rpe_trans_m", "rpe_rot_deg"):
        for stat in ("rmse", "mean", "median", "max"):
            assert np.isfinite(m["smoothed"][key][stat])
    assert m["smoothed"]["ape_trans_m"]["rmse"] < m["input"]["ape_trans_m"]["rmse"] / 2.5
    assert m["smoothed"]["ape_rot_deg"]["rmse"] < m["input"]["ape_rot_deg"]["rmse"] / 2.5
    assert r["noise"]["sigma_trans_m"] == pytest.approx(0.01, rel=0.15) and r["settings"]["align"] == "se3"
    assert r["ok"] and r["poses_out"] == 901 and r["keyframes"] > 3
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 30_000
    back = read_trajectory(out)
    src = read_trajectory(files / "in.tum")
    np.testing.assert_array_equal(back.timestamps, src.timestamps)  # the input's times, exactly
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.tum", "p.png", "r.json"]  # no temporary files


def test_quiet_and_other_formats(files, tmp_path):
    out, times = tmp_path / "out.txt", tmp_path / "times.txt"
    given = ["--sigma-trans", "0.01", "--sigma-rot", "1", "--keyframe-every", "3", "-q"]
    proc = cli(str(files / "in.tum"), "-o", str(out), "--out-format", "kitti", "--out-timestamps", str(times), *given)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and "final cost" in proc.stdout
    kitti = read_trajectory(out, "kitti", timestamps=times)
    assert len(kitti) == 901 and len(out.read_text().splitlines()[0].split()) == 12
    resampled = ["-o", str(tmp_path / "e.csv"), "--out-format", "euroc", "--resample-dt", "0.1", "-q"]
    proc = cli(str(out), "--timestamps", str(times), *resampled)
    assert proc.returncode == 0, proc.stderr
    euroc = read_trajectory(tmp_path / "e.csv")
    assert len(euroc) == 151 and np.all(np.abs(np.diff(euroc.stamps_ns) - 100_000_000) < 1000)  # float seconds in


def test_bad_line_is_a_one_line_error_and_nothing_is_written(tmp_path):
    bad = tmp_path / "bad.tum"
    bad.write_text("0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n0.2 0 0 zero 0 0 0 1\n")
    proc = cli(str(bad), "-o", str(tmp_path / "o.tum"))
    assert_one_line_error(proc, "bad.tum:3:", "is not a number")
    assert not (tmp_path / "o.tum").exists()


def test_duplicates_refused_with_line_numbers_or_merged(tmp_path):
    t, truth = handheld(duration=2, rate=30, seed=3)
    lines = [" ".join(repr(float(v)) for v in [a, *p[:3, 3], 0.0, 0.0, 0.0, 1.0]) for a, p in zip(t, truth)]
    lines.insert(10, lines[9])
    src = tmp_path / "dup.tum"
    src.write_text("\n".join(lines) + "\n")
    proc = cli(str(src), "-o", str(tmp_path / "o.tum"))
    assert_one_line_error(proc, "dup.tum:11:", "duplicate timestamp", "line 10", "--duplicates")
    proc = cli(str(src), "-o", str(tmp_path / "o.tum"), "--duplicates", "merge")
    assert proc.returncode == 0, proc.stderr
    assert "warning:" in proc.stderr and "merged" in proc.stderr
    assert len(read_trajectory(tmp_path / "o.tum")) == len(t)


def test_unwritable_outputs_and_bad_flags_are_refused_before_work(files, tmp_path):
    proc = cli(str(files / "in.tum"), "-o", str(tmp_path / "no" / "such" / "o.tum"))
    assert_one_line_error(proc, "--output")
    assert "iter" not in proc.stderr
    proc = cli(str(files / "in.tum"), "-o", str(tmp_path / "o.txt"), "--out-format", "kitti", "--resample-dt", "0.1")
    assert_one_line_error(proc, "--out-timestamps")
    proc = cli(str(files / "in.tum"), "--smoothness", "-1")
    assert_one_line_error(proc, "--smoothness")
    proc = cli(str(files / "in.tum"), "--align", "se3")
    assert_one_line_error(proc, "--align needs --gt")
    proc = cli(str(files / "in.tum"), "--keyframe-dt", "0.1", "--keyframe-every", "2")
    assert proc.returncode == 2 and "not allowed with" in proc.stderr
    for flag, value, message in (
        ("--sigma-rot", "-1", "positive number"),
        ("--keyframe-every", "0", "at least 1"),
        ("--max-iters", "0", "at least 1"),
        ("--rate", "0", "positive number"),
        ("--t-max-diff", "nan", "positive number"),
        ("--max-gap", "inf", "positive number"),
    ):
        assert_one_line_error(cli(str(files / "in.tum"), flag, value), f"{flag} must be", message)
    proc = cli(str(files / "in.tum"), "--align", "sim2")
    assert proc.returncode == 2 and "invalid choice" in proc.stderr and "sim3" in proc.stderr
    proc = cli(str(tmp_path / "missing.tum"))
    assert_one_line_error(proc, "missing.tum", "no such file")
    assert list(tmp_path.iterdir()) == []


def test_plot_mode_base_name_title_and_the_duplicates_help(files, tmp_path, monkeypatch):
    import posegraph.plots.trajectory as plots

    seen = {}

    def fake(path, *args, title="", plane="auto", **kwargs):
        seen.update(title=title, plane=plane)
        real(path, *args, title=title, plane=plane, **kwargs)

    real = plots.plot_smoothing
    monkeypatch.setattr(plots, "plot_smoothing", fake)
    plot = tmp_path / "p.png"
    given = ["--sigma-trans", "0.01", "--sigma-rot", "1", "--max-iters", "3", "-q"]
    proc = cli(str(files / "in.tum"), "--gt", str(files / "gt.tum"), "--plot", str(plot), "--plot-mode", "xz", *given)
    assert proc.returncode == 0, proc.stderr
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert seen == {"title": "in.tum (align none)", "plane": "xz"}  # the base name, not the path given
    assert_one_line_error(cli(str(files / "in.tum"), "--plot-mode", "xz"), "--plot-mode needs --plot")
    text = " ".join(cli("--help").stdout.split())
    assert "poses sharing a timestamp, in the input and in --gt alike" in text
