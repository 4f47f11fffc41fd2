"""posegraph evaluate end to end, in this process: the numbers are the library's, every format on either
side, several estimates, the report, evo's archives, the plot, and one-line refusals with nothing written."""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

from posegraph.cli.common import UsageError
from posegraph.cli.evaluate_cmd import STATS, archive_names, distinct, rpe_title
from posegraph.io.trajectory import Trajectory, read_trajectory, write_trajectory
from posegraph.lie import se3
from posegraph.trajectory.metrics import evaluate
from posegraph.trajectory.motions import add_noise, handheld

from helpers import Outcome, assert_one_line_error, quiet
from helpers import cli as posegraph_cli

PNG = b"\x89PNG\r\n\x1a\n"
T0 = 1403636580.0  # EuRoC-like absolute times
NOISE = {"a": 0.02, "b": 0.06}  # translation noise (m) of the two estimates


def cli(*args: str) -> Outcome:
    return posegraph_cli("evaluate", *args)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    """gt.{tum,csv,kitti} (50 Hz, a 1.5 s dropout at 5 s; gt_times.txt), a.{tum,csv,kitti,g2o} (10 Hz, 2 ms
    late, moved by a rigid offset; times.txt) and b.tum (noisier), bad.tum (line 3 broken)."""
    d = tmp_path_factory.mktemp("evaluate")
    t, truth = handheld(duration=12, rate=50, seed=5)
    t = T0 + t
    keep = (t - T0 < 5.0) | (t - T0 >= 6.5)
    gt = Trajectory(t[keep], truth[keep], "tum")
    for ext, fmt in (("tum", "tum"), ("csv", "euroc"), ("kitti", "kitti")):
        write_trajectory(gt, d / f"gt.{ext}", fmt, timestamps=d / "gt_times.txt" if fmt == "kitti" else None)
    offset = se3.exp(np.array([0.5, -0.2, 0.1, 0.02, -0.01, 0.3]))
    sub = slice(0, None, 5)
    for name, sigma in NOISE.items():
        est = Trajectory(t[sub] + 0.002, offset @ add_noise(truth[sub], sigma, np.radians(1.0), seed=len(name)), "tum")
        write_trajectory(est, d / f"{name}.tum")
        if name == "a":
            write_trajectory(est, d / "a.csv", "euroc")
            write_trajectory(est, d / "a.kitti", "kitti", timestamps=d / "times.txt")
            write_trajectory(est, d / "a.g2o", "g2o")
    lines = (d / "a.tum").read_text().splitlines(keepends=True)
    (d / "bad.tum").write_text("".join(lines[:2]) + "1403636580.5 1 2 3\n" + "".join(lines[3:]))
    return d


def direct(est: Path, gt: Path, est_times: Path | None = None, gt_times: Path | None = None, **settings):
    """The library's errors for the same files and settings."""
    e = quiet(read_trajectory, est, timestamps=est_times)
    g = quiet(read_trajectory, gt, timestamps=gt_times)
    return evaluate(e, g, **settings)


def table_rows(stdout: str) -> dict:
    """The summary table: {(estimate, error, unit): [count, dropped, statistics...]}, the header's cells under ''."""
    header, rule, *rows = [line for line in stdout.splitlines() if line.strip()]
    bounds, k = [], 0
    for dashes in rule.split("  "):  # the cells are cut where the rule of dashes has its gaps
        bounds.append((k, k + len(dashes)))
        k += len(dashes) + 2
    cells = {"": [header[a:b].strip() for a, b in bounds]}
    for line in rows:
        row = [line[a:b].strip() for a, b in bounds]
        cells[tuple(row[:3])] = row[3:]
    return cells


def expected_cells(e, label: str, rpe: str = "RPE 1 s") -> dict:
    """The four rows of one estimate as the table prints them (4 significant digits)."""
    out = {}
    for name, unit, stats in (("APE", "m", e.ape_trans), ("APE", "deg", e.ape_rot), (rpe, "m", e.rpe_trans)):
        dropped = str(e.dropped_pairs) if name == rpe else ""
        out[(label, name, unit)] = [str(stats.count), dropped, *(f"{getattr(stats, s):.4g}" for s in STATS)]
    out[(label, rpe, "deg")] = [str(e.rpe_rot.count), str(e.dropped_pairs)]
    out[(label, rpe, "deg")] += [f"{getattr(e.rpe_rot, s):.4g}" for s in STATS]
    return out


