"""The optimiser's public surface: extra factor sets in solve, the gauge, and the GTSAM buffer trick."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest

import posegraph
from factors import PriorFactors
from posegraph.graph.synthetic import make_graph
from posegraph.lie import se3
from posegraph.optimizer import graph_cost

TIGHT = posegraph.optimizer.LMParams(relative_tol=1e-12, absolute_tol=1e-14)


def test_jacobian_factor_buffers_are_views() -> None:
    """LevenbergMarquardt writes each iteration's numbers into getA()/getb(): they must be views of
    the factor's own matrices, or every iteration would solve the zero system."""
    f = gtsam.JacobianFactor(0, np.zeros((6, 6)), np.zeros(6), gtsam.noiseModel.Unit.Create(6))
    a, b = f.getA(), f.getb()
    a[...] = np.arange(36.0).reshape(6, 6)
    b[...] = np.arange(6.0)
    np.testing.assert_array_equal(f.getA(), np.arange(36.0).reshape(6, 6))
    np.testing.assert_array_equal(f.getb(), np.arange(6.0))
    np.testing.assert_array_equal(f.augmentedJacobian()[:, :6], np.arange(36.0).reshape(6, 6))


@pytest.fixture(scope="module")
def sphere():
    return make_graph("sphere", 60, seed=3).graph


def prior_on(poses: np.ndarray, vertex: int, offset: float, sigma: float) -> PriorFactors:
    target = se3.exp([offset, 0.0, 0.0, 0.0, 0.0, 0.0]) @ poses[vertex]
    return PriorFactors(i=np.array([vertex]), measured=target[None], sqrt_information=np.eye(6)[None] / sigma)


def test_extra_factor_sets_are_optimised_beside_the_edges(sphere) -> None:
    free = posegraph.solve(sphere, params=TIGHT)
    prior = prior_on(free.poses, 40, 1.0, 0.01)
    pinned = posegraph.solve(sphere, factors=[prior], params=TIGHT)
    # the cost counts the prior, and the optimum is a compromise: the vertex moves most of the way
    assert pinned.final_cost == pytest.approx(graph_cost(sphere, pinned.poses, factors=[prior]), rel=1e-12)
    moved = np.linalg.norm(pinned.poses[40, :3, 3] - free.poses[40, :3, 3])
    assert 0.5 < moved < 1.0
    assert graph_cost(sphere, pinned.poses) > free.final_cost  # the edges alone pay for the prior
    # GTSAM's own optimiser, the prior as a CustomFactor, reaches the same optimum
    via_gtsam = posegraph.solve(sphere, backend="gtsam", factors=[prior], params=TIGHT)
    assert via_gtsam.final_cost == pytest.approx(pinned.final_cost, rel=1e-9)
    np.testing.assert_allclose(via_gtsam.poses, pinned.poses, atol=1e-6)


def test_gauge_can_be_left_to_absolute_factors(sphere) -> None:
    """With priors on every pose and no gauge vertex, the first pose moves too."""
    truth = make_graph("sphere", 60, seed=3).truth
    priors = PriorFactors(
        i=np.arange(sphere.num_vertices),
        measured=truth,
        sqrt_information=np.broadcast_to(np.eye(6), (sphere.num_vertices, 6, 6)),
    )
    result = posegraph.solve(sphere, factors=[priors], gauge=[], init="file", params=TIGHT)
    assert not np.allclose(result.poses[0], sphere.poses[0])
    held = posegraph.solve(sphere, factors=[priors], init="file", params=TIGHT)
    np.testing.assert_array_equal(held.poses[0], sphere.poses[0])
    assert result.final_cost < held.final_cost


def test_refusals_are_value_errors(sphere) -> None:
    with pytest.raises(ValueError, match="unknown backend"):
        posegraph.solve(sphere, backend="ceres")
    with pytest.raises(ValueError, match="gtsam backend"):
        posegraph.solve(sphere, optimizer="gn")
    assert posegraph.solve(sphere, backend="document", params=TIGHT).backend == "posegraph"  # the old name
