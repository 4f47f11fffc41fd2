"""The plots' helpers: lines broken at time gaps, the plane of a trajectory view, the cost axis of an
optimisation; and the figures themselves are PNGs."""

from __future__ import annotations

import numpy as np
import pytest

from posegraph.lie.rotations import homogeneous
from posegraph.plots.gaps import broken, gap_starts, pieces
from posegraph.plots.graph import cost_limits
from posegraph.plots.planes import choose_plane
from posegraph.trajectory.motions import car, handheld

PNG = b"\x89PNG\r\n\x1a\n"
# world (x forward, y left, z up) -> KITTI's camera frame (x right, y down, z forward)
TO_CAMERA = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])


def kitti_like(poses: np.ndarray) -> np.ndarray:
    """Poses (n, 4, 4) of a body in the x-forward z-up world, as KITTI's camera frame sees them."""
    return homogeneous(TO_CAMERA @ poses[:, :3, :3] @ TO_CAMERA.T, poses[:, :3, 3] @ TO_CAMERA.T)


def test_gaps_split_a_line_where_the_times_jump():
    t = np.concatenate([np.arange(10) * 0.1, 3.0 + np.arange(5) * 0.1, 10.0 + np.arange(3) * 0.1])
    np.testing.assert_array_equal(gap_starts(t), [10, 15])
    assert [(s.start, s.stop) for s in pieces(t)] == [(0, 10), (10, 15), (15, 18)]
    xy = np.stack([t, 2 * t], axis=1)
    tb, xyb = broken(t, xy)
    assert tb.shape == (20,) and xyb.shape == (20, 2)
    assert np.flatnonzero(np.isnan(tb)).tolist() == [10, 16] and np.isnan(xyb[[10, 16]]).all()
    np.testing.assert_array_equal(xyb[~np.isnan(tb)], xy)  # every point kept, in order
    # steps up to the factor times the median are no gap; a step just past it is
    steady = np.cumsum(np.r_[0.0, np.full(20, 0.1), 0.49, np.full(5, 0.1)])
    assert gap_starts(steady).size == 0 and gap_starts(steady, factor=4.0).tolist() == [21]
    assert gap_starts(np.array([0.0, 5.0])).size == 0 and pieces(np.zeros(0)) == []


def test_gaps_of_a_ground_truth_dropout():
    t, poses = handheld(duration=6, rate=50, seed=3)
    keep = (t < 2.0) | (t >= 3.5)  # a 1.5 s dropout
    t, poses = t[keep], poses[keep]
    split = pieces(t)
    assert len(split) == 2 and t[split[0]][-1] < 2.0 and t[split[1]][0] >= 3.5
    tb, pb = broken(t, poses[:, :3, 3])
    assert np.isnan(pb).any(axis=1).sum() == 1 and np.isnan(tb).sum() == 1


def test_auto_plane_of_a_car_in_the_camera_frame_is_xz():
    _, poses = car(duration=60, rate=10, seed=4)
    assert choose_plane(poses[:, :3, 3]) == "xy"  # the world frame: z up
    camera = kitti_like(poses)[:, :3, 3]
    assert choose_plane(camera, "auto") == "xz"  # x right, y down, z forward
    assert choose_plane(camera[:, [1, 0, 2]]) == "yz"
    for mode in ("xy", "xz", "yz"):
        assert choose_plane(camera, mode) == mode
    assert choose_plane(np.zeros((0, 3))) == "xy"
    with pytest.raises(ValueError, match=r"^mode"):
        choose_plane(camera, "top")


def test_cost_axis_leaves_a_far_file_cost_out():
    costs = [4.0e6, 2.1e4, 2.05e4, 2.049e4, 2.049e4]
    low, high, inside = cost_limits(costs, file_cost=3.0e12)
    assert low < min(costs) and high > max(costs) and high < 1e8 and not inside
    low, high, inside = cost_limits(costs, file_cost=1.0e5)
    assert inside and low < 2.049e4 and high > 4.0e6
    low, high, _ = cost_limits([10.0, 9.99])  # a flat curve still spans a decade
    assert high / low >= 10 and low < 9.99 and high > 10.0
    assert cost_limits([0.0, float("nan")], 1.0)[2] is False


def test_optimisation_plot_with_a_far_file_cost(tmp_path):
    from posegraph.plots import plot_optimization

    _, poses = handheld(duration=2, rate=20, seed=1)
    path = tmp_path / "o.png"
    plot_optimization(path, poses, poses, [4.0e6, 2.1e4, 2.05e4], title="x", file_cost=3.0e12)
    assert path.read_bytes()[:8] == PNG