def rows_of(rows: dict, label: str) -> dict:
    """The table rows of one estimate."""
    return {key: value for key, value in rows.items() if key and key[0] == label}


# ----------------------------------------------------------------- numbers ---


def test_help_lists_the_flags_and_the_archive_names():
    assert "evaluate" in posegraph_cli("--help").stdout
    proc = cli("--help")
    assert proc.returncode == 0
    flags = (
        "--gt --format --gt-format --timestamps --gt-timestamps --rate --duplicates --align --t-max-diff --t-offset "
        "--n-to-align --align-origin --rpe-delta --rpe-unit --all-pairs --max-pair-gap --rpe-pairs-from --plot "
        "--plot-mode --report --save-results --force --quiet"
    )
    for flag in flags.split():
        assert flag in proc.stdout, flag
    text = "".join(proc.stdout.split())  # argparse wraps at hyphens too
    assert "FILE-rpe.zip" in text and "FILE-STEM-ape.zip" in text


def test_table_and_report_are_the_library_numbers(files, tmp_path):
    report = tmp_path / "r.json"
    proc = cli(str(files / "a.tum"), "--gt", str(files / "gt.tum"), "--align", "se3", "--report", str(report))
    assert proc.returncode == 0, proc.stderr
    e = direct(files / "a.tum", files / "gt.tum", align="se3")
    rows = table_rows(proc.stdout)
    assert rows_of(rows, "a.tum") == expected_cells(e, "a.tum")
    assert rows[""] == ["estimate", "error", "unit", "count", "dropped", *STATS]
    assert "a.tum: tum, 121 poses" in proc.stderr and "gt.tum: ground truth" in proc.stderr  # progress
    # the alignment undid the offset: the error is the noise's (sqrt(3) sigma), far below the unaligned one
    assert e.ape_trans.rmse == pytest.approx(np.sqrt(3) * NOISE["a"], rel=0.25)
    assert direct(files / "a.tum", files / "gt.tum").ape_trans.rmse > 5 * e.ape_trans.rmse
    assert e.dropped_pairs > 0  # pairs across the dropout

    r = json.loads(report.read_text())
    assert r["ground_truth"] == {"file": str(files / "gt.tum"), "format": "tum", "poses": 526, "warnings": []}
    assert r["settings"]["align"] == "se3" and r["settings"]["rpe"] == "RPE 1 s"
    (est,) = r["estimates"]
    assert est["name"] == "a.tum" and est["file"] == str(files / "a.tum") and est["poses"] == 121
    for key, stats in (("ape_trans_m", e.ape_trans), ("ape_rot_deg", e.ape_rot), ("rpe_trans_m", e.rpe_trans)):
        assert est[key] == stats.to_dict()
    assert est["dropped_pairs"] == e.dropped_pairs and est["scale"] == 1.0
    np.testing.assert_array_equal(est["alignment"], e.alignment)
    assert est["settings"]["max_pair_gap"] == e.settings["max_pair_gap"]
    pose, pair = est["per_pose"], est["per_pair"]
    np.testing.assert_array_equal(pose["times"], e.times)
    np.testing.assert_array_equal(pose["gt_times"], e.gt_times)
    np.testing.assert_array_equal(pose["ape_trans_m"], e.ape_trans_each)
    np.testing.assert_array_equal(pose["ape_rot_deg"], e.ape_rot_each)
    np.testing.assert_array_equal(np.stack([pair["i"], pair["j"]], axis=1), e.rpe_pairs)
    np.testing.assert_array_equal(pair["times"], e.rpe_times)
    np.testing.assert_array_equal(pair["rpe_trans_m"], e.rpe_trans_each)
    np.testing.assert_array_equal(pair["rpe_rot_deg"], e.rpe_rot_each)


