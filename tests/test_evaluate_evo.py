"""posegraph's APE and RPE against evo 1.38's own functions, on the same TUM files.

The files: a hand-held path, ground truth at 100 Hz with a 7 s dropout, the estimate at 30 Hz
(every stamp 0.25 s early: ``--t_offset 0.25``), moved by a similarity (scale 0.8), noisy and
drifting.  evo reads them (``read_tum_trajectory_file``), syncs them (``associate_trajectories``),
aligns (``align``, ``align_origin``) and computes ``APE``/``RPE`` with ``get_all_statistics``;
posegraph evaluates the same files with the same settings and ``max_pair_gap=math.inf`` (evo keeps
every pair).  Every statistic agrees to 1e-9 relative (1e-12 absolute for values that are zero
but for rounding, as the origin alignment's first error), and so do the per-pose and per-pair arrays.

evo has no time delta: for RPE in seconds the pairs are posegraph's, and each pair's error and the
statistics are computed by evo's functions (``RPE.rpe_base``, ``so3_log_angle``, ``PE.get_all_statistics``).
"""

from __future__ import annotations

import copy
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("evo")

from evo import main_ape, main_rpe
from evo.core import lie_algebra, sync
from evo.core import metrics as evo_metrics
from evo.core.trajectory import PoseTrajectory3D
from evo.tools import file_interface

from posegraph.io.evo_results import evo_result_bytes
from posegraph.io.trajectory import Trajectory, read_trajectory, write_trajectory
from posegraph.lie import so3
from posegraph.lie.rotations import homogeneous
from posegraph.trajectory import motions
from posegraph.trajectory.metrics import Stats, associate, evaluate

T_OFFSET = 0.25
GAP = (10.0, 17.0)
TRANS, ROT = evo_metrics.PoseRelation.translation_part, evo_metrics.PoseRelation.rotation_angle_deg


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("evo")
    t, truth = motions.handheld(30, 100, seed=5)
    keep = (t < GAP[0]) | (t > GAP[1])
    write_trajectory(Trajectory(t[keep], truth[keep], "tum"), d / "gt.tum")
    te, pe = motions.handheld(30, 30, seed=5)  # the same path, sampled at 30 Hz
    g = homogeneous(so3.exp(np.array([0.1, -0.2, 0.5])), np.array([1.0, -2.0, 0.5]))
    pe = g[None] @ pe
    pe[:, :3, 3] *= 0.8
    pe = motions.add_noise(pe, 0.02, 0.01, seed=6)
    pe[:, :3, 3] += 0.01 * te[:, None] * np.array([1.0, -0.5, 0.2])
    write_trajectory(Trajectory(te - T_OFFSET, pe, "tum"), d / "est.tum")
    return d


@pytest.fixture(scope="module")
def ours(files) -> tuple[Trajectory, Trajectory]:
    return read_trajectory(files / "est.tum"), read_trajectory(files / "gt.tum")


@pytest.fixture(scope="module")
def synced(files):
    ref = file_interface.read_tum_trajectory_file(str(files / "gt.tum"))
    est = file_interface.read_tum_trajectory_file(str(files / "est.tum"))
    return sync.associate_trajectories(ref, est, max_diff=0.01, offset_2=T_OFFSET)


def evo_aligned(synced, align: str = "none", n_to_align: int | None = None, origin: bool = False):
    """(ref, est, the alignment matrix or None) after evo's alignment, on copies."""
    ref, est = copy.deepcopy(synced[0]), copy.deepcopy(synced[1])
    if origin:
        return ref, est, est.align_origin(ref)
    if align == "none":
        return ref, est, None
    r, t, s = est.align(ref, correct_scale=align == "sim3", n=-1 if n_to_align is None else n_to_align)
    return ref, est, lie_algebra.sim3(r, t, s)


