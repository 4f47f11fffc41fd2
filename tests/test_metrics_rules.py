"""posegraph.trajectory.metrics by its rules, without evo: association, statistics, RPE pairs in each unit,
the ground-truth gap rule, alignment options, settings refused, and the evo result archive's layout.

The pair rules are checked against plain loops written from evo's definitions (docs/evaluation.md);
tests/test_evaluate_evo.py runs evo itself."""

from __future__ import annotations

import io
import itertools
import json
import math
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from posegraph.io.evo_results import evo_result_bytes, write_evo_result
from posegraph.lie import so3
from posegraph.lie.rotations import homogeneous
from posegraph.trajectory import motions
from posegraph.trajectory.metrics import Stats, associate, check_settings, evaluate
from posegraph.trajectory.model import Trajectory
from posegraph.trajectory.pairs import nearest_pairs, pairs_by_index, pairs_by_path, pairs_by_time

GAP = (12.0, 17.0)  # s: the ground truth has no pose in between


@pytest.fixture(scope="module")
def gapped() -> tuple[Trajectory, Trajectory]:
    """(estimate 30 Hz, noisy, drifting 5 cm/s, 0.2 s behind; ground truth 100 Hz with a 5 s gap), over 30 s."""
    t, truth = motions.handheld(30, 100, seed=3)
    keep = (t <= GAP[0]) | (t >= GAP[1])
    te, pe = motions.handheld(30, 30, seed=3)
    noisy = motions.add_noise(pe, 0.01, np.radians(1.0), seed=4)
    noisy[:, :3, 3] += 0.05 * te[:, None] * np.array([0.6, 0.8, 0.0])
    return Trajectory(te - 0.2, noisy, "tum"), Trajectory(t[keep], truth[keep], "tum")


# ------------------------------------------------------------------ association ---


def test_association_is_nearest_inclusive_ties_earlier_and_not_one_to_one() -> None:
    t_gt = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 3.0])
    t_est = np.array([1 - 2**-5, 1 + 2**-7, 1.25, 2 + 2**-5, 2.5])  # fewer: each estimate stamp is matched
    i_est, i_gt = associate(t_est, t_gt, 2**-5)
    assert i_est.tolist() == [0, 1, 3] and i_gt.tolist() == [2, 2, 4]  # 1.0 used twice; |dt| = max_diff kept
    i_est, i_gt = associate(np.array([1.25]), t_gt, 0.25)  # halfway between 1.0 and 1.5
    assert i_gt.tolist() == [2]  # the earlier
    i_est, i_gt = associate(np.array([0.25, 0.75]), np.array([0.5, 0.5 + 1e-12]), 0.3)
    assert i_gt.tolist() == [0, 1]  # each nearest


def test_association_starts_from_the_shorter_and_adds_the_offset_to_the_estimate() -> None:
    t_est = np.arange(0.0, 10.0, 0.01)  # longer: the truth's stamps are matched
    t_gt = np.arange(0.0, 10.0, 0.1) + 0.3
    i_est, i_gt = associate(t_est, t_gt, 0.004, offset=0.3)
    assert i_gt.size == t_gt.size and np.allclose(t_est[i_est] + 0.3, t_gt[i_gt])
    j_est, j_gt = associate(t_est, t_gt, 0.004)  # without the offset: the poses at the same stamps
    assert np.allclose(t_est[j_est], t_gt[j_gt]) and j_gt.size == np.count_nonzero(t_gt <= t_est[-1] + 0.004)
    i_gt2, i_est2 = associate(t_gt, t_est, 0.004, offset=-0.3)  # roles swapped: the same pairs
    assert i_gt2.tolist() == i_gt.tolist() and i_est2.tolist() == i_est.tolist()


def test_association_of_unsorted_stamps_takes_the_first_nearest() -> None:
    t_gt = np.array([2.0, 1.0, 3.0, 1.0])
    i_est, i_gt = associate(np.array([1.0, 2.9, 5.0]), t_gt, 0.2)
    assert i_est.tolist() == [0, 1] and i_gt.tolist() == [1, 2]


# ------------------------------------------------------------------- statistics ---