@pytest.mark.parametrize(
    ("est", "est_times", "gt", "gt_times"),
    [
        ("a.kitti", "times.txt", "gt.tum", None),
        ("a.csv", None, "gt.kitti", "gt_times.txt"),
        ("a.tum", None, "gt.csv", None),
        ("a.g2o", "times.txt", "gt.csv", None),
    ],
)
def test_every_format_on_either_side(files, tmp_path, est, est_times, gt, gt_times):
    report = tmp_path / "r.json"
    argv = [str(files / est), "--gt", str(files / gt), "--align", "sim3", "--rpe-unit", "meters", "-q"]
    argv += ["--timestamps", str(files / est_times)] if est_times else []
    argv += ["--gt-timestamps", str(files / gt_times)] if gt_times else []
    proc = cli(*argv, "--rpe-delta", "0.5", "--report", str(report))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    times = (files / est_times) if est_times else None
    gtt = (files / gt_times) if gt_times else None
    settings = {"align": "sim3", "rpe_unit": "meters", "rpe_delta": 0.5}
    e = direct(files / est, files / gt, times, gtt, **settings)
    (row,) = json.loads(report.read_text())["estimates"]
    assert row["ape_trans_m"] == e.ape_trans.to_dict() and row["rpe_rot_deg"] == e.rpe_rot.to_dict()
    assert rows_of(table_rows(proc.stdout), est) == expected_cells(e, est, "RPE 0.5 m")
    # the same poses in another format: the same numbers (every file is written at full precision)
    same = direct(files / "a.tum", files / "gt.tum", **settings)
    assert e.ape_trans.count == same.ape_trans.count and e.rpe_trans.count == same.rpe_trans.count
    assert e.ape_trans.rmse == pytest.approx(same.ape_trans.rmse, rel=1e-9)
    assert e.rpe_rot.rmse == pytest.approx(same.rpe_rot.rmse, rel=1e-9)


def test_rpe_units_in_the_header():
    assert rpe_title(1, "seconds") == "RPE 1 s" and rpe_title(1.0, "frames") == "RPE 1 frame"
    assert rpe_title(5, "frames") == "RPE 5 frames" and rpe_title(2, "meters") == "RPE 2 m"


def test_frames_and_all_pairs(files):
    argv = [str(files / "a.tum"), "--gt", str(files / "gt.tum"), "--rpe-unit", "frames", "--rpe-delta", "3", "-q"]
    for extra, all_pairs in (([], False), (["--all-pairs", "--max-pair-gap", "inf"], True)):
        proc = cli(*argv, *extra)
        assert proc.returncode == 0, proc.stderr
        gap = float("inf") if all_pairs else None
        e = direct(
            files / "a.tum", files / "gt.tum", rpe_unit="frames", rpe_delta=3, all_pairs=all_pairs, max_pair_gap=gap
        )
        rows = table_rows(proc.stdout)
        assert rows_of(rows, "a.tum") == expected_cells(e, "a.tum", "RPE 3 frames")
        assert e.dropped_pairs == 0 if all_pairs else e.dropped_pairs > 0


# ------------------------------------------------------- several estimates ---


def test_several_estimates_one_row_each_one_report_and_evo_archives(files, tmp_path):
    report, plot, results = tmp_path / "r.json", tmp_path / "p.png", tmp_path / "res.zip"
    argv = [str(files / "a.tum"), str(files / "b.tum"), "--gt", str(files / "gt.tum"), "--align", "se3"]
    proc = cli(*argv, "--report", str(report), "--plot", str(plot), "--save-results", str(results))
    assert proc.returncode == 0, proc.stderr
    rows = table_rows(proc.stdout)
    assert {key[0] for key in rows if key} == {"a.tum", "b.tum"}
    errors = {name: direct(files / f"{name}.tum", files / "gt.tum", align="se3") for name in NOISE}
    for name, e in errors.items():
        assert rows_of(rows, f"{name}.tum") == expected_cells(e, f"{name}.tum")
    assert errors["b"].ape_trans.rmse > 2 * errors["a"].ape_trans.rmse  # the rows are not the same numbers
    r = json.loads(report.read_text())
    assert [est["name"] for est in r["estimates"]] == ["a.tum", "b.tum"]
    assert plot.read_bytes()[:8] == PNG
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["p.png", "r.json", "res-a-ape.zip", "res-a-rpe.zip", "res-b-ape.zip", "res-b-rpe.zip"]
    for name, e in errors.items():
        for metric, stats, each in (("ape", e.ape_trans, e.ape_trans_each), ("rpe", e.rpe_trans, e.rpe_trans_each)):
            with zipfile.ZipFile(tmp_path / f"res-{name}-{metric}.zip") as zf:
                assert {"info.json", "stats.json", "error_array.npy"} <= set(zf.namelist())
                assert json.loads(zf.read("stats.json"))["rmse"] == stats.rmse
                np.testing.assert_array_equal(np.load(io.BytesIO(zf.read("error_array.npy"))), each)
                info = json.loads(zf.read("info.json"))
                assert info["est_name"] == str(files / f"{name}.tum") and info["ref_name"] == str(files / "gt.tum")
                assert info["title"].startswith(metric.upper())