def assert_stats(stats: Stats, metric) -> None:
    theirs = metric.get_all_statistics()
    ours = stats.to_dict()
    assert list(theirs) == [k for k in ours if k != "count"] and stats.count == metric.error.size
    for key, value in theirs.items():
        assert ours[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def evo_ape(ref, est, relation):
    metric = evo_metrics.APE(relation)
    metric.process_data((ref, est))
    return metric


def test_association_is_evos(synced, ours) -> None:
    est, gt = ours
    e = evaluate(est, gt, t_offset=T_OFFSET, max_pair_gap=math.inf)
    assert np.array_equal(e.gt_times, synced[0].timestamps) and np.array_equal(e.times, synced[1].timestamps)
    rng = np.random.default_rng(1)
    cases = [(50, 80, True), (80, 50, True), (60, 60, True), (50, 80, False), (80, 50, False)]
    for n_est, n_gt, ordered in cases:  # either longer, equal counts; sorted or not (evo's linear search)
        t_est = np.round(rng.uniform(0, 5, n_est), 2)  # duplicates and ties on a 0.01 s grid
        t_gt = np.round(rng.uniform(0, 5, n_gt), 2)
        if ordered:
            t_est, t_gt = np.sort(t_est), np.sort(t_gt)
        for offset in (0.0, 0.03, -0.02):
            # the index as x: what was matched shows after the sync
            ref, es = sync.associate_trajectories(
                evo_trajectory(t_gt), evo_trajectory(t_est), max_diff=0.015, offset_2=offset
            )
            i_est, i_gt = associate(t_est, t_gt, 0.015, offset)
            assert i_gt.tolist() == ref.positions_xyz[:, 0].astype(int).tolist()
            assert i_est.tolist() == es.positions_xyz[:, 0].astype(int).tolist()


def evo_trajectory(t: np.ndarray) -> PoseTrajectory3D:
    """Identity rotations, x = the pose's index."""
    xyz = np.zeros((t.size, 3))
    xyz[:, 0] = np.arange(t.size)
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (t.size, 1))
    return PoseTrajectory3D(positions_xyz=xyz, orientations_quat_wxyz=quat, timestamps=t)