def test_stats_are_evos_with_population_std() -> None:
    e = np.array([3.0, 4.0, 0.0, 1.0])
    s = Stats.of(e)
    assert s.rmse == pytest.approx(math.sqrt(26 / 4)) and s.sse == 26.0 and s.mean == 2.0 and s.median == 2.0
    assert s.std == pytest.approx(math.sqrt(2.5)) and s.std != pytest.approx(np.std(e, ddof=1))
    assert (s.min, s.max, s.count) == (0.0, 4.0, 4)
    assert list(s.to_dict()) == ["rmse", "mean", "median", "std", "min", "max", "sse", "count"]
    empty = Stats.of(np.zeros(0))
    assert empty.count == 0 and all(math.isnan(v) for k, v in empty.to_dict().items() if k != "count")


# --------------------------------------------------------- RPE pairs, each unit ---


def evo_path_ids(positions: np.ndarray, delta: float) -> list[int]:
    """evo's consecutive path rule, as its loop reads."""
    ids, path = [0], 0.0
    for i in range(1, len(positions)):
        path += float(np.linalg.norm(positions[i] - positions[i - 1]))
        if path >= delta:
            ids.append(i)
            path = 0.0
    return ids


def evo_nearest(d: np.ndarray, delta: float, tol: float) -> list[tuple[int, int]]:
    """evo's all-pairs path rule, as its loop reads."""
    out = []
    for i in range(d.size - 1):
        here = d[i + 1 :] - d[i]
        k = int(np.argmin(np.abs(here - delta)))
        if np.abs(here[k] - delta) <= tol:
            out.append((i, k + i + 1))
    return out


@settings(max_examples=60, deadline=None)
@given(
    steps=st.lists(st.sampled_from([0.0, 0.1, 0.25, 0.3, 0.7, 1.0]), min_size=1, max_size=60),
    delta=st.sampled_from([0.1, 0.3, 0.5, 1.0, 2.0]),
)
def test_path_pairs_are_evos_on_grids_and_standstills(steps: list[float], delta: float) -> None:
    """Back and forth between 0 and each step (every step exact, twice): three steps of 0.1 m sum to
    0.30000000000000004 in evo's order, where a difference of cumulative sums can say 0.29999999999999993."""
    positions = np.zeros((2 * len(steps) + 1, 3))
    positions[1::2, 0] = steps
    ids = evo_path_ids(positions, delta)
    assert pairs_by_path(positions, delta).tolist() == [list(p) for p in itertools.pairwise(ids)]
    d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(positions[1:] - positions[:-1], axis=1))])
    assert [tuple(p) for p in nearest_pairs(d, delta, 0.1 * delta).tolist()] == evo_nearest(d, delta, 0.1 * delta)


def test_path_pairs_are_evos_on_a_noisy_path() -> None:
    _, truth = motions.car(60, 20, seed=2)
    pos = motions.add_noise(truth, 0.05, 0.0, seed=1)[:, :3, 3]
    for delta in (0.5, 5.0, 40.0):
        ids = evo_path_ids(pos, delta)
        assert pairs_by_path(pos, delta).tolist() == [list(p) for p in itertools.pairwise(ids)]
        d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(pos[1:] - pos[:-1], axis=1))])
        got = [tuple(p) for p in pairs_by_path(pos, delta, all_pairs=True).tolist()]
        assert got == evo_nearest(d, delta, 0.1 * delta) and len(got) > 10


def test_frame_pairs_consecutive_and_all() -> None:
    assert pairs_by_index(7, 3).tolist() == [[0, 3], [3, 6]]
    assert pairs_by_index(7, 3, all_pairs=True).tolist() == [[0, 3], [1, 4], [2, 5], [3, 6]]
    assert pairs_by_index(2, 3).shape == (0, 2) and pairs_by_index(2, 3, all_pairs=True).shape == (0, 2)