def test_one_estimate_gives_file_zip_and_file_rpe_zip(files, tmp_path):
    proc = cli(str(files / "a.tum"), "--gt", str(files / "gt.tum"), "--save-results", str(tmp_path / "a.zip"), "-q")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-rpe.zip", "a.zip"]
    with zipfile.ZipFile(tmp_path / "a.zip") as zf:
        assert json.loads(zf.read("info.json"))["label"].startswith("APE")
    with zipfile.ZipFile(tmp_path / "a-rpe.zip") as zf:
        assert json.loads(zf.read("info.json"))["label"].startswith("RPE")


def test_archive_names_and_distinct_stems():
    assert archive_names("out/r.zip", ["x/a.tum"]) == [(0, "ape", "out/r.zip"), (0, "rpe", "out/r-rpe.zip")]
    names = archive_names("r.ZIP", ["x/a.tum", "y/a.txt.gz", "-"])
    assert [p for _, _, p in names] == [
        "r-a-ape.ZIP",
        "r-a-rpe.ZIP",
        "r-a-2-ape.ZIP",
        "r-a-2-rpe.ZIP",
        "r-stdin-ape.ZIP",
        "r-stdin-rpe.ZIP",
    ]
    assert len({p for _, _, p in archive_names("r.zip", ["a", "a-rpe", "a", "a-2"])}) == 8  # never one name twice
    assert distinct(["a", "a", "a-2", "b"]) == ["a", "a-3", "a-2", "b"]
    for bad in ("r.json", "dir/.zip", "r"):
        with pytest.raises(UsageError, match="--save-results"):
            archive_names(bad, ["a.tum"])


def test_one_timestamps_file_serves_the_estimates_without_times(files):
    argv = [str(files / "a.kitti"), str(files / "a.tum"), "--timestamps", str(files / "times.txt")]
    proc = cli(*argv, "--gt", str(files / "gt.tum"), "-q")
    assert proc.returncode == 0, proc.stderr
    rows = table_rows(proc.stdout)
    want = direct(files / "a.tum", files / "gt.tum")
    assert rows_of(rows, "a.kitti") == expected_cells(want, "a.kitti")
    assert rows_of(rows, "a.tum") == expected_cells(want, "a.tum")


# ---------------------------------------------------------------- refusals ---


def test_nothing_is_written_when_a_later_input_fails(files, tmp_path):
    (tmp_path / "r.json").write_text("old\n")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    outs = ["--report", str(tmp_path / "r.json"), "--plot", str(tmp_path / "p.png")]
    outs += ["--save-results", str(tmp_path / "res.zip")]
    proc = cli(str(files / "a.tum"), str(files / "b.tum"), str(files / "bad.tum"), "--gt", str(files / "gt.tum"), *outs)
    assert_one_line_error(proc, "bad.tum", "3")
    assert proc.stdout == ""
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        (["--align", "se3", "--align-origin"], "--align-origin cannot be used with --align 'se3'"),
        (
            ["--rpe-unit", "frames", "--rpe-delta", "1.5"],
            "--rpe-delta must be a whole number of frames (>= 1) for --rpe-unit 'frames'",
        ),
        (["--n-to-align", "5"], "--n-to-align"),
        (["--align", "sim3", "--n-to-align", "2"], "--n-to-align"),
        (["--t-max-diff", "0"], "--t-max-diff"),
        (["--max-pair-gap", "-1"], "--max-pair-gap"),
        (["--plot-mode", "xz"], "--plot-mode"),
        (["--save-results", "r.json"], "--save-results"),
        (["--timestamps", "t1.txt", "--timestamps", "t2.txt", "--timestamps", "t3.txt"], "--timestamps"),
    ],
)
def test_a_bad_flag_is_one_line_naming_it_and_exit_2(files, tmp_path, flags, named):
    report = tmp_path / "r.json"
    proc = cli(
        str(files / "a.tum"), str(files / "b.tum"), "--gt", str(files / "gt.tum"), "--report", str(report), *flags
    )
    assert_one_line_error(proc, named)
    error = next(line for line in proc.stderr.splitlines() if "error:" in line)
    assert error.split("error: ", 1)[1].startswith(named)
    assert list(tmp_path.iterdir()) == [] and proc.stdout == ""


