"""GNC restarts (posegraph.optimizer.restarts): from a bent result, the chordal guess over the edges it kept and
GNC again from it reject exactly the false edges; a result already at its optimum is left as it is; ``auto``
restarts, ``file`` does not."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from posegraph.graph.synthetic import add_false_loop_closures, loop_closure_edges, make_graph
from posegraph.optimizer import GncParams, LMParams, solve
from posegraph.optimizer.gnc import default_threshold, known_inlier_edges, tls_costs
from posegraph.optimizer.initialise import chordal
from posegraph.optimizer.problem import between_factors, edge_r2
from posegraph.optimizer.restarts import restart
from posegraph.optimizer.result import Iteration, Rejection, Result
from posegraph.optimizer.robust_start import kept_chordal

C2 = default_threshold(3)


@pytest.fixture(scope="module")
def torus():
    """A synthetic torus (200 poses) with 30% false loop closures."""
    return add_false_loop_closures(make_graph("torus", n_poses=200, seed=1).graph, 0.3, seed=1)


def _known(graph):
    return known_inlier_edges(graph.ids, graph.edge_i, graph.edge_j, "odometry")


def _restart(graph, result, notes):
    edges = between_factors(graph, None)
    return restart(
        graph, edges, result, graph.gauge_vertices(), _known(graph), GncParams(), LMParams(), [], None, notes
    )


def _tls(graph, poses) -> float:
    return float(tls_costs(edge_r2(graph, poses), C2, _known(graph)).sum())


def test_a_restart_gives_back_the_true_edges_a_bent_result_rejected(torus):
    """A GNC result stood in for: the poses of the chordal guess over every edge (bent by the false ones), the
    false edges and a fifth of the true loop closures rejected.  The restart rejects exactly the false ones."""
    graph, outliers = torus
    true_loops = np.setdiff1d(loop_closure_edges(graph), outliers)
    wrongly = np.random.default_rng(0).choice(true_loops, size=true_loops.size // 5, replace=False)
    weights = np.ones(graph.num_edges)
    weights[outliers] = weights[wrongly] = 0.0
    bent = chordal(graph, graph.gauge_vertices())
    history = [Iteration(0, _tls(graph, bent), 0.0, 0.0, 0.0)]
    rejection = Rejection(weights=weights, threshold=C2, known_inliers="odometry", known=_known(graph), mu=(1.0,))
    result = replace(Result.from_history(bent, history, "converged: GNC cost", 0.0, "posegraph"), robust=rejection)
    notes: list[str] = []
    out = _restart(graph, result, notes)
    np.testing.assert_array_equal(np.sort(out.robust.rejected), outliers)
    assert out.robust.restarts >= 1 and out.final_cost < result.final_cost
    assert out.final_cost == pytest.approx(_tls(graph, out.poses), rel=1e-12)
    # the history goes on from the result's: its entry, then the restart's, numbered on
    assert out.history[0] == history[0]
    assert [h.iteration for h in out.history] == list(range(len(out.history)))
    assert notes and notes[0].startswith("GNC restart 1 from the chordal guess") and notes[0].endswith(", kept")


def test_no_restart_where_the_result_beats_the_chordal_guess_over_its_edges(torus):
    """GNC exact already: the chordal guess over its kept edges costs more than its result, so nothing is run
    and the result comes back as it was."""
    graph, outliers = torus
    result = solve(graph, gnc=GncParams())
    np.testing.assert_array_equal(np.sort(result.robust.rejected), outliers)
    guess = kept_chordal(graph, graph.gauge_vertices(), result.robust.weights >= 0.5)
    assert _tls(graph, guess) > result.final_cost
    notes: list[str] = []
    assert _restart(graph, result, notes) is result and notes == []


def test_auto_restarts_and_file_does_not(torus, monkeypatch):
    import posegraph.optimizer.restarts as restarts

    graph, _ = torus
    calls: list[int] = []
    real = restarts.restart

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(restarts, "restart", counted)
    solve(graph, gnc=GncParams())
    assert calls == [1]
    solve(graph, init="file", gnc=GncParams())
    assert calls == [1]


def test_a_ctrl_c_in_the_chordal_guess_returns_the_result_so_far_marked_interrupted(torus, monkeypatch):
    import posegraph.optimizer.restarts as restarts

    graph, _ = torus
    result = solve(graph, init="file", gnc=GncParams())

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(restarts, "kept_chordal", interrupted)
    out = _restart(graph, result, [])
    assert out.termination == "interrupted"
    np.testing.assert_array_equal(out.poses, result.poses)
    assert out.robust.restarts == 0