def test_second_pairs_first_at_least_delta_later_or_nearest_within_a_tenth() -> None:
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.01, 0.2, 400))
    pairs = pairs_by_time(t, 1.0)
    i, j = pairs[:, 0], pairs[:, 1]
    assert np.array_equal(i, np.arange(i.size)) and i.size > 300  # every pose that has one
    assert np.all(t[j] - t[i] >= 1.0 - 1e-9) and np.all(t[j - 1] - t[i] < 1.0 - 1e-9)
    near = pairs_by_time(t, 1.0, all_pairs=True)
    assert [tuple(p) for p in near.tolist()] == evo_nearest(t, 1.0, 0.1)
    span = t[near[:, 1]] - t[near[:, 0]]
    assert np.all(np.abs(span - 1.0) <= 0.1) and np.any(span < 1.0 - 1e-9)  # the nearest, earlier or later


def test_pairs_from_the_estimate_follow_its_path(gapped) -> None:
    est, gt = gapped
    common = dict(t_offset=0.2, rpe_unit="meters", rpe_delta=1.0, max_pair_gap=math.inf)
    on_ref = evaluate(est, gt, **common)
    on_est = evaluate(est, gt, pairs_from="estimate", **common)
    assert np.array_equal(on_ref.rpe_pairs, pairs_by_path(on_ref.reference[:, :3, 3], 1.0))
    assert np.array_equal(on_est.rpe_pairs, pairs_by_path(on_est.aligned[:, :3, 3], 1.0))
    assert on_est.rpe_trans.count > on_ref.rpe_trans.count  # noise lengthens the estimate's path
    frames = evaluate(est, gt, t_offset=0.2, rpe_unit="frames", rpe_delta=1, max_pair_gap=math.inf)
    assert np.array_equal(frames.rpe_pairs, pairs_by_index(frames.times.size, 1))
    assert np.array_equal(frames.rpe_times, frames.times[1:])


# ---------------------------------------------------------------- the gap rule ---


@pytest.mark.parametrize("unit, delta", [("seconds", 1.0), ("frames", 1), ("frames", 5), ("meters", 0.5)])
def test_gap_rule_drops_exactly_the_pairs_across_the_gap(gapped, unit: str, delta: float) -> None:
    est, gt = gapped
    kept = evaluate(est, gt, t_offset=0.2, rpe_unit=unit, rpe_delta=delta)
    every = evaluate(est, gt, t_offset=0.2, rpe_unit=unit, rpe_delta=delta, max_pair_gap=math.inf)
    t = every.gt_times[every.rpe_pairs]
    across = (t[:, 0] <= GAP[0]) & (t[:, 1] >= GAP[1])
    assert across.any() and kept.dropped_pairs == int(across.sum()) and every.dropped_pairs == 0
    assert np.array_equal(kept.rpe_pairs, every.rpe_pairs[~across])
    assert np.array_equal(kept.rpe_trans_each, every.rpe_trans_each[~across])
    assert kept.rpe_trans.count == every.rpe_trans.count - kept.dropped_pairs
    assert kept.settings["max_pair_gap"] == pytest.approx(10 * np.median(np.diff(gt.timestamps)))
    assert every.settings["max_pair_gap"] == math.inf
    wide = evaluate(est, gt, t_offset=0.2, rpe_unit=unit, rpe_delta=delta, max_pair_gap=GAP[1] - GAP[0] + 0.1)
    assert wide.dropped_pairs == 0


def test_pairs_across_the_gap_inflate_the_one_second_rpe(gapped) -> None:
    est, gt = gapped
    kept = evaluate(est, gt, t_offset=0.2)
    every = evaluate(est, gt, t_offset=0.2, max_pair_gap=math.inf)
    span = np.diff(every.gt_times[every.rpe_pairs], axis=1)[:, 0]
    assert span.max() > GAP[1] - GAP[0] and np.diff(kept.gt_times[kept.rpe_pairs], axis=1).max() < 1.02
    assert every.rpe_trans.rmse > 1.2 * kept.rpe_trans.rmse


# --------------------------------------------------------- alignment and results ---