def test_a_missing_or_far_ground_truth_is_named(files, tmp_path):
    missing = tmp_path / "nope.tum"
    assert_one_line_error(cli(str(files / "a.tum"), "--gt", str(missing)), str(missing))
    proc = cli(str(files / "a.tum"), str(files / "b.tum"), "--gt", str(files / "gt.tum"), "--t-offset", "100")
    estimate = f"of the estimate {files / 'a.tum'}'s times"  # which of the estimates has no overlap
    assert_one_line_error(proc, str(files / "gt.tum"), "--t-offset 100", "no pose within --t-max-diff", estimate)
    proc = cli(str(files / "a.tum"), "--report", str(tmp_path / "r.json"))
    assert proc.returncode == 2 and "--gt" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_an_output_naming_an_input_is_refused(files, tmp_path):
    a = tmp_path / "a.tum"
    a.write_bytes((files / "a.tum").read_bytes())
    proc = cli(str(a), "--gt", str(files / "gt.tum"), "--save-results", str(tmp_path / "a.zip"), "--report", str(a))
    assert_one_line_error(proc, "--report", "is the input")
    assert a.read_bytes() == (files / "a.tum").read_bytes() and sorted(os.listdir(tmp_path)) == ["a.tum"]


def test_plot_in_every_mode(files, tmp_path):
    for mode in ("auto", "xz"):
        plot = tmp_path / f"{mode}.png"
        argv = [str(files / "a.tum"), "--gt", str(files / "gt.tum"), "--align", "se3", "-q"]
        proc = cli(*argv, "--plot", str(plot), "--plot-mode", mode, "--rpe-unit", "meters")
        assert proc.returncode == 0, proc.stderr
        assert plot.read_bytes()[:8] == PNG and plot.stat().st_size > 30_000


def test_duplicates_apply_to_the_ground_truth(files, tmp_path):
    lines = (files / "gt.tum").read_text().splitlines(keepends=True)
    gt = tmp_path / "dup.tum"
    gt.write_text("".join(lines[:20] + lines[19:]))  # line 21 repeats line 20's time
    proc = cli(str(files / "a.tum"), "--gt", str(gt))
    assert_one_line_error(proc, "dup.tum:21:", "duplicate timestamp", "--duplicates")
    proc = cli(str(files / "a.tum"), "--gt", str(gt), "--duplicates", "drop-later", "-q")
    assert proc.returncode == 0, proc.stderr
    want = expected_cells(direct(files / "a.tum", files / "gt.tum"), "a.tum")
    assert rows_of(table_rows(proc.stdout), "a.tum") == want


def test_the_plot_is_titled_by_base_names_and_draws_the_matched_span(files, tmp_path, monkeypatch):
    import posegraph.plots.evaluation as plots

    seen = {}
    monkeypatch.setattr(
        plots, "plot_evaluation", lambda path, runs, truth, **kw: seen.update(runs=runs, truth=truth, **kw)
    )
    argv = [str(files / "a.tum"), str(files / "b.tum"), "--gt", str(files / "gt.tum"), "--plot-mode", "yz"]
    proc = cli(*argv, "--plot", str(tmp_path / "p.png"), "--rpe-unit", "frames", "--rpe-delta", "2", "-q")
    assert proc.returncode == 0, proc.stderr
    assert seen["title"] == "a.tum, b.tum against gt.tum (align none)" and seen["plane"] == "yz"
    assert seen["rpe_label"] == "RPE 2 frames" and [label for label, _ in seen["runs"]] == ["a.tum", "b.tum"]
    t_truth, e = seen["truth"][0], seen["runs"][0][1]
    assert t_truth[0] == e.gt_times[0] and t_truth[-1] == e.gt_times[-1] and t_truth.size > e.gt_times.size


def test_an_infinite_pair_gap_is_written_as_inf_not_null(files, tmp_path):
    """JSON has no infinity: --max-pair-gap inf (every pair kept) is "inf" in the report, the default null."""
    argv = [str(files / "a.tum"), "--gt", str(files / "gt.tum"), "-q"]
    for gap, top, applied in ((["--max-pair-gap", "inf"], "inf", "inf"), ([], None, None)):
        report = tmp_path / "r.json"
        assert cli(*argv, *gap, "--report", str(report), "--force").returncode == 0
        r = json.loads(report.read_text())
        assert r["settings"]["max_pair_gap"] == top
        used = r["estimates"][0]["settings"]["max_pair_gap"]
        assert used == applied if applied else (isinstance(used, float) and 0 < used < 1)  # 10x the 50 Hz step
