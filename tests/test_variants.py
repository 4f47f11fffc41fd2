"""posegraph.conventions.variants: consistent linearisations reach the optimum, mismatched ones stall,
and the mismatch is the chart the step is applied in (LevenbergMarquardt's ``retraction``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from posegraph.conventions.variants import REFERENCE, VARIANTS, Comparison, compare_jacobians, pose_rmse
from posegraph.graph.synthetic import make_graph
from posegraph.io import datasets
from posegraph.io.tables import table
from posegraph.lie import se3, so3
from posegraph.optimizer import between_factors, initial_poses
from posegraph.optimizer.lm import RETRACTIONS, LevenbergMarquardt
from posegraph.plots.variants import plot_variants

CONSISTENT = [v.name for v in VARIANTS if v.consistent]
MISMATCHED = [v.name for v in VARIANTS if not v.consistent]
# (label, graph, start): three synthetic shapes with different seeds and starts, and a dataset
CASES = {
    "sphere seed 1, auto": (lambda: make_graph("sphere", n_poses=100, seed=1).graph, "auto"),
    "random_walk seed 3, auto": (lambda: make_graph("random_walk", n_poses=100, seed=3).graph, "auto"),
    "grid seed 2, file": (lambda: make_graph("grid", n_poses=100, seed=2).graph, "file"),
    "smallGrid3D, auto": (lambda: datasets.load("smallGrid3D"), "auto"),
}
_RUNS: dict[str, tuple] = {}


def _run(label: str):
    """(graph, start poses, comparison) of one case, computed once per session."""
    if label not in _RUNS:
        make, init = CASES[label]
        graph = make()
        _RUNS[label] = (graph, initial_poses(graph, init)[0], compare_jacobians(graph, init))
    return _RUNS[label]


def _free(graph) -> np.ndarray:
    free = np.ones(graph.num_vertices, dtype=bool)
    free[graph.gauge_vertices()] = False
    return free


def test_the_variants_are_seven_and_three_mismatched():
    assert VARIANTS[0].name == REFERENCE
    assert set(MISMATCHED) == {"left J, right step", "right J, left step", "swapped order"}
    assert all(v.step in RETRACTIONS and v.chart in ("left", "right") for v in VARIANTS)


@pytest.mark.parametrize("label", CASES)
def test_every_variant_holds_the_gauge_where_the_start_has_it(label):
    graph, start, c = _run(label)
    gauge = graph.gauge_vertices()
    assert gauge.size >= 1
    for v in c.variants:  # so the poses of two variants compare without alignment
        np.testing.assert_array_equal(v.result.poses[gauge], start[gauge])


@pytest.mark.parametrize("label", CASES)
def test_exact_and_right_chart_reach_the_same_optimum(label):
    _, _, c = _run(label)
    exact, right = c["exact"], c["right chart"]
    assert exact.rot_rmse == 0.0 and exact.trans_rmse == 0.0
    assert right.result.final_cost == pytest.approx(exact.result.final_cost, rel=1e-9)
    assert right.rot_rmse < 1e-6 and right.trans_rmse < 1e-6
    assert exact.result.termination.startswith("converged") and right.result.termination.startswith("converged")


@pytest.mark.parametrize("label", CASES)
def test_mismatched_steps_stall_near_the_start_and_consistent_ones_reach_the_optimum(label):
    """The claim: a mismatched variant ends at the lambda limit with most of the start's excess cost over
    the optimum left and its poses at least half as far from the optimum as the start's; a consistent
    one (approximate Jacobians included) removes almost all of it and comes within a tenth of that."""
    graph, start, c = _run(label)
    free = _free(graph)
    best = c[REFERENCE].result.final_cost
    excess = c.initial_cost - best
    start_rot, start_trans = pose_rmse(c[REFERENCE].result.poses[free], start[free])
    assert excess > 0 and start_rot > 0 and start_trans > 0
    for name in MISMATCHED:
        v = c[name]
        assert v.result.termination == "lambda limit", name
        assert c.initial_cost - v.result.final_cost < 0.5 * excess, name
        assert v.rot_rmse > 0.5 * start_rot and v.trans_rmse > 0.5 * start_trans, name
    for name in CONSISTENT:
        v = c[name]
        assert c.initial_cost - v.result.final_cost > 0.9 * excess, name
        assert v.rot_rmse < 0.1 * start_rot and v.trans_rmse < 0.1 * start_trans, name


def _directional_derivatives(lm: LevenbergMarquardt, poses: np.ndarray, delta: np.ndarray, t: float = 1e-6):
    """(d/dt cost(retract(poses, t delta)) by central differences, d/dt of the linear model r^T H delta)."""
    actual = (lm.cost(lm.retract(poses, t * delta)) - lm.cost(lm.retract(poses, -t * delta))) / (2 * t)
    predicted = sum(float(np.sum(lin.residual * lm.jacobian_times(lin, delta))) for lin in lm.linearize(poses))
    return actual, predicted


@pytest.mark.parametrize("seed", [1, 2])
def test_the_wrong_side_step_moves_the_other_chart(seed):
    """Left Jacobians: the left step changes the cost as the linear model says, to first order; the
    right step does not, and changes it as the right chart's model H Ad(T) says instead."""
    graph = make_graph("sphere", n_poses=100, seed=seed).graph  # poses metres from the centroid, all headings
    fixed = graph.gauge_vertices()
    factors = between_factors(graph)
    left = LevenbergMarquardt([factors], graph.poses, fixed=fixed)
    left_j_right_step = LevenbergMarquardt([factors], graph.poses, fixed=fixed, retraction="right")
    right = LevenbergMarquardt([factors], graph.poses, fixed=fixed, chart="right")
    left.linearize(graph.poses)
    delta = left.step()  # the Gauss-Newton step of the left Jacobians
    actual_left, model_left = _directional_derivatives(left, graph.poses, delta)
    actual_wrong, _ = _directional_derivatives(left_j_right_step, graph.poses, delta)
    _, model_right = _directional_derivatives(right, graph.poses, delta)
    assert model_left < 0  # a descent direction of the left model
    assert actual_left == pytest.approx(model_left, rel=1e-5)
    assert actual_wrong == pytest.approx(model_right, rel=1e-5)
    assert abs(actual_wrong / model_left - 1) > 0.1