def test_alignment_options(gapped) -> None:
    est, gt = gapped
    g = homogeneous(so3.exp(np.array([0.2, -0.1, 0.9])), np.array([3.0, -1.0, 0.5]))
    moved = Trajectory(est.timestamps, g[None] @ est.poses, "tum")
    plain = evaluate(est, gt, t_offset=0.2)
    assert np.array_equal(plain.alignment, np.eye(4)) and plain.scale == 1.0
    assert np.array_equal(plain.aligned, est.poses[associate(est.timestamps, gt.timestamps, 0.01, 0.2)[0]])
    se3 = evaluate(moved, gt, "se3", t_offset=0.2)
    unmoved = evaluate(est, gt, "se3", t_offset=0.2)
    assert se3.ape_trans.rmse == pytest.approx(unmoved.ape_trans.rmse, rel=1e-9)
    assert se3.ape_trans.rmse < 0.8 * plain.ape_trans.rmse
    assert np.allclose(se3.alignment @ g, unmoved.alignment, atol=1e-9) and se3.scale == 1.0  # the motion undone
    assert np.allclose(
        se3.aligned, se3.alignment[None] @ moved.poses[associate(moved.timestamps, gt.timestamps, 0.01, 0.2)[0]]
    )
    assert se3.rpe_trans.rmse == pytest.approx(plain.rpe_trans.rmse, rel=1e-9)  # rigid: no change to the RPE
    first = evaluate(moved, gt, "se3", t_offset=0.2, n_to_align=40)
    alone = evaluate(Trajectory(moved.timestamps[:60], moved.poses[:60], "tum"), gt, "se3", t_offset=0.2, n_to_align=40)
    assert not np.allclose(first.alignment, se3.alignment) and np.allclose(first.alignment, alone.alignment, atol=1e-12)
    origin = evaluate(moved, gt, t_offset=0.2, align_origin=True)
    assert np.allclose(origin.aligned[0], origin.reference[0], atol=1e-12) and origin.ape_trans.min < 1e-12
    shrunk = Trajectory(est.timestamps, est.poses.copy(), "tum")
    shrunk.poses[:, :3, 3] *= 0.5
    sim3 = evaluate(shrunk, gt, "sim3", t_offset=0.2)
    full = evaluate(est, gt, "sim3", t_offset=0.2)
    assert sim3.scale == pytest.approx(2.0 * full.scale, rel=1e-9) and full.scale != 1.0
    assert sim3.ape_trans.rmse == pytest.approx(full.ape_trans.rmse, rel=1e-9)
    assert sim3.ape_trans.rmse < unmoved.ape_trans.rmse
    assert np.allclose(sim3.alignment[:3, :3] / sim3.scale @ sim3.alignment[:3, :3].T / sim3.scale, np.eye(3))


def test_result_fields_and_dicts(gapped) -> None:
    est, gt = gapped
    e = evaluate(est, gt, "se3", t_offset=0.2, rpe_unit="frames", rpe_delta=3, all_pairs=True)
    m = e.times.size
    assert e.gt_times.shape == (m,) and e.reference.shape == (m, 4, 4) and e.aligned.shape == (m, 4, 4)
    assert np.all(np.abs(e.times + 0.2 - e.gt_times) <= 0.01)
    p = e.rpe_pairs.shape[0]
    assert e.rpe_times.shape == e.rpe_trans_each.shape == e.rpe_rot_each.shape == (p,) and p == e.rpe_trans.count
    d = e.to_dict()
    assert list(d) == [
        "ape_trans_m",
        "ape_rot_deg",
        "rpe_trans_m",
        "rpe_rot_deg",
        "dropped_pairs",
        "alignment",
        "scale",
        "settings",
    ]
    assert d["rpe_rot_deg"]["std"] == e.rpe_rot.std and np.array_equal(d["alignment"], e.alignment)
    assert d["settings"] == {
        "align": "se3",
        "t_max_diff": 0.01,
        "t_offset": 0.2,
        "n_to_align": None,
        "align_origin": False,
        "rpe_delta": 3,
        "rpe_unit": "frames",
        "all_pairs": True,
        "max_pair_gap": e.settings["max_pair_gap"],
        "pairs_from": "reference",
    }
    json.dumps(d)
    assert e.per_pose()["ape_rot_deg"] == e.ape_rot_each.tolist() and len(e.per_pair()["j"]) == p


