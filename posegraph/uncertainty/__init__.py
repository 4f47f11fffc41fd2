"""Uncertainty of an optimised pose graph: marginal covariances of every pose, in any chart.

``marginals(graph, poses, chart, ids)`` -> (n, k, k); ``joint_marginal(graph, poses, i, j, chart)``
-> ``JointMarginal`` (the joint of two poses and the covariance of their relative pose);
``PoseMarginals`` linearises and eliminates once for many questions; ``position_covariances``
gives world-frame position covariances (for drawing ellipses).  See ``marginals`` for what is
computed and ``tree`` for the pass over GTSAM's Bayes tree.
"""

from .marginals import (
    INTERNAL_CHART,
    JointMarginal,
    PoseMarginals,
    joint_marginal,
    marginals,
    position_covariances,
    relative_covariance,
)

__all__ = [
    "marginals",
    "joint_marginal",
    "PoseMarginals",
    "JointMarginal",
    "relative_covariance",
    "position_covariances",
    "INTERNAL_CHART",
]