def test_the_swapped_step_reads_phi_as_rho():
    graph = make_graph("sphere", n_poses=20, seed=0).graph
    poses, factors = graph.poses, between_factors(graph)
    delta = np.random.default_rng(4).normal(size=(graph.num_vertices - 1, 6)) * 0.1
    for side in ("left", "right"):
        lm = LevenbergMarquardt([factors], poses, fixed=(0,), retraction=f"{side}-swapped")
        plain = LevenbergMarquardt([factors], poses, fixed=(0,), retraction=side)
        swapped = np.concatenate([delta[:, 3:], delta[:, :3]], axis=1)
        np.testing.assert_allclose(lm.retract(poses, delta), plain.retract(poses, swapped), atol=1e-12)
    assert LevenbergMarquardt([factors], poses).retraction == "left"
    assert LevenbergMarquardt([factors], poses, chart="right").retraction == "right"
    with pytest.raises(ValueError, match="unknown retraction"):
        LevenbergMarquardt([factors], poses, retraction="middle")


def test_pose_rmse_is_the_angle_and_the_distance():
    rng = np.random.default_rng(5)
    ref = se3.exp(rng.normal(size=(4, 6)))
    angles, offsets = np.array([0.1, 0.2, 0.3, 0.4]), rng.normal(size=(4, 3))
    axis = rng.normal(size=(4, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    moved = ref.copy()
    moved[:, :3, :3] = ref[:, :3, :3] @ so3.exp(angles[:, None] * axis)
    moved[:, :3, 3] += offsets
    rot, trans = pose_rmse(ref, moved)
    assert rot == pytest.approx(np.sqrt(np.mean(angles**2)), rel=1e-12)
    assert trans == pytest.approx(np.sqrt(np.mean(np.sum(offsets**2, axis=1))), rel=1e-12)
    assert pose_rmse(ref[:0], moved[:0]) == (0.0, 0.0)


def test_table_report_plot_and_unpacking(tmp_path):
    _, _, c = _run("sphere seed 1, auto")
    assert isinstance(c, Comparison)
    headers, rows, align = c.table_rows()
    assert len(rows) == len(VARIANTS) and len(align) == len(headers) and all(len(r) == len(headers) for r in rows)
    text = table(headers, rows, align=align)
    for v in c.variants:
        assert v.name in text and v.result.termination in text
    assert rows[0][headers.index("above exact")] == "0.0e+00"
    report = json.loads(json.dumps(c.to_dict()))
    assert report["init"] == c.init == "chordal" and report["reference"] == REFERENCE
    assert list(report["variants"]) == [v.name for v in VARIANTS]
    wrong = report["variants"]["left J, right step"]
    assert wrong["chart"] == "left" and wrong["step"] == "right"
    assert wrong["rot_rmse_rad"] == c["left J, right step"].rot_rmse
    assert wrong["final_cost"] == c["left J, right step"].result.final_cost
    used, pairs = c
    assert used == c.init and [n for n, _ in pairs] == [v.name for v in VARIANTS]
    assert all(r is v.result for (_, r), v in zip(pairs, c.variants))
    with pytest.raises(KeyError):
        c["J ~ 2"]
    path = tmp_path / "v.png"
    plot_variants(path, c, title="sphere")
    assert path.read_bytes()[:4] == b"\x89PNG"


def test_a_subset_needs_the_reference_and_2d_graphs_are_refused():
    graph = make_graph("sphere", n_poses=20, seed=0).graph
    some = tuple(v for v in VARIANTS if v.name in ("exact", "swapped order"))
    c = compare_jacobians(graph, "file", variants=some)
    assert [v.name for v in c.variants] == ["exact", "swapped order"]
    with pytest.raises(ValueError, match="reference"):
        compare_jacobians(graph, "file", variants=some[1:])
    with pytest.raises(ValueError, match="3D"):
        compare_jacobians(datasets.load("intel"), "file")