@pytest.mark.parametrize(
    "kwargs, start",
    [
        ({"align": "sim2"}, "align 'sim2' is unknown"),
        ({"rpe_unit": "minutes"}, "rpe_unit 'minutes' is unknown: expected one of frames, seconds, meters"),
        ({"pairs_from": "both"}, "pairs_from 'both' is unknown"),
        ({"rpe_delta": 0.0}, "rpe_delta must be a positive number"),
        ({"rpe_delta": 1.5, "rpe_unit": "frames"}, "rpe_delta must be a whole number of frames"),
        ({"t_max_diff": float("nan")}, "t_max_diff must be a positive number"),
        ({"t_offset": float("inf")}, "t_offset must be a finite number"),
        ({"max_pair_gap": 0.0}, "max_pair_gap must be a positive number"),
        ({"max_pair_gap": float("nan")}, "max_pair_gap must be a positive number"),
        ({"n_to_align": 10}, "n_to_align needs align 'se3' or 'sim3'"),
        ({"align": "se3", "n_to_align": 2}, "n_to_align must be an integer >= 3"),
        ({"align": "sim3", "n_to_align": 5.0}, "n_to_align must be an integer >= 3"),
        ({"align": "se3", "align_origin": True}, "align_origin cannot be used with align 'se3'"),
    ],
)
def test_bad_settings_are_refused_naming_the_parameter(kwargs: dict, start: str) -> None:
    with pytest.raises(ValueError) as info:
        check_settings(**kwargs)
    assert str(info.value).startswith(start)


def test_good_settings_pass() -> None:
    check_settings("sim3", 0.02, 2, rpe_unit="frames", n_to_align=3, max_pair_gap=math.inf, pairs_from="estimate")
    check_settings(align_origin=True, t_offset=-0.5, rpe_unit="meters", rpe_delta=0.5, all_pairs=True)


def test_evo_archive_layout(gapped, tmp_path) -> None:
    est, gt = gapped
    e = evaluate(est, gt, "sim3", t_offset=0.2, rpe_unit="frames")
    data = evo_result_bytes(e, "rpe", est_name="est.tum", ref_name="gt.tum")
    assert data == evo_result_bytes(e, "rpe", est_name="est.tum", ref_name="gt.tum")  # no dates: the same bytes
    zf = zipfile.ZipFile(io.BytesIO(data))
    names = ["info.json", "stats.json", "error_array.npy", "seconds_from_start.npy", "timestamps.npy"]
    names += ["distances_from_start.npy", "distances.npy", "alignment_transformation_sim3.npy"]
    assert zf.namelist() == names
    info = json.loads(zf.read("info.json"))
    title = "RPE w.r.t. translation part (m)\nfor delta = 1 (frames) using consecutive pairs"
    assert info["title"] == title + "\n(with Sim(3) Umeyama alignment)"
    assert info["label"] == "RPE (m)" and info["est_name"] == "est.tum" and info["ref_name"] == "gt.tum"
    stats = json.loads(zf.read("stats.json"))
    assert stats == {k: v for k, v in e.rpe_trans.to_dict().items() if k != "count"}
    assert np.array_equal(np.load(io.BytesIO(zf.read("error_array.npy"))), e.rpe_trans_each)
    assert np.array_equal(np.load(io.BytesIO(zf.read("timestamps.npy"))), e.rpe_times)
    plain = evo_result_bytes(evaluate(est, gt, t_offset=0.2), "ape", part="rot")
    zp = zipfile.ZipFile(io.BytesIO(plain))
    assert "alignment_transformation_sim3.npy" not in zp.namelist()
    assert json.loads(zp.read("info.json"))["title"] == "APE w.r.t. rotation angle in degrees (deg)\n(not aligned)"
    seconds = zipfile.ZipFile(io.BytesIO(evo_result_bytes(evaluate(est, gt, t_offset=0.2), "rpe")))
    title = json.loads(seconds.read("info.json"))["title"]
    assert title == "RPE w.r.t. translation part (m)\nfor delta = 1.0 (s) from every pose\n(not aligned)"
    buf = io.BytesIO()
    write_evo_result(buf, e, "rpe", est_name="est.tum", ref_name="gt.tum")
    write_evo_result(tmp_path / "r.zip", e, "rpe", est_name="est.tum", ref_name="gt.tum")
    assert buf.getvalue() == data == (tmp_path / "r.zip").read_bytes()
    with pytest.raises(ValueError, match="metric 'xpe' is unknown"):
        evo_result_bytes(e, "xpe")