@pytest.mark.parametrize(
    "align, kwargs",
    [
        ("none", {}),
        ("se3", {}),
        ("sim3", {}),
        ("se3", {"n_to_align": 60}),
        ("sim3", {"n_to_align": 60}),
        ("none", {"align_origin": True}),
    ],
)
def test_ape_is_evos(synced, ours, align: str, kwargs: dict) -> None:
    ref, est, transform = evo_aligned(synced, align, kwargs.get("n_to_align"), kwargs.get("align_origin", False))
    e = evaluate(*ours, align, t_offset=T_OFFSET, max_pair_gap=math.inf, **kwargs)
    trans, rot = evo_ape(ref, est, TRANS), evo_ape(ref, est, ROT)
    assert_stats(e.ape_trans, trans)
    assert_stats(e.ape_rot, rot)
    np.testing.assert_allclose(e.ape_trans_each, trans.error, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(e.ape_rot_each, rot.error, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(e.aligned, np.array(est.poses_se3), rtol=0, atol=1e-12)
    np.testing.assert_allclose(e.alignment, np.eye(4) if transform is None else transform, rtol=0, atol=1e-12)
    assert e.scale == pytest.approx(np.cbrt(np.linalg.det(e.alignment[:3, :3])), rel=1e-12)
    assert (e.scale != 1.0) == (align == "sim3")


RPE_CASES = [  # (align, unit, delta, all_pairs, pairs_from)
    ("none", "frames", 1, False, "estimate"),
    ("sim3", "frames", 1, False, "estimate"),
    ("sim3", "frames", 4, False, "estimate"),
    ("sim3", "frames", 3, True, "estimate"),
    ("none", "meters", 2.0, False, "estimate"),
    ("sim3", "meters", 2.0, False, "estimate"),
    ("sim3", "meters", 2.0, True, "estimate"),
    ("sim3", "meters", 2.0, False, "reference"),
    ("sim3", "meters", 1.0, True, "reference"),
]


@pytest.mark.parametrize("align, unit, delta, all_pairs, pairs_from", RPE_CASES)
def test_rpe_is_evos(synced, ours, align: str, unit: str, delta: float, all_pairs: bool, pairs_from: str) -> None:
    ref, est, _ = evo_aligned(synced, align)
    e = evaluate(
        *ours,
        align,
        rpe_delta=delta,
        t_offset=T_OFFSET,
        rpe_unit=unit,
        all_pairs=all_pairs,
        pairs_from=pairs_from,
        max_pair_gap=math.inf,
    )
    evo_unit = evo_metrics.Unit.frames if unit == "frames" else evo_metrics.Unit.meters
    on_ref = pairs_from == "reference"
    pairs = evo_metrics.id_pairs_from_delta((ref if on_ref else est).poses_se3, delta, evo_unit, 0.1, all_pairs)
    assert e.rpe_pairs.tolist() == [list(p) for p in pairs] and len(pairs) >= 5
    for relation, stats, each in ((TRANS, e.rpe_trans, e.rpe_trans_each), (ROT, e.rpe_rot, e.rpe_rot_each)):
        metric = evo_metrics.RPE(relation, delta, evo_unit, 0.1, all_pairs, on_ref)
        metric.process_data((ref, est))
        assert_stats(stats, metric)
        np.testing.assert_allclose(each, metric.error, rtol=1e-9, atol=1e-12)
    assert np.array_equal(e.rpe_times, est.timestamps[metric.delta_ids])


@pytest.mark.parametrize("all_pairs", [False, True])
@pytest.mark.parametrize("pairs_from", ["reference", "estimate"])
def test_rpe_in_seconds_is_evos_formula_on_posegraphs_pairs(synced, ours, all_pairs: bool, pairs_from: str) -> None:
    ref, est, _ = evo_aligned(synced, "sim3")
    e = evaluate(
        *ours, "sim3", 0.01, 1.0, t_offset=T_OFFSET, all_pairs=all_pairs, pairs_from=pairs_from, max_pair_gap=math.inf
    )
    times = (ref if pairs_from == "reference" else est).timestamps
    span = times[e.rpe_pairs[:, 1]] - times[e.rpe_pairs[:, 0]]
    assert e.rpe_pairs.shape[0] > 500 and np.all(np.abs(span - 1.0) <= 0.1 if all_pairs else span >= 1.0 - 1e-9)
    q, p = ref.poses_se3, est.poses_se3
    big = [evo_metrics.RPE.rpe_base(q[i], q[j], p[i], p[j]) for i, j in e.rpe_pairs.tolist()]
    for stats, each, error in (
        (e.rpe_trans, e.rpe_trans_each, [np.linalg.norm(m[:3, 3]) for m in big]),
        (e.rpe_rot, e.rpe_rot_each, [abs(lie_algebra.so3_log_angle(m[:3, :3], True)) for m in big]),
    ):
        metric = evo_metrics.RPE()
        metric.error = np.array(error)
        assert_stats(stats, metric)
        np.testing.assert_allclose(each, metric.error, rtol=1e-9, atol=1e-12)


def load(tmp_path: Path, name: str, data: bytes):
    path = tmp_path / name
    path.write_bytes(data)
    return file_interface.load_res_file(str(path))


def assert_same_arrays(ours, theirs) -> None:
    assert list(ours.np_arrays) == list(theirs.np_arrays)
    for name, array in theirs.np_arrays.items():
        np.testing.assert_allclose(ours.np_arrays[name], array, rtol=1e-9, atol=1e-12, err_msg=name)


def test_archives_load_in_evo_as_its_own_command_line_writes_them(synced, ours, tmp_path) -> None:
    """load_res_file reads what posegraph writes: the stats, errors and arrays of evo's main_ape / main_rpe."""
    e = evaluate(*ours, "sim3", t_offset=T_OFFSET, rpe_unit="frames", max_pair_gap=math.inf)
    ape = load(tmp_path, "ape.zip", evo_result_bytes(e, "ape", est_name="est.tum", ref_name="gt.tum"))
    assert ape.stats == {k: v for k, v in e.ape_trans.to_dict().items() if k != "count"}
    assert np.array_equal(ape.np_arrays["error_array"], e.ape_trans_each)
    ref, est = copy.deepcopy(synced[0]), copy.deepcopy(synced[1])
    ref.name, est.name = "gt.tum", "est.tum"
    theirs = main_ape.ape(ref, est, TRANS, align=True, correct_scale=True)
    assert ape.info == theirs.info
    assert_same_arrays(ape, theirs)
    rpe = load(tmp_path, "rpe.zip", evo_result_bytes(e, "rpe", part="rot", est_name="est.tum", ref_name="gt.tum"))
    ref, est = copy.deepcopy(synced[0]), copy.deepcopy(synced[1])
    ref.name, est.name = "gt.tum", "est.tum"
    theirs = main_rpe.rpe(ref, est, ROT, delta=1, delta_unit=evo_metrics.Unit.frames, align=True, correct_scale=True)
    assert rpe.info == theirs.info
    assert_same_arrays(rpe, theirs)
    for key, value in theirs.stats.items():
        assert rpe.stats[key] == pytest.approx(value, rel=1e-9), key


def test_evo_res_reads_two_archives(ours, tmp_path) -> None:
    est, gt = ours
    for name, align in (("se3.zip", "se3"), ("sim3.zip", "sim3")):
        e = evaluate(est, gt, align, t_offset=T_OFFSET)
        (tmp_path / name).write_bytes(evo_result_bytes(e, "ape", est_name=f"est {align}", ref_name="gt.tum"))
    evo_res = Path(sys.executable).parent / "evo_res"
    if not evo_res.exists():
        pytest.skip("evo_res is not installed beside this interpreter")
    env = dict(os.environ, MPLBACKEND="Agg", HOME=str(tmp_path))  # evo writes its settings under HOME
    proc = subprocess.run(
        [str(evo_res), "se3.zip", "sim3.zip", "--no_warnings"], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert "est se3" in proc.stdout and "est sim3" in proc.stdout and "rmse" in proc.stdout


@pytest.mark.parametrize("unit, delta", [("frames", "3"), ("meters", "0.5")])
def test_the_command_reports_evos_numbers(files, synced, tmp_path, unit: str, delta: str) -> None:
    """``posegraph evaluate`` itself, through its report: APE (sim3) and RPE as evo computes them."""
    import json

    from helpers import cli

    report = tmp_path / "r.json"
    argv = [str(files / "est.tum"), "--gt", str(files / "gt.tum"), "--align", "sim3", "--t-offset", str(T_OFFSET)]
    argv += ["--rpe-unit", unit, "--rpe-delta", delta, "--rpe-pairs-from", "estimate", "--max-pair-gap", "inf"]
    proc = cli("evaluate", *argv, "--report", str(report), "-q")
    assert proc.returncode == 0, proc.stderr
    (row,) = json.loads(report.read_text())["estimates"]
    ref, est, _ = evo_aligned(synced, "sim3")
    evo_unit = evo_metrics.Unit.frames if unit == "frames" else evo_metrics.Unit.meters
    for relation, key in ((TRANS, "trans_m"), (ROT, "rot_deg")):
        rpe = evo_metrics.RPE(relation, float(delta), evo_unit, 0.1, False, False)
        rpe.process_data((ref, est))
        for name, metric in (("ape", evo_ape(ref, est, relation)), ("rpe", rpe)):
            for stat, value in metric.get_all_statistics().items():
                assert row[f"{name}_{key}"][stat] == pytest.approx(value, rel=1e-9, abs=1e-12), (name, key, stat)
